//! One episode of any phase, step by step: observe → propose → teacher feedback → label →
//! update → execute → log.

use std::collections::BTreeMap;
use std::io::Write;

use iil_core::{
    Action, ActionCorrection, Feedback, Label, Moment, Transition as Executed, Updates,
};
use iil_envs::Observation;

use super::credit::Credited;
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
        // A `reset` asked between episodes had no episode to end.
        self.pending.end_episode = false;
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
                self.credit.push(step_index, &obs, &proposed);
            }
            let (label, credited_steps) = match &feedback {
                Some(f) => {
                    let (label, steps) = self.label_and_learn(step_index, &obs, &proposed, f)?;
                    (Some(label), Some(steps))
                }
                None => (None, None),
            };
            let expert = (phase == Phase::Train).then(|| self.env.expert());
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
                self.feedback_count += 1;
                self.log_feedback(step_index, f)?;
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
                credited_steps,
                expert,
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
            // The step is done before the teacher hears of it: a checkpoint it asks for
            // counts the step and continues at the next one's time.
            if self.ticker.is_none() {
                self.now_ns += self.dt_ns;
            }
            self.global_steps += 1;
            self.show(SessionEvent::Executed {
                at,
                action: &executed,
                reward: step.reward,
                terminated: step.terminated,
                truncated: step.truncated,
            })?;
            summary.episode_return += step.reward;
            summary.length += 1;
            (summary.terminated, summary.truncated) = (step.terminated, step.truncated);
            image_obs = matches!(step.obs, Observation::Image(_));
            image = self.log_camera(&step.obs)?;
            std::mem::swap(&mut obs, &mut next_obs);
            let reset = std::mem::take(&mut self.pending.end_episode);
            if step.done() || reset || self.pending.stop {
                break;
            }
        }
        if phase == Phase::Train {
            self.feedback_after_end(index, summary.length)?;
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

    /// The label of `feedback` at the current step `step` (executed), learned at the credited
    /// steps (`credit`): the current one, or t − d and its window with a credit delay, each
    /// labelled from its own observation and proposed action. Returns the label and the
    /// credited steps.
    fn label_and_learn(
        &mut self,
        step: u64,
        obs: &[f32],
        proposed: &Action,
        feedback: &Feedback,
    ) -> Result<(Label, Vec<u64>), RunError> {
        let now = Moment {
            obs,
            action: proposed,
        };
        let label = self.agent.label(now, feedback)?;
        let Some(credited) = self.credit.credited() else {
            let updates = self.agent.learn(obs, &label)?;
            self.updated(updates)?;
            return Ok((label, vec![step]));
        };
        self.learn_credited(&credited, feedback)?;
        Ok((label, credited.iter().map(|c| c.step).collect()))
    }

    /// Labels `feedback` at each credited step from its own observation and proposed action
    /// and learns it as often as the kernel says.
    fn learn_credited(
        &mut self,
        credited: &[Credited],
        feedback: &Feedback,
    ) -> Result<(), RunError> {
        for past in credited {
            let at = Moment {
                obs: &past.obs,
                action: &past.proposed,
            };
            let label = self.agent.label(at, feedback)?;
            for _ in 0..past.learn_calls {
                let updates = self.agent.learn(&past.obs, &label)?;
                self.updated(updates)?;
            }
        }
        Ok(())
    }

    /// The `credit_delay` ticks after training episode `episode` of `length` steps ended: a
    /// late teacher is still reacting to its last steps. Each tick is shown as the step
    /// length − 1 + k past the end; its answer is credited into the episode (to step
    /// length − 1 + k − d at the k-th tick, with its window) and logged as a feedback event
    /// for that step; nothing is executed.
    fn feedback_after_end(&mut self, episode: u64, length: u64) -> Result<(), RunError> {
        if length == 0 {
            return Ok(());
        }
        let ticks = self.run.credit_delay as u64;
        for tick in 1..=ticks {
            if self.pending.stop {
                break;
            }
            self.tick()?;
            let at = StepIndex {
                phase: Phase::Train,
                episode,
                step: length - 1 + tick,
            };
            self.show(SessionEvent::Late { at, tick, ticks })?;
            let answer = self
                .teacher
                .feedback_after_end(self.env.as_ref(), self.taught_steps)?;
            let Some(feedback) = answer else {
                continue;
            };
            self.feedback_count += 1;
            let credited = self.credit.credited_after(tick).unwrap_or_default();
            self.learn_credited(&credited, &feedback)?;
            self.log_feedback(at.step, &feedback)?;
        }
        Ok(())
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

    fn log_feedback(&mut self, step: u64, feedback: &Feedback) -> Result<(), RunError> {
        let dim = self.env.spec().action_space.flat_dim();
        let signal = match feedback {
            Feedback::Intervention(action) => FeedbackSignal::Intervention {
                step,
                action: to_env_action(action),
            },
            Feedback::Action(correction) => FeedbackSignal::Correction {
                step,
                h: action_h(correction, dim),
            },
            Feedback::State(h) => FeedbackSignal::Correction { step, h: h.clone() },
        };
        let event = FeedbackEvent {
            run: self.run.name.clone(),
            arrival_ns: self.now_ns.saturating_sub(self.origin_ns),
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
        ActionCorrection::Shift { h } => h.clone(),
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
