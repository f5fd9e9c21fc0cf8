//! The agent a log ends with, rebuilt from the log alone: the `iil.config` record names the
//! env and the algorithm's full config, the `agent.safetensors` attachment holds its state.

use iil_core::{Agent, Mode};

use super::logged_run::LoggedRun;
use crate::algorithm::AlgorithmConfig;
use crate::convert::to_env_action;

/// The agent of the run whose `iil.config` record is `config` (JSON), in the state `state`
/// (an `Agent::save` checkpoint). The error says which part could not be used.
pub fn final_agent(config: &str, state: &[u8]) -> Result<Box<dyn Agent>, String> {
    let run = LoggedRun::parse(config)?;
    let env = iil_envs::make(&run.env, &run.env_options).map_err(|e| e.to_string())?;
    let algorithm = AlgorithmConfig::resolve(run.algorithm.name, &run.env, &run.algorithm.config)
        .map_err(|e| e.to_string())?;
    let mut agent = algorithm
        .build(env.as_ref(), 0)
        .map_err(|e| e.to_string())?;
    agent
        .load(state)
        .map_err(|e| format!("the agent attachment: {e}"))?;
    Ok(agent)
}

/// `agent`'s evaluation action (the policy's mean) on `obs`, as the log writes actions.
pub fn policy_action(
    agent: &mut dyn Agent,
    obs: &[f32],
) -> Result<iil_envs::Action, iil_core::CoreError> {
    agent.act(obs, Mode::Eval).map(|a| to_env_action(&a))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convert::to_core_action;
    use crate::run_config::RunConfig;

    #[test]
    fn a_saved_agent_comes_back_from_its_config_record() {
        let run = RunConfig::from_toml("env = \"LunarLanderContinuous-v3\"")
            .unwrap()
            .resolve()
            .unwrap();
        let env = iil_envs::make(&run.env, &run.env_options).unwrap();
        let mut agent = run.algorithm.build(env.as_ref(), 7).unwrap();
        let config = serde_json::to_string(&run).unwrap();
        let mut back = final_agent(&config, &agent.save().unwrap()).unwrap();
        let obs = [0.1, 0.5, -0.2, 0.0, 0.1, 0.0, 1.0, 0.0];
        let want = to_core_action(&policy_action(agent.as_mut(), &obs).unwrap());
        assert_eq!(
            to_core_action(&policy_action(back.as_mut(), &obs).unwrap()),
            want
        );
        let e = final_agent("{\"env\": \"Pong-v5\"}", &[]).err().unwrap();
        assert!(e.contains("iil.config"), "{e}");
        let e = final_agent(&config, b"junk").err().unwrap();
        assert!(e.contains("attachment"), "{e}");
    }
}
