//! The lander as Gymnasium draws it (`lunar_lander.py`, 600 × 400 at 30 px/m): black sky over
//! the white moon, the helipad's flags, the purple hull and legs at their bodies' poses (a leg
//! touching the ground lit), and the flames of the engines the last action fired. The action
//! axes start at the hull's centre and point the way each engine pushes it (the engines' own
//! impulses: the main engine along the body's up axis, the side engines along its x axis).

use rapier2d::prelude::{Pose, Vector};

use super::engines::{Throttle, main_engine, side_engine};
use super::episode::Episode;
use super::world::{H, LANDER_POLY, LEG_H, LEG_W, SCALE, W};
use crate::scene::{ActionAxis, Rgba, Scene, ViewBox};

/// The length of a full-power engine's arrow, m.
const PUSH_ARROW: f32 = 1.6;

const SKY: Rgba = Rgba::rgb(0, 0, 0);
const MOON: Rgba = Rgba::rgb(255, 255, 255);
const BODY: Rgba = Rgba::rgb(128, 102, 230);
const OUTLINE: Rgba = Rgba::rgb(77, 77, 128);
const TOUCHING: Rgba = Rgba::rgb(102, 204, 102);
const FLAG: Rgba = Rgba::rgb(204, 204, 0);
const FLAME: Rgba = Rgba::rgb(255, 153, 26);

/// The scene of `episode` with the engines of `throttle` burning, with the action axes of the
/// `continuous` lander ([main, lateral]) or the discrete one (nothing, left, main, right).
pub(super) fn scene(episode: &Episode, throttle: Throttle, continuous: bool) -> Scene {
    let view = ViewBox {
        x0: 0.0,
        y0: 0.0,
        x1: W,
        y1: H,
    };
    let mut scene = Scene::new(view, SKY);
    let terrain = &episode.terrain;
    let mut ground: Vec<[f32; 2]> = terrain.points.iter().map(|p| [p.x, p.y]).collect();
    ground.extend([[W, 0.0], [0.0, 0.0]]);
    scene.polygon(0, ground, MOON);
    for x in [terrain.helipad_x1, terrain.helipad_x2] {
        let (y1, y2) = (terrain.helipad_y, terrain.helipad_y + 50.0 / SCALE);
        scene.line(1, vec![[x, y1], [x, y2]], MOON, 1.0 / SCALE);
        let flag = vec![
            [x, y2],
            [x, y2 - 10.0 / SCALE],
            [x + 25.0 / SCALE, y2 - 5.0 / SCALE],
        ];
        scene.polygon(1, flag, FLAG);
    }
    let world = &episode.world;
    let hull = world.lander().position();
    flames(&mut scene, hull, throttle);
    let pixels = |pose: &Pose, corners: &[(f32, f32)]| -> Vec<[f32; 2]> {
        corners.iter().map(|&(x, y)| on(pose, x, y)).collect()
    };
    let contacts = world.leg_contacts();
    let leg = [
        (-LEG_W, -LEG_H),
        (LEG_W, -LEG_H),
        (LEG_W, LEG_H),
        (-LEG_W, LEG_H),
    ];
    for (handle, touching) in world.legs.iter().zip(contacts) {
        let pose = world.physics.bodies[*handle].position();
        let fill = if touching { TOUCHING } else { BODY };
        scene.polygon(3, pixels(pose, &leg), fill).stroke = Some((OUTLINE, 1.0 / SCALE));
    }
    scene.polygon(4, pixels(hull, &LANDER_POLY), BODY).stroke = Some((OUTLINE, 1.0 / SCALE));
    scene.actions = action_axes(episode, continuous);
    scene
}

/// Where the engines push the hull: from its centre along each engine's impulse (without
/// dispersion).
fn action_axes(episode: &Episode, continuous: bool) -> Vec<ActionAxis> {
    let pose = episode.world.lander_state();
    let axis = |impulse: Vector| {
        let push = impulse.normalize() * PUSH_ARROW;
        ActionAxis {
            origin: [pose.position.x, pose.position.y],
            direction: [push.x, push.y],
        }
    };
    let main = axis(main_engine(pose.position, pose.angle, 1.0, [0.0; 2]).impulse);
    let side = |direction: f32| {
        axis(side_engine(pose.position, pose.angle, 1.0, direction, [0.0; 2]).impulse)
    };
    if continuous {
        // Lateral > 0.5 fires the right engine (direction +1), < −0.5 the left one.
        vec![main, side(1.0)]
    } else {
        let nothing = ActionAxis {
            direction: [0.0; 2],
            ..main
        };
        vec![nothing, side(-1.0), main, side(1.0)]
    }
}

/// A flame per burning engine, its length the engine's power: the main one under the hull,
/// a side one pushing against the side it fires from.
fn flames(scene: &mut Scene, hull: &Pose, throttle: Throttle) {
    let at = |x: f32, y: f32| on(hull, x, y);
    if throttle.main > 0.0 {
        let length = 10.0 + 25.0 * throttle.main;
        let flame = vec![at(-6.0, -10.0), at(6.0, -10.0), at(0.0, -10.0 - length)];
        scene.polygon(2, flame, FLAME);
    }
    if throttle.side > 0.0 {
        // The right engine (direction +1) fires from the hull's right side outwards, pushing
        // the lander left (Gymnasium's particles leave at +ox, the impulse is −ox).
        let side = throttle.direction * 17.0;
        let tip = side + throttle.direction * (6.0 + 14.0 * throttle.side);
        let flame = vec![at(side, 3.0), at(side, -3.0), at(tip, 0.0)];
        scene.polygon(2, flame, FLAME);
    }
}

/// The world point of a body's point (`x`, `y`) given in Gymnasium's pixels.
fn on(pose: &Pose, x: f32, y: f32) -> [f32; 2] {
    let p = pose.transform_point(Vector::new(x / SCALE, y / SCALE));
    [p.x, p.y]
}
