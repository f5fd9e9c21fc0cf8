//! CartPole as Gymnasium draws it (`cartpole.py`, 600 × 400 at 125 px/m): a black cart on the
//! track, the pole from its axle, the axle — sized from the physics' constants. Action 0
//! pushes the cart left, 1 right: its action axes start at the cart.

use super::CartPoleState;
use super::physics::POLE_HALF_LENGTH;
use crate::scene::{ActionAxis, Rgba, Scene, ViewBox, rectangle};

/// Half the track Gymnasium shows (its x threshold), m.
const HALF_TRACK: f32 = super::X_THRESHOLD;
/// Gymnasium's cart: 50 × 30 px at 125 px/m.
const CART: [f32; 2] = [0.4, 0.24];
/// Gymnasium's pole width, 10 px.
const POLE_WIDTH: f32 = 0.08;
/// The axle above the cart's centre, a quarter of its height.
const AXLE_OFFSET: f32 = CART[1] / 4.0;

/// The length of a push's arrow, m (a little over the cart's width).
const PUSH_ARROW: f32 = 0.5;

const CART_COLOR: Rgba = Rgba::rgb(0, 0, 0);
const POLE_COLOR: Rgba = Rgba::rgb(202, 152, 101);
const AXLE_COLOR: Rgba = Rgba::rgb(129, 132, 203);

/// The scene of a cart-pole in `state` (x, ẋ, θ, θ̇).
pub(crate) fn scene(state: &CartPoleState) -> Scene {
    let (x, theta) = (state[0], state[2]);
    let view = ViewBox {
        x0: -HALF_TRACK,
        y0: -0.8,
        x1: HALF_TRACK,
        y1: 2.4,
    };
    let mut scene = Scene::new(view, Rgba::rgb(255, 255, 255));
    scene.line(
        0,
        vec![[-HALF_TRACK, 0.0], [HALF_TRACK, 0.0]],
        CART_COLOR,
        0.008,
    );
    scene.polygon(1, rectangle([x, 0.0], CART[0], CART[1], 0.0), CART_COLOR);
    let axle = [x, AXLE_OFFSET];
    let length = 2.0 * POLE_HALF_LENGTH;
    let (s, c) = theta.sin_cos();
    let middle = [axle[0] + s * length / 2.0, axle[1] + c * length / 2.0];
    scene.polygon(2, rectangle(middle, POLE_WIDTH, length, -theta), POLE_COLOR);
    scene.circle(3, axle, POLE_WIDTH / 2.0, AXLE_COLOR);
    scene.actions = [-PUSH_ARROW, PUSH_ARROW]
        .map(|dx| ActionAxis {
            origin: [x, 0.0],
            direction: [dx, 0.0],
        })
        .to_vec();
    scene
}
