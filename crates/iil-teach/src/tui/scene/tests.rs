//! Each scene drawn into a buffer from a known state: the parts appear at the cells their world
//! positions map to, in their colours, and not where they are not.

use iil_envs::kuka::TARGET_POSITIONS;
use iil_envs::{Action, Options, make};
use ratatui::{buffer::Buffer, layout::Rect, style::Color};

use super::{
    Scene, Viewport,
    cartpole::{CART_COLOR, CartPoleScene, POLE_COLOR, PUSH_COLOR},
    kuka::{KukaScene, TARGET_COLOR as KUKA_TARGET, TIP_COLOR},
    lander::{CONTACT_COLOR, FLAME_COLOR, GROUND_COLOR, HULL_COLOR, LEG_COLOR, LanderScene},
    reacher::{ARM_COLOR, FINGERTIP_COLOR, ReacherScene, TARGET_COLOR},
};
use crate::protocol::{Clock, FeedbackSpace, Ready};

const AREA: Rect = Rect::new(0, 0, 100, 30);

fn ready(env: &str, names: &[&str]) -> Ready {
    Ready {
        protocol: 1,
        env: env.into(),
        observation_space: iil_envs::Space::uniform_box(1, -1.0, 1.0),
        action_space: iil_envs::Space::Discrete { n: 2 },
        state_names: names.iter().map(|s| s.to_string()).collect(),
        feedback: FeedbackSpace::DiscreteAction { n: 2 },
        keys: vec![],
        clock: Clock::Lockstep,
        late_ticks: 0,
    }
}

fn draw(scene: &Scene, state: &[f32], proposed: &Action, area: Rect) -> Buffer {
    let mut buf = Buffer::empty(area);
    scene.render(state, proposed, area, &mut buf);
    buf
}

/// The cell a world point is painted in (the canvas' rounding to the braille grid).
fn cell(view: &Viewport, area: Rect, p: [f64; 2]) -> (u16, u16) {
    let (dots_x, dots_y) = (f64::from(area.width) * 2.0, f64::from(area.height) * 4.0);
    let dx = ((p[0] - view.x[0]) * (dots_x - 1.0) / (view.x[1] - view.x[0])).round();
    let dy = ((view.y[1] - p[1]) * (dots_y - 1.0) / (view.y[1] - view.y[0])).round();
    (area.x + (dx as u16) / 2, area.y + (dy as u16) / 4)
}

/// Some cell within one cell of `at` is painted in `color`.
fn painted_near(buf: &Buffer, at: (u16, u16), color: Color) -> bool {
    let area = buf.area;
    (at.0.saturating_sub(1)..=at.0 + 1).any(|x| {
        (at.1.saturating_sub(1)..=at.1 + 1).any(|y| {
            x < area.right()
                && y < area.bottom()
                && buf[(x, y)].fg == color
                && buf[(x, y)].symbol() != " "
        })
    })
}

/// The cells painted in `color`.
fn cells_of(buf: &Buffer, color: Color) -> Vec<(u16, u16)> {
    let area = buf.area;
    let mut out = Vec::new();
    for y in area.top()..area.bottom() {
        for x in area.left()..area.right() {
            if buf[(x, y)].fg == color && buf[(x, y)].symbol() != " " {
                out.push((x, y));
            }
        }
    }
    out
}

#[test]
fn viewports_keep_proportions_and_contain_the_region() {
    for area in [AREA, Rect::new(0, 0, 40, 40), Rect::new(3, 2, 10, 3)] {
        let v = Viewport::fit([-1.0, 3.0], [0.0, 1.0], area);
        assert!(v.x[0] <= -1.0 && v.x[1] >= 3.0 && v.y[0] <= 0.0 && v.y[1] >= 1.0);
        let per_x = (v.x[1] - v.x[0]) / (f64::from(area.width) * 2.0);
        let per_y = (v.y[1] - v.y[0]) / (f64::from(area.height) * 4.0);
        assert!((per_x - per_y).abs() < 1e-12, "{v:?}");
    }
}

