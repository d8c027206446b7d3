//! The SemanticKITTI classes the simulator uses, with their surface properties.

/// SemanticKITTI raw class ids used by the simulator.
pub(crate) mod class {
    pub const CAR: u16 = 10;
    pub const TRUCK: u16 = 18;
    pub const OTHER_VEHICLE: u16 = 20;
    pub const PERSON: u16 = 30;
    pub const ROAD: u16 = 40;
    pub const PARKING: u16 = 44;
    pub const SIDEWALK: u16 = 48;
    pub const OTHER_GROUND: u16 = 49;
    pub const BUILDING: u16 = 50;
    pub const FENCE: u16 = 51;
    pub const LANE_MARKING: u16 = 60;
    pub const VEGETATION: u16 = 70;
    pub const TRUNK: u16 = 71;
    pub const TERRAIN: u16 = 72;
    pub const POLE: u16 = 80;
    pub const TRAFFIC_SIGN: u16 = 81;
    pub const MOVING_CAR: u16 = 252;
    pub const MOVING_PERSON: u16 = 254;
    pub const MOVING_TRUCK: u16 = 258;
    pub const MOVING_OTHER_VEHICLE: u16 = 259;

    /// Whether points of this class carry instance ids (SemanticKITTI "things").
    pub fn is_thing(c: u16) -> bool {
        matches!(
            c,
            CAR | TRUCK
                | OTHER_VEHICLE
                | PERSON
                | POLE
                | TRUNK
                | TRAFFIC_SIGN
                | MOVING_CAR
                | MOVING_PERSON
                | MOVING_TRUCK
                | MOVING_OTHER_VEHICLE
        )
    }

    /// Whether the class is a vehicle (parked or moving).
    pub fn is_vehicle(c: u16) -> bool {
        matches!(
            c,
            CAR | TRUCK | OTHER_VEHICLE | MOVING_CAR | MOVING_TRUCK | MOVING_OTHER_VEHICLE
        )
    }

    /// Mean and spread of the remission of a class when remission is drawn per class (the
    /// physical remission model off): KITTI-like values in `[0, 1]`.
    pub fn remission(c: u16) -> (f32, f32) {
        match c {
            ROAD | PARKING => (0.22, 0.05),
            LANE_MARKING => (0.65, 0.1),
            SIDEWALK | OTHER_GROUND => (0.28, 0.06),
            TERRAIN => (0.35, 0.08),
            VEGETATION => (0.42, 0.12),
            TRUNK => (0.32, 0.06),
            BUILDING => (0.30, 0.10),
            FENCE => (0.30, 0.10),
            POLE => (0.38, 0.08),
            TRAFFIC_SIGN => (0.85, 0.1),
            c if is_vehicle(c) => (0.25, 0.15),
            _ => (0.3, 0.1),
        }
    }

    /// Diffuse reflectance at the HDL-64E's 905 nm of the material of a class (vehicles
    /// draw their paint per car instead).
    ///
    /// Sources: asphalt 0.10 is the "pavement" target of the HDL-64E datasheet (50 m range
    /// on pavement, 120 m on 80% targets); the others are rounded near-infrared values of
    /// the ASTER / ECOSTRESS spectral library (Baldridge et al. 2009, Meerdink et al. 2019):
    /// green leaves about 0.5 on the near-infrared plateau, bark, concrete, plaster and
    /// soil 0.25-0.35; white road paint with glass beads and retro-reflective sign sheeting
    /// return far more than a Lambertian surface, capped here at 0.6 and 1.
    pub fn reflectance(c: u16) -> f32 {
        match c {
            ROAD | PARKING => 0.10,
            LANE_MARKING => 0.6,
            SIDEWALK => 0.3,
            OTHER_GROUND => 0.25,
            BUILDING => 0.35,
            FENCE => 0.3,
            VEGETATION => 0.5,
            TRUNK => 0.3,
            TERRAIN => 0.35,
            POLE => 0.3,
            TRAFFIC_SIGN => 1.0,
            _ => 0.3,
        }
    }
}
