//! The `Env` contract, checked for every registered env: determinism, seeding, snapshots,
//! refusal of bad input, observations inside their space, a consistent spec, pictures.

use iil_envs::{Action, Env, EnvError, Observation, Options, REGISTRY, Space, Step, sample_action};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_pcg::Pcg64;

/// Steps per trajectory in these checks: enough to cross episode ends of the short envs.
const STEPS: usize = 120;

fn make(id: &str) -> Box<dyn Env> {
    iil_envs::make(id, &Options::new()).unwrap_or_else(|e| panic!("make({id}): {e}"))
}

/// An observation as exact bits (f32 compared by `to_bits`, so NaN and −0 count too).
fn bits(obs: &Observation) -> Vec<u32> {
    match obs {
        Observation::Vector(v) => v.iter().map(|x| x.to_bits()).collect(),
        Observation::Image(image) => image.rgb.iter().map(|&b| u32::from(b)).collect(),
    }
}

fn step_bits(step: &Step) -> StepBits {
    (
        bits(&step.obs),
        step.reward.to_bits(),
        step.terminated,
        step.truncated,
    )
}

/// One step as exact bits: observation, reward bits, terminated, truncated.
type StepBits = (Vec<u32>, u64, bool, bool);

/// `STEPS` seeded random actions from `env`'s current state, resetting (unseeded) at episode
/// ends; the reset observations are part of the record.
fn rollout(env: &mut dyn Env, action_seed: u64) -> Vec<StepBits> {
    let mut rng = Pcg64::seed_from_u64(action_seed);
    let space = env.spec().action_space.clone();
    let mut record = Vec::with_capacity(STEPS);
    for _ in 0..STEPS {
        let action = sample_action(&space, &mut rng).expect("an action space");
        let step = env.step(&action).unwrap();
        record.push(step_bits(&step));
        if step.done() {
            let obs = env.reset(None, None).unwrap();
            record.push((bits(&obs), 0, false, false));
        }
    }
    record
}

/// The reset observation of `seed` and the rollout after it.
fn seeded_rollout(id: &str, seed: u64) -> (Vec<u32>, Vec<StepBits>) {
    let mut env = make(id);
    let first = bits(&env.reset(Some(seed), None).unwrap());
    (first, rollout(env.as_mut(), 99))
}

#[test]
fn same_seed_and_actions_give_bit_identical_trajectories() {
    for r in REGISTRY {
        assert_eq!(seeded_rollout(r.id, 5), seeded_rollout(r.id, 5), "{}", r.id);
    }
}

#[test]
fn a_seeded_reset_forgets_the_past() {
    for r in REGISTRY {
        let mut env = make(r.id);
        env.reset(Some(1), None).unwrap();
        rollout(env.as_mut(), 3);
        let first = bits(&env.reset(Some(5), None).unwrap());
        assert_eq!(
            (first, rollout(env.as_mut(), 99)),
            seeded_rollout(r.id, 5),
            "{}",
            r.id
        );
    }
}

#[test]
fn different_seeds_give_different_trajectories() {
    for r in REGISTRY {
        let reference = seeded_rollout(r.id, 0);
        assert!(
            (1..8).any(|seed| seeded_rollout(r.id, seed) != reference),
            "{}: seeds 0..8 all gave the same trajectory",
            r.id
        );
    }
}

#[test]
fn a_clone_continues_exactly_like_the_original() {
    for r in REGISTRY {
        let mut original = make(r.id);
        original.reset(Some(2), None).unwrap();
        rollout(original.as_mut(), 4);
        let mut copy = original.clone();
        // The copy runs first: had it shared anything with the original, the original would
        // now be elsewhere.
        let from_copy = rollout(copy.as_mut(), 8);
        let from_original = rollout(original.as_mut(), 8);
        assert_eq!(from_copy, from_original, "{}", r.id);
        assert_eq!(copy.state(), original.state(), "{}", r.id);
    }
}

#[test]
fn step_before_reset_is_an_error_naming_the_env() {
    for r in REGISTRY {
        let mut env = make(r.id);
        let mut rng = Pcg64::seed_from_u64(0);
        let action = sample_action(&env.spec().action_space, &mut rng).unwrap();
        match env.step(&action) {
            Err(e @ EnvError::NeedsReset { .. }) => {
                assert!(e.to_string().contains(r.id), "{e}")
            }
            other => panic!("{}: step before reset gave {other:?}", r.id),
        }
    }
}