#[test]
fn cartpole_cart_and_pole_are_where_the_state_puts_them() {
    let ready = ready("CartPole-v0", &["x", "x_dot", "theta", "theta_dot"]);
    let scene = Scene::for_env(&ready);
    assert!(matches!(scene, Scene::CartPole(_)));
    let view = CartPoleScene::viewport(AREA);
    for (x, theta) in [(1.0, 0.3), (-1.5, -0.2)] {
        let buf = draw(
            &scene,
            &[x as f32, 0.0, theta as f32, 0.0],
            &Action::Discrete(1),
            AREA,
        );
        assert!(painted_near(&buf, cell(&view, AREA, [x, 0.0]), CART_COLOR));
        assert!(!painted_near(
            &buf,
            cell(&view, AREA, [-x, 0.0]),
            CART_COLOR
        ));
        let [_, tip] = CartPoleScene::pole(x, theta);
        assert!(
            painted_near(&buf, cell(&view, AREA, tip), POLE_COLOR),
            "tip of {x} {theta}"
        );
        let mirrored = [2.0 * x - tip[0], tip[1]];
        assert!(!painted_near(&buf, cell(&view, AREA, mirrored), POLE_COLOR));
        // The pole's highest cells lean the way theta says.
        let pole = cells_of(&buf, POLE_COLOR);
        let top = pole.iter().min_by_key(|c| c.1).unwrap();
        let cart_column = cell(&view, AREA, [x, 0.0]).0;
        assert_eq!(top.0 > cart_column, theta > 0.0, "{top:?} vs {cart_column}");
    }
}

#[test]
fn cartpole_arrow_shows_the_proposed_push() {
    let scene = Scene::for_env(&ready("CartPole-v1", &["x", "x_dot", "theta", "theta_dot"]));
    let view = CartPoleScene::viewport(AREA);
    let cart = cell(&view, AREA, [0.0, 0.0]).0;
    for (action, right) in [(0, false), (1, true)] {
        let buf = draw(&scene, &[0.0; 4], &Action::Discrete(action), AREA);
        let arrow = cells_of(&buf, PUSH_COLOR);
        assert!(!arrow.is_empty());
        assert!(
            arrow.iter().all(|c| (c.0 > cart) == right),
            "{action}: {arrow:?}"
        );
    }
}

#[test]
fn reacher_links_fingertip_and_target_are_drawn_at_their_positions() {
    let ready = ready(
        "Reacher-v5",
        &[
            "q0",
            "q1",
            "q0_dot",
            "q1_dot",
            "goal_x",
            "goal_y",
            "fingertip_x",
            "fingertip_y",
        ],
    );
    let scene = Scene::for_env(&ready);
    let view = ReacherScene::viewport(AREA);
    // Shoulder along +x, elbow bent 90° up: the fingertip at (0.1, 0.11).
    let state = [
        0.0,
        std::f32::consts::FRAC_PI_2,
        0.0,
        0.0,
        -0.1,
        -0.12,
        0.1,
        0.11,
    ];
    let buf = draw(&scene, &state, &Action::Continuous(vec![0.0, 0.0]), AREA);
    assert!(painted_near(
        &buf,
        cell(&view, AREA, [0.1, 0.11]),
        FINGERTIP_COLOR
    ));
    assert!(painted_near(
        &buf,
        cell(&view, AREA, [-0.1, -0.12]),
        TARGET_COLOR
    ));
    assert!(painted_near(
        &buf,
        cell(&view, AREA, [0.05, 0.0]),
        ARM_COLOR
    ));
    assert!(painted_near(
        &buf,
        cell(&view, AREA, [0.1, 0.055]),
        ARM_COLOR
    ));
    assert!(!painted_near(
        &buf,
        cell(&view, AREA, [-0.1, 0.11]),
        FINGERTIP_COLOR
    ));
    assert!(!painted_near(
        &buf,
        cell(&view, AREA, [0.1, -0.12]),
        TARGET_COLOR
    ));
}

