//! Lunar lander: the ground at the pad's height with the two flags, the lander's hull at its
//! position and angle, its legs at their joint angles (green while touching the ground), and
//! the flames of the engines the agent's proposed action fires. The shapes are Gymnasium's
//! (`LANDER_POLY`, `LEG_AWAY`, `LEG_DOWN`, `LEG_H`, the 50 px flag poles, at 30 px/m).
//!
//! The state carries the pad (`helipad_x1`, `helipad_x2`, `helipad_surface_y`) but not the
//! random terrain beside it, so the ground is drawn flat at the pad's height.

use iil_envs::Action;
use ratatui::{buffer::Buffer, layout::Rect, style::Color};

use super::{Viewport, indices, line, placed, polygon, values};

/// Gymnasium's pixels per metre.
const SCALE: f64 = 30.0;
/// The viewport, 600 × 400 px (m).
pub const WORLD: [f64; 2] = [600.0 / SCALE, 400.0 / SCALE];
/// The hull, counter-clockwise, in the lander's frame (px).
const HULL: [[f64; 2]; 6] = [
    [-14.0, 17.0],
    [-17.0, 0.0],
    [-17.0, -10.0],
    [17.0, -10.0],
    [17.0, 0.0],
    [14.0, 17.0],
];
/// The leg joint's anchor in the leg's frame (px): `(side · LEG_AWAY, LEG_DOWN)`.
const LEG_ANCHOR: [f64; 2] = [20.0, 18.0];
/// Half the leg's length (px).
const LEG_HALF: f64 = 8.0;
/// Box2D's reference angle of the leg joints (`side · 0.05`).
const LEG_REFERENCE: f64 = 0.05;
/// Height of the flag poles (px).
const FLAG_HEIGHT: f64 = 50.0;
/// Height of the side engines in the lander's frame (px): `SIDE_ENGINE_HEIGHT`.
const SIDE_ENGINE_HEIGHT: f64 = 14.0;

/// The colour of the hull.
pub const HULL_COLOR: Color = Color::Magenta;
/// The colour of a leg in the air.
pub const LEG_COLOR: Color = Color::White;
/// The colour of a leg touching the ground.
pub const CONTACT_COLOR: Color = Color::Green;
/// The colour of the flames.
pub const FLAME_COLOR: Color = Color::LightRed;
/// The colour of the ground and the pad's flags.
pub const GROUND_COLOR: Color = Color::Yellow;

/// The engines the agent's action fires: main throttle and side throttle in [0, 1], and the
/// side engine's push direction (−1 towards −x, from the right side; +1 towards +x, from the
/// left side), as Gymnasium's `step` reads the action.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Engines {
    /// Main engine throttle.
    pub main: f64,
    /// Side engine throttle.
    pub side: f64,
    /// Side engine direction.
    pub direction: f64,
}

impl Engines {
    /// The engines of `action`: discrete 0 none, 1 the left-pointing side engine, 2 main,
    /// 3 the right-pointing one; continuous main > 0 at 50–100 %, |lateral| > 0.5 a side engine.
    pub fn of(action: &Action) -> Engines {
        let off = Engines {
            main: 0.0,
            side: 0.0,
            direction: 0.0,
        };
        match action {
            Action::Discrete(2) => Engines { main: 1.0, ..off },
            Action::Discrete(a @ (1 | 3)) => Engines {
                side: 1.0,
                direction: *a as f64 - 2.0,
                ..off
            },
            Action::Continuous(a) if a.len() == 2 => {
                let [main, lateral] = [a[0], a[1]].map(|v| f64::from(v).clamp(-1.0, 1.0));
                Engines {
                    main: if main > 0.0 { (main + 1.0) / 2.0 } else { 0.0 },
                    side: if lateral.abs() > 0.5 {
                        lateral.abs()
                    } else {
                        0.0
                    },
                    direction: lateral.signum(),
                }
            }
            _ => off,
        }
    }
}

/// Draws the lander from its pose, legs and the pad.
#[derive(Clone, Debug, PartialEq)]
pub struct LanderScene {
    index: [usize; 10],
}

