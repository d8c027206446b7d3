//! Vehicle bodies, shared by parked cars and moving traffic: a painted body and a glazed
//! cabin.

use crate::classes::class;
use crate::noise::Dice;
use crate::shapes::{Primitive, Shape, Surface};
use parry3d::math::Vector;

/// A car's paint: its diffuse reflectance at 905 nm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Paint(pub f32);

impl Paint {
    /// Paint colours in about the shares of German registrations (Kraftfahrt-Bundesamt
    /// colour statistics: black, grey and silver make most of the fleet, then white, blue,
    /// red), with near-infrared reflectances assumed per colour: black 0.05, blue 0.15,
    /// grey and silver 0.35, red 0.4, white 0.7.
    pub fn draw(dice: &mut Dice) -> Paint {
        let r = dice.unit();
        Paint(if r < 0.27 {
            0.05
        } else if r < 0.60 {
            0.35
        } else if r < 0.75 {
            0.7
        } else if r < 0.87 {
            0.15
        } else if r < 0.93 {
            0.4
        } else {
            0.3
        })
    }
}

/// A vehicle of length, width, height `size` standing at `at`: a painted body and a cabin
/// whose sides are glass.
pub(super) fn vehicle(
    out: &mut Vec<Primitive>,
    at: [f32; 3],
    yaw: f32,
    size: [f32; 3],
    semantic: u16,
    object: u64,
    paint: Paint,
) {
    let [x, y, z] = at;
    let [l, w, h] = size;
    let car_like = matches!(semantic, class::CAR | class::MOVING_CAR);
    let body_h = if car_like { h * 0.55 } else { h * 0.85 };
    let clearance = 0.25;
    out.push(Primitive {
        shape: Shape::Box {
            center: Vector::new(x, y, z + clearance + body_h * 0.5),
            yaw,
            half: Vector::new(l * 0.5, w * 0.5, body_h * 0.5),
        },
        semantic,
        object,
        surface: Surface::Matte(paint.0),
    });
    let (s, c) = yaw.sin_cos();
    let cabin_l = if car_like { l * 0.55 } else { l * 0.25 };
    let shift = if car_like {
        -0.05 * l
    } else {
        0.5 * l - 0.5 * cabin_l
    };
    let top_h = h - clearance - body_h;
    if top_h > 0.05 {
        out.push(Primitive {
            shape: Shape::Box {
                center: Vector::new(
                    x + shift * c,
                    y + shift * s,
                    z + clearance + body_h + top_h * 0.5,
                ),
                yaw,
                half: Vector::new(cabin_l * 0.5, w * 0.45, top_h * 0.5),
            },
            semantic,
            object,
            surface: Surface::Glazed(paint.0),
        });
    }
}
