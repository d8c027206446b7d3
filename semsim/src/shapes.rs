//! World primitives: yawed boxes, vertical cylinders and ellipsoids, each with a class and a
//! surface, and their exact ray intersections (entry, exit and surface normal).

use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector;

/// The geometry of a primitive, in world coordinates (z up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A box rotated by `yaw` about the vertical axis.
    Box {
        /// Centre.
        center: Vector,
        /// Rotation about z (radians).
        yaw: f32,
        /// Half extents along the box's own axes.
        half: Vector,
    },
    /// A vertical cylinder standing on `base`.
    Cylinder {
        /// Centre of the bottom disc.
        base: Vector,
        /// Radius.
        radius: f32,
        /// Height.
        height: f32,
    },
    /// An axis-aligned ellipsoid (tree crowns, bushes).
    Ellipsoid {
        /// Centre.
        center: Vector,
        /// Semi-axes along x, y, z.
        radii: Vector,
    },
}

/// How a primitive's surface returns a laser pulse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface {
    /// A diffuse (Lambertian) surface of this near-infrared reflectance in `[0, 1]`.
    Matte(f32),
    /// Foliage of this leaf reflectance: with porous vegetation on, rays enter it and stop
    /// at a random depth or pass through.
    Foliage(f32),
    /// A vehicle cabin: glass on its sides (hardly any diffuse return at 905 nm), paint of
    /// this reflectance on its roof.
    Glazed(f32),
}

impl Surface {
    /// The diffuse reflectance a ray meets on a face with unit `normal`.
    pub fn reflectance(&self, normal: Vector) -> f32 {
        match *self {
            Surface::Matte(r) | Surface::Foliage(r) => r,
            Surface::Glazed(r) if normal.z > 0.7 => r,
            Surface::Glazed(_) => GLASS_REFLECTANCE,
        }
    }
}

/// Diffuse reflectance of window glass at 905 nm. Clear glass transmits about 90% of a
/// near-infrared pulse and mirrors most of the rest away (Fresnel reflection, about 4% per
/// face at normal incidence), so little comes back diffusely; the value is assumed.
pub const GLASS_REFLECTANCE: f32 = 0.02;

/// One primitive of the world with its raw SemanticKITTI class.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primitive {
    /// Its geometry.
    pub shape: Shape,
    /// Raw SemanticKITTI class id.
    pub semantic: u16,
    /// The object it belongs to (primitives of one car share it); unique in the world.
    pub object: u64,
    /// How its surface returns a pulse.
    pub surface: Surface,
}

/// Where a ray crosses a shape: it enters at `t_in` (0 when it starts inside) through a face
/// with unit outward `normal`, and leaves at `t_out`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// Ray parameter of the entry.
    pub t_in: f32,
    /// Ray parameter of the exit.
    pub t_out: f32,
    /// Outward unit normal at the entry (minus the ray direction when the ray starts inside).
    pub normal: Vector,
}

impl Shape {
    /// The bounding box.
    pub fn aabb(&self) -> Aabb {
        match *self {
            Shape::Box { center, yaw, half } => {
                let (s, c) = yaw.sin_cos();
                let ex = (c * half.x).abs() + (s * half.y).abs();
                let ey = (s * half.x).abs() + (c * half.y).abs();
                let e = Vector::new(ex, ey, half.z);
                Aabb::new(center - e, center + e)
            }
            Shape::Cylinder {
                base,
                radius,
                height,
            } => Aabb::new(
                base - Vector::new(radius, radius, 0.0),
                base + Vector::new(radius, radius, height),
            ),
            Shape::Ellipsoid { center, radii } => Aabb::new(center - radii, center + radii),
        }
    }

    /// Where the ray `o + t d` (unit `d`) crosses the shape, if it enters within `max_t`.
    pub fn intersect(&self, o: Vector, d: Vector, max_t: f32) -> Option<Span> {
        self.prepare().intersect(o, d, max_t)
    }

    /// The shape ready for many ray casts (a box's rotation as sine and cosine).
    pub(crate) fn prepare(&self) -> Prepared {
        let (sin, cos) = match *self {
            Shape::Box { yaw, .. } => yaw.sin_cos(),
            _ => (0.0, 1.0),
        };
        Prepared {
            shape: *self,
            sin,
            cos,
        }
    }

    /// The entry of the ray `o + t d` (unit `d`) within `max_t`, as a ray parameter; a ray
    /// starting inside enters at 0.
    pub fn cast(&self, o: Vector, d: Vector, max_t: f32) -> Option<f32> {
        self.intersect(o, d, max_t).map(|s| s.t_in)
    }
}

