//! Every env takes `max_episode_steps` (the step it truncates at) besides its own options:
//! below or above the id's own limit, or `null` for none (Gymnasium's `TimeLimit` cuts the
//! envs of `gymnasium.make`).

use iil_envs::{Env, Options, ids, make};
use serde_json::json;

fn env(id: &str, options: serde_json::Value) -> Box<dyn Env> {
    let options: Options = serde_json::from_value(options).unwrap();
    make(id, &options).unwrap()
}

#[test]
fn every_env_takes_a_step_limit() {
    for id in ids() {
        let limit = 7;
        let mut env = env(id, json!({ "max_episode_steps": limit }));
        assert_eq!(env.spec().max_episode_steps, Some(limit), "{id}");
        assert_eq!(
            iil_envs::spec(
                id,
                &serde_json::from_value(json!({"max_episode_steps": limit})).unwrap()
            )
            .unwrap()
            .max_episode_steps,
            Some(limit)
        );
        env.reset(Some(0), None).unwrap();
        let mut steps = 0;
        let last = loop {
            let action = env.expert();
            let step = env.step(&action).unwrap();
            steps += 1;
            if step.done() {
                break step;
            }
        };
        assert!(last.truncated || last.terminated, "{id}");
        assert!(steps <= limit, "{id}: {steps}");
        let options = iil_envs::registration(id).unwrap().options();
        let option = options
            .iter()
            .find(|o| o.name == "max_episode_steps")
            .unwrap();
        assert!(option.default.as_u64().unwrap() > 7, "{id}");
    }
    // Above the id's limit: CartPole-v0's expert balances 300 steps, then the limit cuts it.
    let mut cartpole = env("CartPole-v0", json!({ "max_episode_steps": 300 }));
    cartpole.reset(Some(0), None).unwrap();
    let mut steps = 0;
    while !{
        let action = cartpole.expert();
        steps += 1;
        cartpole.step(&action).unwrap().truncated
    } {}
    assert_eq!(steps, 300);
    let bad: Options = serde_json::from_value(json!({ "max_episode_steps": 0 })).unwrap();
    let e = make("CartPole-v0", &bad).err().unwrap().to_string();
    assert!(
        e.contains("max_episode_steps") && e.contains("positive integer"),
        "{e}"
    );
}

#[test]
fn without_a_limit_no_episode_is_truncated() {
    for id in ids() {
        let own = iil_envs::spec(id, &Options::new())
            .unwrap()
            .max_episode_steps;
        let own = own.expect("every id has a limit of its own");
        let mut env = env(id, json!({ "max_episode_steps": null }));
        assert_eq!(env.spec().max_episode_steps, None, "{id}");
        env.reset(Some(0), None).unwrap();
        for _ in 0..own + 5 {
            let action = env.expert();
            let step = env.step(&action).unwrap();
            assert!(!step.truncated, "{id}");
            if id.starts_with("KukaReach") {
                // Any step may be the last one, so the end figures come with every step.
                let keys: Vec<_> = step.info.iter().map(|(k, _)| *k).collect();
                assert!(
                    keys.contains(&"final_distance") && keys.contains(&"success"),
                    "{keys:?}"
                );
            }
            if step.terminated {
                env.reset(None, None).unwrap();
            }
        }
    }
}
