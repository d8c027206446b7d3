//! The phenomena of real scans the simulator models, by name, with one switch each: the
//! parameters live in the structs of the options (each documented with its source), the
//! switches are gathered here so a run can turn them on and off by name.

use crate::sequence::SequenceOptions;
use std::fmt;
use std::str::FromStr;

/// One modelled phenomenon.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Phenomenon {
    /// Each azimuth column cast from the pose at its own time ([`crate::MotionDistortion`]).
    MotionDistortion,
    /// Pitch, roll and vibration of the car ([`crate::BodyMotion`]).
    BodyMotion,
    /// Ray drop and range noise that follow the signal ([`crate::RayDrop`]).
    RayDrop,
    /// Remission from reflectance, incidence and range ([`crate::Remission`]).
    Remission,
    /// Foliage that lets rays in ([`crate::PorousVegetation`]).
    PorousVegetation,
    /// Parked cars that come and go ([`crate::ParkedCars`]).
    ParkedTurnover,
    /// Row houses and avenues ([`crate::Repetition`]).
    Repetition,
    /// Camber, curbs and uneven verges ([`crate::Terrain`]).
    Terrain,
}

impl Phenomenon {
    /// Every phenomenon, in the order of the measurement table.
    pub const ALL: [Phenomenon; 8] = [
        Phenomenon::MotionDistortion,
        Phenomenon::BodyMotion,
        Phenomenon::RayDrop,
        Phenomenon::Remission,
        Phenomenon::PorousVegetation,
        Phenomenon::ParkedTurnover,
        Phenomenon::Repetition,
        Phenomenon::Terrain,
    ];

    /// The phenomenon's name on the command line and in `semsim.json`.
    pub fn name(self) -> &'static str {
        match self {
            Phenomenon::MotionDistortion => "motion-distortion",
            Phenomenon::BodyMotion => "body-motion",
            Phenomenon::RayDrop => "ray-drop",
            Phenomenon::Remission => "remission",
            Phenomenon::PorousVegetation => "porous-vegetation",
            Phenomenon::ParkedTurnover => "parked-turnover",
            Phenomenon::Repetition => "repetition",
            Phenomenon::Terrain => "terrain",
        }
    }

    /// Parses a list such as `all`, `none` or `ray-drop,terrain`.
    ///
    /// # Errors
    /// A message naming the unknown phenomenon and the known ones.
    pub fn parse_list(text: &str) -> Result<Vec<Phenomenon>, String> {
        match text.trim() {
            "all" => Ok(Self::ALL.to_vec()),
            "none" | "" => Ok(Vec::new()),
            list => list.split(',').map(|p| p.trim().parse()).collect(),
        }
    }
}

impl fmt::Display for Phenomenon {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Phenomenon {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                let known: Vec<&str> = Self::ALL.iter().map(|p| p.name()).collect();
                format!(
                    "unknown phenomenon `{s}` (known: all, none, {})",
                    known.join(", ")
                )
            })
    }
}

impl SequenceOptions {
    /// Whether `p` is on.
    pub fn phenomenon(&self, p: Phenomenon) -> bool {
        match p {
            Phenomenon::MotionDistortion => self.lidar.motion_distortion.enabled,
            Phenomenon::BodyMotion => self.body_motion.enabled,
            Phenomenon::RayDrop => self.lidar.ray_drop.enabled,
            Phenomenon::Remission => self.lidar.remission.physical,
            Phenomenon::PorousVegetation => self.world.porous_vegetation.enabled,
            Phenomenon::ParkedTurnover => self.world.parked_cars.turnover,
            Phenomenon::Repetition => self.world.repetition.enabled,
            Phenomenon::Terrain => self.world.terrain.enabled,
        }
    }

    /// Turns `p` on or off.
    pub fn set_phenomenon(&mut self, p: Phenomenon, on: bool) {
        let switch = match p {
            Phenomenon::MotionDistortion => &mut self.lidar.motion_distortion.enabled,
            Phenomenon::BodyMotion => &mut self.body_motion.enabled,
            Phenomenon::RayDrop => &mut self.lidar.ray_drop.enabled,
            Phenomenon::Remission => &mut self.lidar.remission.physical,
            Phenomenon::PorousVegetation => &mut self.world.porous_vegetation.enabled,
            Phenomenon::ParkedTurnover => &mut self.world.parked_cars.turnover,
            Phenomenon::Repetition => &mut self.world.repetition.enabled,
            Phenomenon::Terrain => &mut self.world.terrain.enabled,
        };
        *switch = on;
    }

    /// Turns on exactly the phenomena in `on`, the others off.
    pub fn set_phenomena(&mut self, on: &[Phenomenon]) {
        for p in Phenomenon::ALL {
            self.set_phenomenon(p, on.contains(&p));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_switches_reach_the_options() {
        for p in Phenomenon::ALL {
            assert_eq!(p.name().parse::<Phenomenon>(), Ok(p));
        }
        assert_eq!(Phenomenon::parse_list("all").unwrap().len(), 8);
        assert!(Phenomenon::parse_list("none").unwrap().is_empty());
        let err = Phenomenon::parse_list("terrain,fog").unwrap_err();
        assert!(err.contains("fog") && err.contains("ray-drop"), "{err}");
        let mut o = SequenceOptions::new("out", "00");
        assert!(Phenomenon::ALL.iter().all(|&p| o.phenomenon(p)));
        o.set_phenomena(&[Phenomenon::Terrain]);
        for p in Phenomenon::ALL {
            assert_eq!(o.phenomenon(p), p == Phenomenon::Terrain, "{p}");
        }
    }
}