/// A shape prepared for ray casts: a box's yaw as sine and cosine.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Prepared {
    shape: Shape,
    sin: f32,
    cos: f32,
}

impl Prepared {
    /// As [`Shape::intersect`].
    pub(crate) fn intersect(&self, o: Vector, d: Vector, max_t: f32) -> Option<Span> {
        let span = match self.shape {
            Shape::Box { center, half, .. } => {
                intersect_box(o - center, d, self.sin, self.cos, half)
            }
            Shape::Cylinder {
                base,
                radius,
                height,
            } => intersect_cylinder(o - base, d, radius, height),
            Shape::Ellipsoid { center, radii } => intersect_ellipsoid(o - center, d, radii),
        }?;
        (span.t_in <= max_t).then_some(span)
    }
}

/// Clips the parameter interval `[lo, hi]` of a ray to `t >= 0`; `None` when it is empty.
/// `normal` is the entry normal; a ray starting inside gets `-d`.
fn clip(lo: f32, hi: f32, normal: Vector, d: Vector) -> Option<Span> {
    if !(hi >= lo && hi >= 0.0) {
        return None;
    }
    Some(if lo >= 0.0 {
        Span {
            t_in: lo,
            t_out: hi,
            normal,
        }
    } else {
        Span {
            t_in: 0.0,
            t_out: hi,
            normal: -d,
        }
    })
}

/// Slab test in the box's own frame, rotated by the yaw of sine `s` and cosine `c`; `o`
/// relative to the centre.
fn intersect_box(o: Vector, d: Vector, s: f32, c: f32, half: Vector) -> Option<Span> {
    let to_local = |v: Vector| Vector::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z);
    let (ol, dl) = (to_local(o), to_local(d));
    let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
    let mut axis = 0;
    for k in 0..3 {
        let inv = 1.0 / dl[k];
        let t1 = (-half[k] - ol[k]) * inv;
        let t2 = (half[k] - ol[k]) * inv;
        let (near, far) = if t1 <= t2 { (t1, t2) } else { (t2, t1) };
        if near.is_nan() || far.is_nan() {
            // The ray runs inside the slab's plane: inside the slab or never in it.
            if ol[k].abs() > half[k] {
                return None;
            }
            continue;
        }
        if near > lo {
            lo = near;
            axis = k;
        }
        hi = hi.min(far);
    }
    let mut local_normal = Vector::ZERO;
    local_normal[axis] = -dl[axis].signum();
    let normal = Vector::new(
        c * local_normal.x - s * local_normal.y,
        s * local_normal.x + c * local_normal.y,
        local_normal.z,
    );
    clip(lo, hi, normal, d)
}

/// Vertical capped cylinder; `o` relative to the centre of the bottom disc.
fn intersect_cylinder(o: Vector, d: Vector, radius: f32, height: f32) -> Option<Span> {
    // Side: |o_xy + t d_xy| = r.
    let a = d.x * d.x + d.y * d.y;
    let b = o.x * d.x + o.y * d.y;
    let c = o.x * o.x + o.y * o.y - radius * radius;
    let (side_lo, side_hi) = if a > 1e-12 {
        let disc = b * b - a * c;
        if disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        ((-b - root) / a, (-b + root) / a)
    } else if c <= 0.0 {
        (f32::NEG_INFINITY, f32::INFINITY)
    } else {
        return None;
    };
    // Caps: 0 <= o.z + t d.z <= height.
    let (cap_lo, cap_hi) = if d.z.abs() > 1e-12 {
        let (t1, t2) = (-o.z / d.z, (height - o.z) / d.z);
        if t1 <= t2 { (t1, t2) } else { (t2, t1) }
    } else if (0.0..=height).contains(&o.z) {
        (f32::NEG_INFINITY, f32::INFINITY)
    } else {
        return None;
    };
    let (lo, hi) = (side_lo.max(cap_lo), side_hi.min(cap_hi));
    let normal = if side_lo >= cap_lo {
        let (x, y) = (o.x + side_lo * d.x, o.y + side_lo * d.y);
        Vector::new(x / radius, y / radius, 0.0)
    } else {
        Vector::new(0.0, 0.0, -d.z.signum())
    };
    clip(lo, hi, normal, d)
}

