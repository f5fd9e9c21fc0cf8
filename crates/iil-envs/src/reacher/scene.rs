//! Reacher seen from above, coloured as `reacher.xml`: the arena and its walls, both links,
//! the fingertip and the target — the target always, though `ReacherFixedGoal-v5` hides it
//! from the agent's observation (a person teaching that task sees it). The two torques act at
//! the ends of their links: a positive one turns its link anticlockwise.

use super::arm::{LINK0_LENGTH, fingertip};
use crate::scene::{ActionAxis, Rgba, Scene, ViewBox};

/// The arena's walls stand at ±0.3 m; the view keeps them in.
const HALF_VIEW: f32 = 0.33;
const WALL: f32 = 0.3;
/// Capsule radii of `reacher.xml`: walls 0.02, links and fingertip 0.01, target 0.009, root
/// 0.011 m.
const WALL_RADIUS: f32 = 0.02;
const LINK_RADIUS: f32 = 0.01;
const TARGET_RADIUS: f32 = 0.009;
const ROOT_RADIUS: f32 = 0.011;

/// The length of a full torque's arrow, m.
const TORQUE_ARROW: f32 = 0.08;

const GROUND: Rgba = Rgba::rgb(230, 230, 230);
const WALLS: Rgba = Rgba::rgb(230, 102, 153);
const LINK: Rgba = Rgba::rgb(0, 102, 153);
const FINGERTIP: Rgba = Rgba::rgb(0, 204, 153);
const TARGET: Rgba = Rgba::rgb(230, 51, 51);

/// The scene of the arm at joint angles `q` reaching for `goal` (m).
pub(crate) fn scene(q: [f64; 2], goal: [f64; 2]) -> Scene {
    let view = ViewBox {
        x0: -HALF_VIEW,
        y0: -HALF_VIEW,
        x1: HALF_VIEW,
        y1: HALF_VIEW,
    };
    let mut scene = Scene::new(view, GROUND);
    let corners = [
        [-WALL, -WALL],
        [WALL, -WALL],
        [WALL, WALL],
        [-WALL, WALL],
        [-WALL, -WALL],
    ];
    scene.line(0, corners.to_vec(), WALLS, 2.0 * WALL_RADIUS);
    let elbow = [LINK0_LENGTH * q[0].cos(), LINK0_LENGTH * q[0].sin()];
    let tip = fingertip(q);
    let at = |p: [f64; 2]| [p[0] as f32, p[1] as f32];
    scene.circle(1, at(goal), TARGET_RADIUS, TARGET);
    scene.line(
        2,
        vec![[0.0, 0.0], at(elbow), at(tip)],
        LINK,
        2.0 * LINK_RADIUS,
    );
    scene.circle(3, [0.0, 0.0], ROOT_RADIUS, WALLS);
    scene.circle(3, at(tip), LINK_RADIUS, FINGERTIP);
    // Each torque's arrow at its link's end, square to the link, anticlockwise.
    let turns = |end: [f64; 2], angle: f64| ActionAxis {
        origin: at(end),
        direction: [-angle.sin() as f32, angle.cos() as f32].map(|c| c * TORQUE_ARROW),
    };
    scene.actions = vec![turns(elbow, q[0]), turns(tip, q[0] + q[1])];
    scene
}
