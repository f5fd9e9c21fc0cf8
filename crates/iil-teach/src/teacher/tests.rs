//! Each scripted teacher against its definition in `docs/teachers.md`, "Scripted teachers", with a
//! person who always answers (p = 1, no dead zone, no errors, no delay) unless stated.

use iil_core::{Action, ActionCorrection, Feedback};
use iil_envs::{Env, Key, Keys, Options, make};
use serde_json::json;

use super::*;
use crate::contract::{Teacher, TeacherView};
use crate::convert::{action_correction, observation_vector, to_core_action, to_env_action};
use crate::person::{Person, PersonModel};

fn always() -> Person {
    Person::new(PersonModel::default(), 1).unwrap()
}

fn env(id: &str, options: serde_json::Value) -> Box<dyn Env> {
    let options: Options = serde_json::from_value(options).unwrap();
    let mut env = make(id, &options).unwrap();
    env.reset(Some(3), None).unwrap();
    env
}

fn ask(teacher: &mut dyn Teacher, env: &dyn Env, proposed: &Action) -> Option<Feedback> {
    teacher
        .feedback(TeacherView {
            env,
            obs: &[],
            proposed,
            t: 0,
        })
        .unwrap()
}

/// A cart-pole leaning right: the expert pushes right (action 1).
fn leaning_cartpole() -> Box<dyn Env> {
    env(
        "CartPole-v0",
        json!({"initial_state": [0.0, 0.0, 0.1, 0.2]}),
    )
}

#[test]
fn action_corrector_gives_the_expert_action_when_it_differs() {
    let env = leaning_cartpole();
    assert_eq!(env.expert(), iil_envs::Action::Discrete(1));
    let mut t = ActionCorrector::new(always());
    assert_eq!(
        ask(&mut t, env.as_ref(), &Action::Discrete(0)),
        Some(Feedback::Action(ActionCorrection::Discrete { action: 1 }))
    );
    assert_eq!(ask(&mut t, env.as_ref(), &Action::Discrete(1)), None);
}

#[test]
fn action_corrector_signs_outside_the_dead_zone() {
    let env = env("Reacher-v5", json!({}));
    let expert = to_core_action(&env.expert());
    let Action::Continuous(e) = &expert else {
        panic!()
    };
    let model = PersonModel {
        dead_zone: 0.1,
        ..PersonModel::default()
    };
    let mut t = ActionCorrector::new(Person::new(model, 0).unwrap());
    // Far below the expert in dim 0, within the dead zone in dim 1.
    let proposed = Action::Continuous(vec![e[0] - 0.5, e[1] + 0.05]);
    assert_eq!(
        ask(&mut t, env.as_ref(), &proposed),
        Some(Feedback::Action(ActionCorrection::Shift {
            h: vec![Some(1.0), None]
        }))
    );
    assert_eq!(ask(&mut t, env.as_ref(), &expert), None);
}

#[test]
fn state_corrector_looks_ahead_with_clones_of_the_env() {
    let env = leaning_cartpole();
    let before = env.state();
    let mut t = StateCorrector::new(always(), env.as_ref()).unwrap();
    let Some(Feedback::State(h)) = ask(&mut t, env.as_ref(), &Action::Discrete(0)) else {
        panic!("no state correction")
    };
    // h = sign(φ(s'_expert) − φ(s'_agent)), φ the pole tip's velocity.
    let phi_after = |a: usize| {
        let mut clone = env.boxed_clone();
        let step = clone.step(&iil_envs::Action::Discrete(a)).unwrap();
        let (mut obs, mut phi) = (Vec::new(), [0.0]);
        observation_vector(&step.obs, &mut obs);
        env.feedback().features(&obs, &mut phi);
        phi[0]
    };
    assert_eq!(h, vec![Some((phi_after(1) - phi_after(0)).signum())]);
    assert_eq!(env.state(), before, "the teacher stepped the real env");
    assert_eq!(ask(&mut t, env.as_ref(), &Action::Discrete(1)), None);
}

#[test]
fn state_corrector_on_reacher_points_from_the_fingertip_to_the_goal() {
    let env = env("ReacherFixedGoal-v5", json!({}));
    let s = env.state();
    let names = &env.spec().state_names;
    let at = |n: &str| s[names.iter().position(|x| *x == n).unwrap()];
    let want = vec![
        Some((at("goal_x") - at("fingertip_x")).signum()),
        Some((at("goal_y") - at("fingertip_y")).signum()),
    ];
    let mut t = StateCorrector::new(always(), env.as_ref()).unwrap();
    let proposed = Action::Continuous(vec![0.0, 0.0]);
    assert_eq!(
        ask(&mut t, env.as_ref(), &proposed),
        Some(Feedback::State(want))
    );
}

#[test]
fn state_corrector_on_reacher_holds_the_axis_inside_the_dead_zone() {
    let model = PersonModel {
        dead_zone: 0.01,
        ..PersonModel::default()
    };
    // Fingertip at (0.21, 0): the goal 5 mm off in y (inside the dead zone), 10 cm off in x.
    let env = env(
        "ReacherFixedGoal-v5",
        json!({"initial_qpos": [0.0, 0.0], "initial_qvel": [0.0, 0.0], "goal": [0.11, 0.005]}),
    );
    let mut t = StateCorrector::new(Person::new(model, 1).unwrap(), env.as_ref()).unwrap();
    let proposed = Action::Continuous(vec![0.0, 0.0]);
    assert_eq!(
        ask(&mut t, env.as_ref(), &proposed),
        Some(Feedback::State(vec![Some(-1.0), Some(0.0)]))
    );
}

