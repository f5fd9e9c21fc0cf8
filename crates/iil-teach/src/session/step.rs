//! One episode of any phase, step by step: observe → propose → teacher feedback → label →
//! update → execute → log.

use std::collections::BTreeMap;
use std::io::Write;

use iil_core::{
    Action, ActionCorrection, Feedback, Label, Moment, Transition as Executed, Updates,
};
use iil_envs::Observation;

use super::{RunError, Session, SessionEvent, StepIndex};
use crate::convert::{action_values, observation_vector, to_env_action};
use crate::log::Topic;
use crate::protocol::ImageRef;
use crate::records::{
    AppliedFeedback, EpisodeSummary, FeedbackEvent, FeedbackSignal, FeedbackSource, Phase,
    Transition,
};
use crate::teacher::TeacherView;

impl<W: Write> Session<W> {
    /// Runs one episode of `phase` (at most `budget` steps); returns its summary and the
    /// updates of its end (TIPS' dynamics fit, HG-DAgger's fit) or of the pre-training.
    pub(super) fn episode(
        &mut self,
        phase: Phase,
        budget: Option<usize>,
    ) -> Result<(EpisodeSummary, Updates), RunError> {
        let index = self.episodes[phase as usize];
        self.episodes[phase as usize] += 1;
        let seed = self.next_seed.take();
        let first = self.env.reset(seed, None)?;
        self.credit.clear();
        let (mut obs, mut next_obs) = (Vec::new(), Vec::new());
        observation_vector(&first, &mut obs);
        let mut image = self.log_camera(&first)?;
        let mut summary = EpisodeSummary {
            run: self.run.name.clone(),
            phase,
            episode: index,
            episode_return: 0.0,
            length: 0,
            feedback_count: 0,
            feedback_rate: 0.0,
            terminated: false,
            truncated: false,
        };
        let mut last = Updates::default();
        let mut image_obs = matches!(first, Observation::Image(_));
        while budget.is_none_or(|b| (summary.length as usize) < b) {
            self.tick()?;
            let step_index = summary.length;
            let at = StepIndex {
                phase,
                episode: index,
                step: step_index,
            };
            let proposed = self.agent.act(&obs, Self::mode(phase))?;
            let state = self.env.state();
            self.show(SessionEvent::Step {
                at,
                obs: &obs,
                image: image.as_ref(),
                state: &state,
                proposed: &proposed,
            })?;
            let feedback = match phase {
                Phase::Train => self.teacher.feedback(TeacherView {
                    env: self.env.as_ref(),
                    obs: &obs,
                    proposed: &proposed,
                    t: self.taught_steps,
                })?,
                _ => None,
            };
            if phase == Phase::Train {
                self.credit.push(&obs, &proposed);
            }
            let label = match &feedback {
                Some(f) => Some(self.label_and_learn(&obs, &proposed, f)?),
                None => None,
            };
            let executed = label.as_ref().map_or(&proposed, |l| &l.action).clone();
            let step = self.env.step(&to_env_action(&executed))?;
            observation_vector(&step.obs, &mut next_obs);
            let transition = Executed {
                obs: &obs,
                action: &executed,
                next_obs: &next_obs,
            };
            match phase {
                Phase::Pretrain => {
                    if let Some(u) = self.agent.pretrain(transition)? {
                        self.updated(u)?;
                        last = u;
                    }
                }
                Phase::Train => {
                    let u = self.agent.step_done(transition)?;
                    self.updated(u)?;
                    self.taught_steps += 1;
                }
                Phase::Eval | Phase::Test => {}
            }
            if let Some(f) = &feedback {
                summary.feedback_count += 1;
                self.log_feedback(step_index, f, &executed)?;
            }
            let record = Transition {
                run: self.run.name.clone(),
                episode: index,
                step: step_index,
                phase,
                obs: (!image_obs).then(|| obs.clone()),
                state,
                proposed: to_env_action(&proposed),
                feedback: feedback
                    .as_ref()
                    .map(|f| applied(f, &executed, self.teacher.source())),
                label: label.as_ref().map(|l| action_values(&l.action)),
                desired_state: label.and_then(|l: Label| l.desired_state),
                executed: to_env_action(&executed),
                reward: step.reward,
                terminated: step.terminated,
                truncated: step.truncated,
                info: step
                    .info
                    .iter()
                    .map(|&(k, v)| (k.to_string(), v))
                    .collect::<BTreeMap<_, _>>(),
            };
            self.log.transition(self.now_ns, &record)?;
            self.show(SessionEvent::Executed {
                at,
                action: &executed,
                reward: step.reward,
                terminated: step.terminated,
                truncated: step.truncated,
            })?;
            if self.ticker.is_none() {
                self.now_ns += self.dt_ns;
            }
            self.global_steps += 1;
            summary.episode_return += step.reward;
            summary.length += 1;
            (summary.terminated, summary.truncated) = (step.terminated, step.truncated);
            image_obs = matches!(step.obs, Observation::Image(_));
            image = self.log_camera(&step.obs)?;
            std::mem::swap(&mut obs, &mut next_obs);
            if step.done() || std::mem::take(&mut self.pending.end_episode) || self.pending.stop {
                break;
            }
        }
        if phase == Phase::Train {
            last = self.agent.end_episode()?;
            self.updated(last)?;
        }
        summary.feedback_rate = match summary.length {
            0 => 0.0,
            n => summary.feedback_count as f64 / n as f64,
        };
        self.log.episode(self.now_ns, &summary)?;
        self.log_tick_stats(phase, index)?;
        self.show(SessionEvent::EpisodeEnd(&summary))?;
        Ok((summary, last))
    }