/// Axis-aligned ellipsoid as a unit sphere in scaled coordinates; `o` relative to the centre.
fn intersect_ellipsoid(o: Vector, d: Vector, radii: Vector) -> Option<Span> {
    let (os, ds) = (o / radii, d / radii);
    let a = ds.dot(ds);
    let b = os.dot(ds);
    let c = os.dot(os) - 1.0;
    let disc = b * b - a * c;
    if disc < 0.0 || a <= 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let (lo, hi) = ((-b - root) / a, (-b + root) / a);
    let p = o + d * lo;
    let normal = (p / (radii * radii)).normalize_or(Vector::Z);
    clip(lo, hi, normal, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(d: [f32; 3]) -> Vector {
        Vector::from(d).normalize()
    }

    #[test]
    fn yawed_box_is_hit_at_its_face() {
        let b = Shape::Box {
            center: Vector::new(10.0, 0.0, 1.0),
            yaw: std::f32::consts::FRAC_PI_2,
            half: Vector::new(2.0, 0.5, 1.0),
        };
        // Rotated by 90 degrees: 0.5 m deep along x.
        let s = b
            .intersect(Vector::new(0.0, 0.0, 1.0), Vector::X, 100.0)
            .unwrap();
        assert!((s.t_in - 9.5).abs() < 1e-4, "{s:?}");
        assert!((s.t_out - 10.5).abs() < 1e-4, "{s:?}");
        assert!((s.normal - Vector::new(-1.0, 0.0, 0.0)).length() < 1e-5);
        assert!(
            b.cast(Vector::new(0.0, 3.0, 1.0), Vector::X, 100.0)
                .is_none()
        );
        assert!(b.cast(Vector::new(0.0, 0.0, 1.0), Vector::X, 9.0).is_none());
        // From inside: at 0.
        assert_eq!(
            b.cast(Vector::new(10.0, 0.0, 1.0), Vector::Y, 100.0),
            Some(0.0)
        );
        let aabb = b.aabb();
        assert!((aabb.maxs.x - 10.5).abs() < 1e-4 && (aabb.maxs.y - 2.0).abs() < 1e-4);
    }

    #[test]
    fn cylinder_side_and_caps() {
        let c = Shape::Cylinder {
            base: Vector::new(5.0, 0.0, 0.0),
            radius: 0.5,
            height: 3.0,
        };
        let s = c
            .intersect(Vector::new(0.0, 0.0, 1.0), Vector::X, 100.0)
            .unwrap();
        assert!(
            (s.t_in - 4.5).abs() < 1e-4 && (s.t_out - 5.5).abs() < 1e-4,
            "{s:?}"
        );
        assert!((s.normal - Vector::new(-1.0, 0.0, 0.0)).length() < 1e-4);
        // Over the top: misses; from above: the cap.
        assert!(
            c.cast(Vector::new(0.0, 0.0, 3.5), Vector::X, 100.0)
                .is_none()
        );
        let s = c
            .intersect(Vector::new(5.0, 0.0, 10.0), -Vector::Z, 100.0)
            .unwrap();
        assert!((s.t_in - 7.0).abs() < 1e-4 && (s.t_out - 10.0).abs() < 1e-4);
        assert_eq!(s.normal, Vector::Z);
        // Grazing past the side.
        assert!(
            c.cast(Vector::new(0.0, 0.6, 1.0), Vector::X, 100.0)
                .is_none()
        );
        let slanted = c.cast(Vector::new(0.0, 0.0, 1.0), unit([1.0, 0.0, 0.3]), 100.0);
        assert!(slanted.is_some_and(|t| (t * unit([1.0, 0.0, 0.3]).x - 4.5).abs() < 1e-3));
    }

    #[test]
    fn ellipsoid_is_hit_at_its_semi_axis() {
        let e = Shape::Ellipsoid {
            center: Vector::new(0.0, 10.0, 5.0),
            radii: Vector::new(1.0, 2.0, 3.0),
        };
        let s = e
            .intersect(Vector::new(0.0, 0.0, 5.0), Vector::Y, 100.0)
            .unwrap();
        assert!(
            (s.t_in - 8.0).abs() < 1e-4 && (s.t_out - 12.0).abs() < 1e-4,
            "{s:?}"
        );
        assert!((s.normal + Vector::Y).length() < 1e-4);
        let t = e
            .cast(Vector::new(0.0, 10.0, 0.0), Vector::Z, 100.0)
            .unwrap();
        assert!((t - 2.0).abs() < 1e-4, "{t}");
    }

    #[test]
    fn glazed_cabins_have_glass_sides_and_a_painted_roof() {
        let s = Surface::Glazed(0.4);
        assert_eq!(s.reflectance(Vector::Z), 0.4);
        assert_eq!(s.reflectance(Vector::X), GLASS_REFLECTANCE);
        assert_eq!(Surface::Matte(0.3).reflectance(Vector::X), 0.3);
    }
}
