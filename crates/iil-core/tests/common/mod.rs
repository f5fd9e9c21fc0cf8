//! Helpers shared by the algorithm tests: one agent step as the teaching loop runs it.

#![allow(dead_code)]

pub mod linear;

use iil_core::{
    Action, Agent, CoreError, Feedback, FeedbackReport, Mode, Moment, Transition, Updates,
};

/// What one step did.
pub struct StepOutcome {
    pub proposed: Action,
    pub executed: Action,
    pub report: Option<FeedbackReport>,
    pub interval: Updates,
}

/// One control step: act, maybe feedback, execute in `env` (executed action → next
/// observation), then `step_done`.
pub fn step(
    agent: &mut dyn Agent,
    obs: &[f32],
    env: impl FnOnce(&Action) -> Vec<f32>,
    feedback: impl FnOnce(&Action) -> Option<Feedback>,
) -> Result<StepOutcome, CoreError> {
    let proposed = agent.act(obs, Mode::Train)?;
    let report = match feedback(&proposed) {
        Some(f) => Some(agent.feedback(
            Moment {
                obs,
                action: &proposed,
            },
            &f,
        )?),
        None => None,
    };
    let executed = report
        .as_ref()
        .map_or(proposed.clone(), |r| r.label.action.clone());
    let next_obs = env(&executed);
    let interval = agent.step_done(Transition {
        obs,
        action: &executed,
        next_obs: &next_obs,
    })?;
    Ok(StepOutcome {
        proposed,
        executed,
        report,
        interval,
    })
}

/// The continuous action's values.
pub fn values(action: &Action) -> &[f32] {
    match action {
        Action::Continuous(a) => a,
        Action::Discrete(_) => panic!("expected a continuous action, got {action:?}"),
    }
}