    /// The label of `feedback` at the current step (executed), learned at the credited step:
    /// the current one, or t − d with a credit delay (labelled there too).
    fn label_and_learn(
        &mut self,
        obs: &[f32],
        proposed: &Action,
        feedback: &Feedback,
    ) -> Result<Label, RunError> {
        let now = Moment {
            obs,
            action: proposed,
        };
        let label = self.agent.label(now, feedback)?;
        let updates = match self.credit.credited() {
            None => self.agent.learn(obs, &label)?,
            Some((past_obs, past_action)) => {
                let at = Moment {
                    obs: past_obs,
                    action: past_action,
                };
                let credited = self.agent.label(at, feedback)?;
                self.agent.learn(past_obs, &credited)?
            }
        };
        self.updated(updates)?;
        Ok(label)
    }

    /// Logs an image observation; returns its reference for the teacher.
    fn log_camera(&mut self, obs: &Observation) -> Result<Option<ImageRef>, RunError> {
        let Observation::Image(image) = obs else {
            return Ok(None);
        };
        Ok(Some(ImageRef {
            topic: Topic::Camera.name().to_string(),
            sequence: self.log.camera(self.now_ns, image)?,
            height: image.height,
            width: image.width,
        }))
    }

    fn log_feedback(
        &mut self,
        step: u64,
        feedback: &Feedback,
        executed: &Action,
    ) -> Result<(), RunError> {
        let signal = match feedback {
            Feedback::Intervention(action) => FeedbackSignal::Intervention {
                step,
                action: to_env_action(action),
            },
            Feedback::Action(correction) => FeedbackSignal::Correction {
                step,
                h: action_h(correction, action_values(executed).len()),
            },
            Feedback::State(h) => FeedbackSignal::Correction { step, h: h.clone() },
        };
        let event = FeedbackEvent {
            run: self.run.name.clone(),
            arrival_ns: self.now_ns,
            global_step: self.global_steps,
            source: self.teacher.source(),
            signal,
        };
        Ok(self.log.feedback(self.now_ns, &event)?)
    }
}

/// h of an action correction (`None`: a dimension not corrected); a discrete correction is a
/// one-element h holding the action, the stop key h = 0 in each of `dim` dimensions.
fn action_h(correction: &ActionCorrection, dim: usize) -> Vec<Option<f32>> {
    match correction {
        ActionCorrection::Discrete { action } => vec![Some(*action as f32)],
        ActionCorrection::Shift { h, .. } => h.iter().map(|&x| (x != 0.0).then_some(x)).collect(),
        ActionCorrection::Stop => vec![Some(0.0); dim],
    }
}

/// The feedback as the transition record stores it.
fn applied(feedback: &Feedback, executed: &Action, source: FeedbackSource) -> AppliedFeedback {
    let dim = action_values(executed).len();
    match feedback {
        Feedback::Action(c) => AppliedFeedback::ActionCorrection {
            h: action_h(c, dim),
            source,
        },
        Feedback::State(h) => AppliedFeedback::StateCorrection {
            h: h.clone(),
            source,
        },
        Feedback::Intervention(a) => AppliedFeedback::Intervention {
            action: to_env_action(a),
            source,
        },
    }
}