/// Whether `obs` lies in `space`.
fn contains(space: &Space, obs: &Observation) -> bool {
    match (space, obs) {
        (Space::Box { low, high }, Observation::Vector(v)) => {
            v.len() == low.len()
                && v.iter()
                    .zip(low.iter().zip(high))
                    .all(|(x, (l, h))| (l..=h).contains(&x))
        }
        (Space::Image { height, width }, Observation::Image(image)) => {
            image.height == *height
                && image.width == *width
                && image.rgb.len() == height * width * 3
        }
        _ => false,
    }
}

#[test]
fn observations_lie_in_the_observation_space() {
    for r in REGISTRY {
        let mut env = make(r.id);
        let space = env.spec().observation_space.clone();
        let mut rng = Pcg64::seed_from_u64(1);
        let action_space = env.spec().action_space.clone();
        for seed in 0..3 {
            let obs = env.reset(Some(seed), None).unwrap();
            assert!(contains(&space, &obs), "{}: reset obs {obs:?}", r.id);
            for _ in 0..STEPS {
                let step = env
                    .step(&sample_action(&action_space, &mut rng).unwrap())
                    .unwrap();
                assert!(contains(&space, &step.obs), "{}: {:?}", r.id, step.obs);
                assert!(step.reward.is_finite(), "{}: reward {}", r.id, step.reward);
                if step.done() {
                    break;
                }
            }
        }
    }
}

#[test]
fn spec_is_consistent() {
    for r in REGISTRY {
        let mut env = make(r.id);
        let obs = env.reset(Some(0), None).unwrap();
        let spec = env.spec().clone();
        assert_eq!(spec.id, r.id);
        assert_eq!(env.state().len(), spec.state_names.len(), "{}", r.id);
        assert!(
            spec.max_episode_steps.is_some_and(|n| n > 0) && spec.control_dt > 0.0,
            "{}",
            r.id
        );
        assert!(
            !matches!(spec.action_space, Space::Image { .. }),
            "{}",
            r.id
        );
        let feedback = env.feedback();
        assert!(!feedback.keys().is_empty(), "{}", r.id);
        if let Some(v) = obs.as_vector() {
            assert_eq!(v.len(), spec.observation_space.flat_dim(), "{}", r.id);
            let mut phi = vec![f32::NAN; feedback.feature_names().len()];
            feedback.features(v, &mut phi);
            assert!(phi.iter().all(|p| p.is_finite()), "{}: φ = {phi:?}", r.id);
        }
        spec.action_space
            .check_action(r.id, &env.expert())
            .unwrap_or_else(|e| panic!("{}: the expert's action: {e}", r.id));
    }
}

/// φ depends on nothing but the components `feature_inputs` names: changing any other one of a
/// vector observation leaves φ bit for bit, and changing a named one moves φ for some env state.
#[test]
fn features_read_only_their_inputs() {
    for r in REGISTRY {
        let mut env = make(r.id);
        let obs = env.reset(Some(3), None).unwrap();
        let (Some(v), Some(inputs)) = (obs.as_vector(), env.feedback().feature_inputs()) else {
            continue;
        };
        let feedback = env.feedback();
        let n = feedback.feature_names().len();
        let phi = |x: &[f32]| {
            let mut out = vec![0.0f32; n];
            feedback.features(x, &mut out);
            out.iter().map(|p| p.to_bits()).collect::<Vec<_>>()
        };
        let base = phi(v);
        assert!(inputs.iter().all(|&j| j < v.len()), "{}: {inputs:?}", r.id);
        for j in 0..v.len() {
            let mut x = v.to_vec();
            x[j] += 0.37;
            let moved = phi(&x) != base;
            if inputs.contains(&j) {
                assert!(moved || n == 0, "{}: φ ignores named input {j}", r.id);
            } else {
                assert!(!moved, "{}: φ reads component {j}, not in {inputs:?}", r.id);
            }
        }
    }
}

#[test]
fn no_episode_outlasts_its_limit() {
    for r in REGISTRY {
        let mut env = make(r.id);
        env.reset(Some(0), None).unwrap();
        let limit = env.spec().max_episode_steps.unwrap();
        if !(0..limit).any(|_| env.step(&env.expert()).unwrap().done()) {
            panic!("{}: no end after {limit} steps", r.id);
        }
    }
}

#[test]
fn render_draws_a_frame_of_its_size_and_leaves_the_env_as_it_was() {
    for r in REGISTRY {
        let mut drawn = make(r.id);
        drawn.reset(Some(1), None).unwrap();
        let mut undrawn = drawn.clone();
        let frame = drawn
            .render()
            .unwrap_or_else(|| panic!("{} draws nothing", r.id));
        assert_eq!((frame.width, frame.height), drawn.frame_size(), "{}", r.id);
        // Drawing changes nothing the env steps from.
        let action = drawn.expert();
        let (a, b) = (drawn.step(&action).unwrap(), undrawn.step(&action).unwrap());
        assert_eq!(a.obs, b.obs, "{}", r.id);
        assert_eq!(drawn.state(), undrawn.state(), "{}", r.id);
    }
}