#[test]
fn reacher_elbow_is_the_envs_elbow() {
    // The second link, from the drawn elbow to the env's fingertip, is 0.11 m long whatever
    // the pose: the drawing's first link is the env's.
    let mut env = make("Reacher-v5", &Options::new()).unwrap();
    for seed in 0..5 {
        env.reset(Some(seed), None).unwrap();
        for _ in 0..10 {
            let action = env.expert();
            env.step(&action).unwrap();
        }
        let s = env.state();
        let elbow = ReacherScene::elbow(f64::from(s[0]));
        let link = (f64::from(s[6]) - elbow[0]).hypot(f64::from(s[7]) - elbow[1]);
        assert!((link - 0.11).abs() < 1e-4, "seed {seed}: {link}");
    }
}

#[test]
fn lander_hull_pad_and_flames_follow_state_and_action() {
    let mut env = make("LunarLander-v3", &Options::new()).unwrap();
    env.reset(Some(0), None).unwrap();
    let names: Vec<&str> = env.spec().state_names.clone();
    let scene = Scene::for_env(&ready("LunarLander-v3", &names));
    assert!(matches!(scene, Scene::Lander(_)));
    let view = LanderScene::viewport(AREA);
    let mut state = env.state();
    // Put the lander at (5, 8), upright, legs in the air.
    state[0] = 5.0;
    state[1] = 8.0;
    state[4] = 0.0;
    let (pad1, pad2, pad_y) = (
        f64::from(state[10]),
        f64::from(state[11]),
        f64::from(state[12]),
    );
    let buf = draw(&scene, &state, &Action::Discrete(2), AREA);
    assert!(painted_near(
        &buf,
        cell(&view, AREA, [5.0 - 17.0 / 30.0, 8.0]),
        HULL_COLOR
    ));
    assert!(painted_near(
        &buf,
        cell(&view, AREA, [5.0 + 17.0 / 30.0, 8.0]),
        HULL_COLOR
    ));
    assert!(!painted_near(
        &buf,
        cell(&view, AREA, [15.0, 8.0]),
        HULL_COLOR
    ));
    assert!(painted_near(
        &buf,
        cell(&view, AREA, [pad1, pad_y + 1.0]),
        GROUND_COLOR
    ));
    assert!(painted_near(
        &buf,
        cell(&view, AREA, [pad2, pad_y + 1.0]),
        GROUND_COLOR
    ));
    assert!(!cells_of(&buf, LEG_COLOR).is_empty() && cells_of(&buf, CONTACT_COLOR).is_empty());
    // Main engine: the flame below the hull.
    let flame = cells_of(&buf, FLAME_COLOR);
    let hull_bottom = cell(&view, AREA, [5.0, 8.0 - 10.0 / 30.0]).1;
    assert!(
        !flame.is_empty() && flame.iter().all(|c| c.1 >= hull_bottom),
        "{flame:?}"
    );
    // No engine: no flame. Action 1 (push towards −x): the flame on the +x side.
    assert!(
        cells_of(
            &draw(&scene, &state, &Action::Discrete(0), AREA),
            FLAME_COLOR
        )
        .is_empty()
    );
    let centre = cell(&view, AREA, [5.0, 8.0]).0;
    let side = cells_of(
        &draw(&scene, &state, &Action::Discrete(1), AREA),
        FLAME_COLOR,
    );
    assert!(
        !side.is_empty() && side.iter().all(|c| c.0 > centre),
        "{side:?}"
    );
    let side = cells_of(
        &draw(&scene, &state, &Action::Continuous(vec![0.0, 0.9]), AREA),
        FLAME_COLOR,
    );
    assert!(
        !side.is_empty() && side.iter().all(|c| c.0 < centre),
        "{side:?}"
    );
}