#[test]
fn two_level_state_corrector_uses_fine_keys_near_the_goal_and_hold_on_it() {
    let proposed = Action::Continuous(vec![0.0, 0.0]);
    let model = PersonModel {
        dead_zone: 0.01,
        ..PersonModel::default()
    };
    // The arm stretched along +x (fingertip at (0.21, 0)), the goal `dx` from it along x; y,
    // on the goal, is held.
    for (dx, want) in [
        (-0.2, vec![Some(-1.0), Some(0.0)]),
        (-0.03, vec![Some(-0.25), Some(0.0)]),
        (0.03, vec![Some(0.25), Some(0.0)]),
        (0.0, vec![Some(0.0), Some(0.0)]),
    ] {
        let env = env(
            "ReacherFixedGoal-v5",
            json!({"initial_qpos": [0.0, 0.0], "initial_qvel": [0.0, 0.0], "goal": [0.21 + dx, 0.0]}),
        );
        let mut t = StateCorrector::new(Person::new(model.clone(), 1).unwrap(), env.as_ref())
            .unwrap()
            .two_level(0.05, 0.25)
            .unwrap();
        assert_eq!(
            ask(&mut t, env.as_ref(), &proposed),
            Some(Feedback::State(want)),
            "goal {dx} from the fingertip"
        );
    }
    let cartpole = leaning_cartpole();
    let refused = StateCorrector::new(always(), cartpole.as_ref())
        .unwrap()
        .two_level(0.05, 0.25);
    assert!(refused.is_err());
}

#[test]
fn naive_keyboard_presses_the_cartesian_arrows_through_the_joint_mapping() {
    let env = env("ReacherFixedGoal-v5", json!({}));
    let offset = GoalView::new(env.as_ref(), "test")
        .unwrap()
        .offset(env.as_ref());
    let keys: Vec<Key> = [
        (offset[0] > 0.0).then_some(Key::Right),
        (offset[0] < 0.0).then_some(Key::Left),
        (offset[1] > 0.0).then_some(Key::Up),
        (offset[1] < 0.0).then_some(Key::Down),
    ]
    .into_iter()
    .flatten()
    .collect();
    let want = env
        .feedback()
        .action_correction(Keys::new(&keys), 0.25)
        .map(|c| Feedback::Action(action_correction(c)));
    let mut t = NaiveKeyboard::new(always(), env.as_ref(), 0.25).unwrap();
    let proposed = Action::Continuous(vec![0.0, 0.0]);
    assert_eq!(ask(&mut t, env.as_ref(), &proposed), want);
    assert!(want.is_some());
    assert!(NaiveKeyboard::new(always(), leaning_cartpole().as_ref(), 0.25).is_err());
}

#[test]
fn intervener_takes_over_and_holds_control() {
    let env = leaning_cartpole();
    let mut t = Intervener::new(always(), 0.0, 3, 0);
    let expert = Some(Feedback::Intervention(Action::Discrete(1)));
    assert_eq!(ask(&mut t, env.as_ref(), &Action::Discrete(0)), expert);
    // The agent now agrees, but the teacher keeps control for 3 steps in all.
    assert_eq!(ask(&mut t, env.as_ref(), &Action::Discrete(1)), expert);
    assert_eq!(ask(&mut t, env.as_ref(), &Action::Discrete(1)), expert);
    assert_eq!(ask(&mut t, env.as_ref(), &Action::Discrete(1)), None);
    t.new_episode();
    assert_eq!(ask(&mut t, env.as_ref(), &Action::Discrete(1)), None);
}

#[test]
fn intervener_noise_stays_in_the_box() {
    let env = env("Reacher-v5", json!({}));
    let mut t = Intervener::new(always(), 5.0, 1, 0);
    let Some(Feedback::Intervention(Action::Continuous(a))) =
        ask(&mut t, env.as_ref(), &Action::Continuous(vec![1.0, 1.0]))
    else {
        panic!()
    };
    assert!(a.iter().all(|x| (-1.0..=1.0).contains(x)), "{a:?}");
}

#[test]
fn direct_controller_drives_every_step() {
    let mut env = leaning_cartpole();
    let mut t = DirectController::new(always(), env.as_ref()).unwrap();
    let mut total = 0.0;
    for _ in 0..200 {
        let Some(Feedback::Intervention(a)) = ask(&mut t, env.as_ref(), &Action::Discrete(0))
        else {
            panic!("the direct controller must act every step")
        };
        let step = env.step(&to_env_action(&a)).unwrap();
        total += step.reward;
        if step.done() {
            break;
        }
    }
    // A person who always answers and never errs is the expert.
    assert_eq!(total, 200.0);
}

#[test]
fn config_builds_every_kind_and_checks_its_knobs() {
    let reacher = env("ReacherFixedGoal-v5", json!({}));
    let config = TeacherConfig::default();
    for kind in TeacherKind::ALL {
        config.build(kind, reacher.as_ref(), 0).unwrap();
    }
    let bad = TeacherConfig {
        min_steps: 0,
        ..TeacherConfig::default()
    };
    let e = bad
        .build(TeacherKind::Intervener, reacher.as_ref(), 0)
        .err()
        .unwrap();
    assert!(e.to_string().contains("min_steps"), "{e}");
    let overrides = PersonOverrides {
        error_rate: Some(0.3),
        ..PersonOverrides::default()
    };
    let m = overrides.apply(PersonModel::oracle());
    assert_eq!((m.p0, m.dead_zone, m.error_rate), (0.6, 0.1, 0.3));
}