/// The options under which the spec of `id` differs from its default one.
fn spec_changing_options(id: &str) -> Vec<Options> {
    let json: &[&str] = if id.starts_with("KukaReach") {
        &[
            r#"{"observation": "vector"}"#,
            r#"{"width": 48, "height": 32}"#,
        ]
    } else {
        &[]
    };
    json.iter()
        .map(|j| serde_json::from_str(j).unwrap())
        .collect()
}

#[test]
fn the_static_spec_is_the_built_envs() {
    for r in REGISTRY {
        for options in std::iter::once(Options::new()).chain(spec_changing_options(r.id)) {
            let mut env = r.make(&options).unwrap();
            let spec = iil_envs::spec(r.id, &options).unwrap();
            assert_eq!(&spec, env.spec(), "{} {options:?}", r.id);
            env.reset(Some(0), None).unwrap();
            let draws = env.render().is_some();
            assert_eq!(!spec.render_modes.is_empty(), draws, "{}", r.id);
        }
    }
}

#[test]
fn the_option_schema_is_what_the_env_takes() {
    for r in REGISTRY {
        let schema = r.options();
        assert!(!schema.is_empty(), "{}", r.id);
        // Every default, given explicitly, is taken and changes nothing.
        let defaults: Options = schema
            .iter()
            .map(|o| (o.name.clone(), o.default.clone()))
            .collect();
        assert_eq!(
            iil_envs::spec(r.id, &defaults).unwrap(),
            iil_envs::spec(r.id, &Options::new()).unwrap(),
            "{}",
            r.id
        );
        assert!(
            schema
                .iter()
                .all(|o| o.schema.get("type").is_some() || o.schema.get("oneOf").is_some()),
            "{}: {schema:?}",
            r.id
        );
        // A value of no option's type is refused, naming the key, the value and what it takes.
        for o in &schema {
            let wrong = Options::from_iter([(o.name.clone(), serde_json::json!({"x": 1}))]);
            let e = iil_envs::spec(r.id, &wrong).unwrap_err().to_string();
            let said = format!("`{}` = {{\"x\":1}} is not ", o.name);
            assert!(e.contains(&said) && !e.contains("schema"), "{e}");
        }
        // An unknown key is refused, naming it and every key the env takes.
        let bad: Options = serde_json::from_str(r#"{"no_such_option": 1}"#).unwrap();
        let e = iil_envs::spec(r.id, &bad).unwrap_err().to_string();
        assert!(e.contains(r.id) && e.contains("no_such_option"), "{e}");
        assert!(schema.iter().all(|o| e.contains(&o.name)), "{e}");
    }
}

/// An action that is not in `space`, built from the strategy's raw material.
fn bad_action(space: &Space, pick: u8, index: usize, length: usize, value: f32) -> Action {
    match space {
        Space::Discrete { n } => match pick % 2 {
            0 => Action::Discrete(n + index),
            _ => Action::Continuous(vec![value; length]),
        },
        Space::Box { low, .. } => {
            let dim = low.len();
            match pick % 3 {
                0 => {
                    let wrong = if length == dim { dim + 1 } else { length };
                    Action::Continuous(vec![0.0; wrong])
                }
                1 => {
                    let mut a = vec![0.0; dim.max(1)];
                    a[index % dim.max(1)] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][index % 3];
                    Action::Continuous(a)
                }
                _ => Action::Discrete(index),
            }
        }
        Space::Image { .. } => Action::Discrete(index),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn bad_actions_are_errors_naming_env_space_and_value(
        which in 0..REGISTRY.len(),
        pick in any::<u8>(),
        index in 0usize..1_000_000,
        length in 0usize..12,
        value in any::<f32>(),
    ) {
        let id = REGISTRY[which].id;
        let mut env = make(id);
        env.reset(Some(0), None).unwrap();
        let space = env.spec().action_space.clone();
        let action = bad_action(&space, pick, index, length, value);
        let message = match env.step(&action) {
            Err(e) => e.to_string(),
            Ok(step) => panic!("{id}: {action:?} was accepted: {step:?}"),
        };
        prop_assert!(message.contains(id), "{}", message);
        prop_assert!(message.contains(&space.to_string()), "{}", message);
        prop_assert!(message.contains(&action.to_string()), "{}", message);
        // The refused action changed nothing: the env still steps.
        prop_assert!(env.step(&env.expert()).is_ok());
    }
}