#[test]
fn lander_legs_drawn_on_the_ground_when_the_env_says_they_touch() {
    let mut env = make("LunarLander-v3", &Options::new()).unwrap();
    env.reset(Some(0), None).unwrap();
    let names: Vec<&str> = env.spec().state_names.clone();
    let scene = Scene::for_env(&ready("LunarLander-v3", &names));
    let mut state = env.state();
    for _ in 0..1000 {
        if state[6] > 0.5 && state[7] > 0.5 {
            break;
        }
        let action = env.expert();
        if env.step(&action).unwrap().done() {
            break;
        }
        state = env.state();
    }
    assert!(
        state[6] > 0.5 && state[7] > 0.5,
        "the expert lands: {state:?}"
    );
    let s = |i: usize| f64::from(state[i]);
    for leg in 0..2 {
        let [_, foot] = LanderScene::leg([s(0), s(1)], s(4), leg, s(8 + leg));
        // The foot's end is within the leg's half width (and Box2D's skin) of the pad.
        assert!(
            (foot[1] - s(12)).abs() < 0.1,
            "leg {leg}: foot {foot:?}, pad {}",
            s(12)
        );
    }
    let buf = draw(&scene, &state, &Action::Discrete(0), AREA);
    assert!(!cells_of(&buf, CONTACT_COLOR).is_empty());
}

#[test]
fn kuka_tip_and_target_appear_in_both_views() {
    let mut list = vec!["q1"; 14];
    list.extend([
        "tip_x",
        "tip_y",
        "tip_z",
        "target_x",
        "target_y",
        "target_z",
        "target_index",
    ]);
    let scene = Scene::for_env(&ready("KukaReach-v0", &list));
    assert!(matches!(scene, Scene::Kuka(_)));
    let target = TARGET_POSITIONS[1].map(f64::from);
    let mut state = vec![0.0f32; 21];
    state[14..17].copy_from_slice(&[0.7, -0.25, 0.5]);
    state[17..20].copy_from_slice(&TARGET_POSITIONS[1]);
    state[20] = 1.0;
    let buf = draw(&scene, &state, &Action::Discrete(0), AREA);
    let [(_, top, top_view), (_, side, side_view)] = KukaScene::panels(AREA);
    assert!(painted_near(
        &buf,
        cell(&top_view, top, [0.7, -0.25]),
        TIP_COLOR
    ));
    assert!(painted_near(
        &buf,
        cell(&side_view, side, [0.7, 0.5]),
        TIP_COLOR
    ));
    assert!(painted_near(
        &buf,
        cell(&top_view, top, [target[0], target[1]]),
        KUKA_TARGET
    ));
    assert!(painted_near(
        &buf,
        cell(&side_view, side, [target[0], target[2]]),
        KUKA_TARGET
    ));
    // The other three places are not the current target.
    let other = TARGET_POSITIONS[2].map(f64::from);
    assert!(!painted_near(
        &buf,
        cell(&top_view, top, [other[0], other[1]]),
        KUKA_TARGET
    ));
    assert!(!painted_near(
        &buf,
        cell(&top_view, top, [0.7, 0.25]),
        TIP_COLOR
    ));
}

#[test]
fn envs_without_a_drawing_and_short_states_list_the_values() {
    let text = |buf: &Buffer| -> String {
        (0..buf.area.height)
            .map(|y| {
                (0..buf.area.width)
                    .map(|x| buf[(x, y)].symbol())
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let scene = Scene::for_env(&ready("Pendulum-v1", &["cos", "sin", "omega"]));
    assert!(matches!(scene, Scene::State(_)));
    let buf = draw(
        &scene,
        &[1.0, 0.0, -2.5],
        &Action::Continuous(vec![0.0]),
        AREA,
    );
    assert!(text(&buf).contains("omega =   -2.5000"), "{}", text(&buf));
    // A cart-pole state without theta: no drawing.
    assert!(matches!(
        Scene::for_env(&ready("CartPole-v0", &["x", "x_dot"])),
        Scene::State(_)
    ));
    // A state shorter than the scene needs: its values by index.
    let scene = Scene::for_env(&ready("CartPole-v0", &["x", "x_dot", "theta", "theta_dot"]));
    let buf = draw(&scene, &[0.5], &Action::Discrete(0), AREA);
    assert!(
        text(&buf).contains("state[0] =    0.5000"),
        "{}",
        text(&buf)
    );
}