impl LanderScene {
    /// The scene for a state with the lander's names (`iil_envs` lander `STATE_NAMES`).
    pub fn new(names: &[String]) -> Option<Self> {
        Some(LanderScene {
            index: indices(
                names,
                [
                    "x",
                    "y",
                    "angle",
                    "leg1_contact",
                    "leg2_contact",
                    "leg1_joint_angle",
                    "leg2_joint_angle",
                    "helipad_x1",
                    "helipad_x2",
                    "helipad_surface_y",
                ],
            )?,
        })
    }

    /// The world region shown in `area`: Gymnasium's viewport and the hull above its top.
    pub fn viewport(area: Rect) -> Viewport {
        Viewport::fit([0.0, WORLD[0]], [0.0, WORLD[1] + 0.7], area)
    }

    /// The two ends of leg `leg` (0: the +x side) for a lander at `origin` with `angle` and the
    /// leg's joint angle.
    pub fn leg(origin: [f64; 2], angle: f64, leg: usize, joint: f64) -> [[f64; 2]; 2] {
        let side = if leg == 0 { -1.0 } else { 1.0 };
        let leg_angle = angle + joint + side * LEG_REFERENCE;
        // The anchor (side · LEG_AWAY, LEG_DOWN) in the leg's frame is the lander's origin.
        let anchor = [side * LEG_ANCHOR[0] / SCALE, LEG_ANCHOR[1] / SCALE];
        let centre = placed(origin, leg_angle, [-anchor[0], -anchor[1]]);
        let half = LEG_HALF / SCALE;
        [
            placed(centre, leg_angle, [0.0, half]),
            placed(centre, leg_angle, [0.0, -half]),
        ]
    }

    pub(super) fn render(
        &self,
        state: &[f32],
        proposed: &Action,
        area: Rect,
        buf: &mut Buffer,
    ) -> Option<()> {
        let [x, y, angle, c1, c2, j1, j2, pad1, pad2, pad_y] = values(state, &self.index)?;
        let view = Self::viewport(area);
        let engines = Engines::of(proposed);
        view.draw(area, buf, |ctx| {
            line(ctx, [0.0, pad_y], [WORLD[0], pad_y], GROUND_COLOR);
            for pole in [pad1, pad2] {
                let top = pad_y + FLAG_HEIGHT / SCALE;
                line(ctx, [pole, pad_y], [pole, top], GROUND_COLOR);
                polygon(
                    ctx,
                    &[
                        [pole, top],
                        [pole, top - 10.0 / SCALE],
                        [pole + 25.0 / SCALE, top - 5.0 / SCALE],
                    ],
                    GROUND_COLOR,
                );
            }
            ctx.layer();
            let origin = [x, y];
            let at = |p: [f64; 2]| placed(origin, angle, [p[0] / SCALE, p[1] / SCALE]);
            let hull: Vec<[f64; 2]> = HULL.iter().map(|&p| at(p)).collect();
            polygon(ctx, &hull, HULL_COLOR);
            for (leg, (joint, contact)) in [(j1, c1), (j2, c2)].into_iter().enumerate() {
                let [top, foot] = Self::leg(origin, angle, leg, joint);
                let color = if contact > 0.5 {
                    CONTACT_COLOR
                } else {
                    LEG_COLOR
                };
                line(ctx, top, foot, color);
            }
            ctx.layer();
            if engines.main > 0.0 {
                let length = 10.0 + 25.0 * engines.main;
                line(
                    ctx,
                    at([0.0, -10.0]),
                    at([-5.0, -10.0 - length]),
                    FLAME_COLOR,
                );
                line(
                    ctx,
                    at([0.0, -10.0]),
                    at([5.0, -10.0 - length]),
                    FLAME_COLOR,
                );
                line(
                    ctx,
                    at([-5.0, -10.0 - length]),
                    at([5.0, -10.0 - length]),
                    FLAME_COLOR,
                );
            }
            if engines.side > 0.0 {
                // The flame leaves the side opposite to the push.
                let out = -engines.direction;
                let edge = out * HULL[4][0];
                let end = [
                    out * (HULL[4][0] + 5.0 + 15.0 * engines.side),
                    SIDE_ENGINE_HEIGHT,
                ];
                line(
                    ctx,
                    at([edge, SIDE_ENGINE_HEIGHT - 2.0]),
                    at(end),
                    FLAME_COLOR,
                );
                line(
                    ctx,
                    at([edge, SIDE_ENGINE_HEIGHT + 2.0]),
                    at(end),
                    FLAME_COLOR,
                );
            }
        });
        Some(())
    }
}
