//! Every env's scene says where its actions act (`Scene::actions`): one axis per action of a
//! discrete space, one per component of a box, and each arrow points the way its action moves
//! the body it starts at.

use iil_envs::scene::{ActionAxis, Scene};
use iil_envs::{Action, Env, Options, REGISTRY, Space, make};

/// How many steps an action is held to see where it moves the body.
const STEPS: usize = 3;

fn scene(env: &mut dyn Env) -> Scene {
    env.scene().expect("every env draws a scene")
}

/// Where axis `i`'s origin is after `STEPS` steps of `action` from a fresh reset.
fn moved(id: &str, i: usize, action: &Action) -> [f32; 2] {
    let mut env = make(id, &Options::new()).unwrap();
    env.reset(Some(3), None).unwrap();
    for _ in 0..STEPS {
        if env.step(action).unwrap().done() {
            break;
        }
    }
    scene(env.as_mut()).actions[i].origin
}

fn dot(a: [f32; 2], b: [f32; 2]) -> f32 {
    a[0] * b[0] + a[1] * b[1]
}

#[test]
fn each_action_has_an_axis_pointing_where_it_moves_the_body() {
    for r in REGISTRY {
        let mut env = make(r.id, &Options::new()).unwrap();
        env.reset(Some(3), None).unwrap();
        let axes: Vec<ActionAxis> = scene(env.as_mut()).actions;
        let space = env.spec().action_space.clone();
        let (n, discrete) = match &space {
            Space::Discrete { n } => (*n, true),
            Space::Box { low, .. } => (low.len(), false),
            Space::Image { .. } => unreachable!("no image action space"),
        };
        assert_eq!(axes.len(), n, "{}", r.id);
        for (i, axis) in axes.iter().enumerate() {
            if axis.direction == [0.0, 0.0] {
                continue;
            }
            // The action along axis i against a baseline: a box's zero, a discrete space's
            // action that pushes nothing, or else the one most opposite.
            let (push, baseline) = if discrete {
                let other = (0..n)
                    .filter(|&j| j != i)
                    .min_by(|&a, &b| {
                        let key = |j: usize| match axes[j].direction {
                            [0.0, 0.0] => f32::NEG_INFINITY,
                            d => dot(d, axis.direction),
                        };
                        key(a).total_cmp(&key(b))
                    })
                    .unwrap();
                (Action::Discrete(i), Action::Discrete(other))
            } else {
                let mut a = vec![0.0; n];
                a[i] = 1.0;
                (Action::Continuous(a), Action::Continuous(vec![0.0; n]))
            };
            let (p, b) = (moved(r.id, i, &push), moved(r.id, i, &baseline));
            let along = dot([p[0] - b[0], p[1] - b[1]], axis.direction);
            assert!(along > 0.0, "{} axis {i}: {p:?} against {b:?}", r.id);
        }
    }
}

#[test]
fn an_arrow_runs_along_its_axis_and_a_box_action_scales_it() {
    let mut env = make("LunarLanderContinuous-v3", &Options::new()).unwrap();
    env.reset(Some(0), None).unwrap();
    let scene = scene(env.as_mut());
    let arrows = scene.action_arrows(&Action::Continuous(vec![0.5, 0.0]));
    // The zero component has no arrow; the main engine's is half its axis.
    assert_eq!(arrows.len(), 1);
    let (component, [tail, head]) = arrows[0];
    assert_eq!(component, 0);
    let axis = scene.actions[0];
    assert_eq!(tail, axis.origin);
    let half = [
        axis.origin[0] + 0.5 * axis.direction[0],
        axis.origin[1] + 0.5 * axis.direction[1],
    ];
    assert!((head[0] - half[0]).abs() < 1e-6 && (head[1] - half[1]).abs() < 1e-6);
    // The discrete lander's "do nothing" pushes nothing: no arrow.
    let mut env = make("LunarLander-v3", &Options::new()).unwrap();
    env.reset(Some(0), None).unwrap();
    let scene = env.scene().unwrap();
    assert!(scene.action_arrows(&Action::Discrete(0)).is_empty());
    assert_eq!(scene.action_arrows(&Action::Discrete(2)).len(), 1);
    // Out of the axes: nothing.
    assert!(scene.action_arrows(&Action::Discrete(9)).is_empty());
}

#[test]
fn an_arrow_is_a_shaft_and_a_head_and_no_length_draws_nothing() {
    let mut env = make("CartPole-v0", &Options::new()).unwrap();
    env.reset(Some(0), None).unwrap();
    let mut scene = env.scene().unwrap();
    let before = scene.shapes.len();
    scene.arrow(
        200,
        [0.0, 1.0],
        [0.0, 1.0],
        iil_envs::scene::Rgba::rgb(255, 0, 255),
        0.05,
    );
    assert_eq!(scene.shapes.len(), before);
    scene.arrow(
        200,
        [0.0, 1.0],
        [1.0, 1.0],
        iil_envs::scene::Rgba::rgb(255, 0, 255),
        0.05,
    );
    assert_eq!(scene.shapes.len(), before + 2);
    let frame = scene.raster(600, 400);
    // The arrow crosses the middle of the picture at y = 1 m: magenta pixels there.
    let magenta = frame
        .rgb
        .chunks_exact(3)
        .filter(|p| *p == [255, 0, 255])
        .count();
    assert!(magenta > 100, "{magenta}");
}
