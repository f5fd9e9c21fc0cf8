//! One episode of any phase, step by step: act → feedback → learn → step → notify.

use std::collections::BTreeMap;

use iil_core::{
    Action, ActionCorrection, Feedback, Label, Moment, Transition as Executed, Updates,
};
use iil_envs::{Image, Observation, Step as StepResult};

use super::Session;
use crate::contract::{Frame, Record, RunError, SessionEvent, StepIndex, TeacherView};
use crate::convert::{action_values, observation_vector, to_env_action};
use crate::credit::Credited;
use crate::records::{
    AppliedFeedback, EpisodeSummary, FeedbackEvent, FeedbackSignal, FeedbackSource, Phase,
    Transition,
};

/// An episode in progress.
pub(super) struct Episode {
    phase: Phase,
    /// The agent's observation vector now.
    pub(super) obs: Vec<f32>,
    /// The next observation vector (a buffer swapped with `obs`).
    next_obs: Vec<f32>,
    /// The image observation now, with its sequence among the session's images.
    image: Option<(u32, Image)>,
    pub(super) summary: EpisodeSummary,
    /// The updates of the episode's end or of the pre-training.
    last: Updates,
}

/// What one step decided and did.
struct Stepped {
    feedback: Option<Feedback>,
    label: Option<Label>,
    credited_steps: Option<Vec<u64>>,
    executed: Action,
    expert: Option<iil_envs::Action>,
}

impl<R: Record> Session<R> {
    /// Runs one episode of `phase` (at most `budget` steps); returns its summary and the
    /// updates of its end (TIPS' dynamics fit, HG-DAgger's fit) or of the pre-training.
    pub(super) fn episode(
        &mut self,
        phase: Phase,
        budget: Option<usize>,
    ) -> Result<(EpisodeSummary, Updates), RunError> {
        // Its reset moves the env's stream past where test episodes computed ahead start.
        self.test_ahead.clear();
        self.episode_of(phase, budget, Self::step)
    }

    /// Runs one episode of `phase` as [`Session::episode`] does, each step taken by `step`
    /// (the env's, or a batched evaluation's replayed); returns whether it ended the episode.
    pub(super) fn episode_of(
        &mut self,
        phase: Phase,
        budget: Option<usize>,
        mut step: impl FnMut(&mut Self, &mut Episode) -> Result<bool, RunError>,
    ) -> Result<(EpisodeSummary, Updates), RunError> {
        let mut episode = self.begin(phase)?;
        while budget.is_none_or(|b| (episode.summary.length as usize) < b) {
            let ended = step(self, &mut episode)?;
            let reset = std::mem::take(&mut self.pending.end_episode);
            if ended || reset || self.pending.stop {
                break;
            }
        }
        self.end(episode)
    }

    /// Resets the env (with the run's seed the first time) and starts an episode of `phase`.
    fn begin(&mut self, phase: Phase) -> Result<Episode, RunError> {
        let index = self.episodes[phase as usize];
        self.episodes[phase as usize] += 1;
        let seed = self.next_seed.take();
        let first = self.env.reset(seed, None)?;
        if let Some(i) = self.group_component {
            self.agent.set_group(self.env.state()[i] as u16);
        }
        self.credit.clear();
        // A `reset` asked between episodes had no episode to end.
        self.pending.end_episode = false;
        let mut episode = Episode {
            phase,
            obs: Vec::new(),
            next_obs: Vec::new(),
            image: None,
            summary: EpisodeSummary {
                run: self.run.name.clone(),
                phase,
                episode: index,
                episode_return: 0.0,
                length: 0,
                feedback_count: 0,
                feedback_rate: 0.0,
                terminated: false,
                truncated: false,
            },
            last: Updates::default(),
        };
        observation_vector(&first, &mut episode.obs);
        episode.image = self.observed_image(first)?;
        Ok(episode)
    }

    /// One step: the agent acts, the teacher may give feedback (taught episodes), the agent
    /// learns from it, the env executes, the observers hear of it. Returns whether the step
    /// ended the episode.
    pub(super) fn step(&mut self, episode: &mut Episode) -> Result<bool, RunError> {
        let at = self.step_index(episode)?;
        let proposed = self.agent.act(&episode.obs, Self::mode(at.phase))?;
        let state = self.env.state();
        let stepped = self.show_and_decide(at, episode, &state, &proposed)?;
        let step = self.env.step(&to_env_action(&stepped.executed))?;
        self.executed(at, episode, state, &proposed, stepped, step)
    }

    /// A step taken elsewhere (a batched evaluation's): the agent proposed `proposed` in
    /// `state`, the env returned `step`. The observers hear of it as of a step taken here.
    /// Returns whether it ended the episode.
    pub(super) fn replay_step(
        &mut self,
        episode: &mut Episode,
        state: Vec<f32>,
        proposed: &Action,
        step: StepResult,
    ) -> Result<bool, RunError> {
        let at = self.step_index(episode)?;
        let stepped = self.show_and_decide(at, episode, &state, proposed)?;
        self.executed(at, episode, state, proposed, stepped, step)
    }

    /// The tick of the step to come (realtime), and its index.
    fn step_index(&mut self, episode: &Episode) -> Result<StepIndex, RunError> {
        self.tick(episode.phase)?;
        Ok(StepIndex {
            phase: episode.phase,
            episode: episode.summary.episode,
            step: episode.summary.length,
        })
    }

    /// Shows the step to the observers (its scene if anyone draws it) and decides what is
    /// executed.
    fn show_and_decide(
        &mut self,
        at: StepIndex,
        episode: &Episode,
        state: &[f32],
        proposed: &Action,
    ) -> Result<Stepped, RunError> {
        let scene = match self.wants_scene(at.phase) {
            true => self.env.scene(),
            false => None,
        };
        self.notify(SessionEvent::Step {
            at,
            obs: &episode.obs,
            image: episode.image.as_ref().map(|(sequence, image)| Frame {
                sequence: *sequence,
                image,
            }),
            state,
            proposed,
            scene: scene.as_ref(),
        })?;
        self.decide(at, &episode.obs, proposed)
    }

    /// The env executed `stepped` in `state` with the result `step`: the agent learns from
    /// it (taught episodes), the observers hear of it, the episode goes on. Returns whether
    /// the step ended the episode.
    fn executed(
        &mut self,
        at: StepIndex,
        episode: &mut Episode,
        state: Vec<f32>,
        proposed: &Action,
        stepped: Stepped,
        step: StepResult,
    ) -> Result<bool, RunError> {
        observation_vector(&step.obs, &mut episode.next_obs);
        self.learn_from_step(episode, &stepped.executed)?;
        if let Some(f) = &stepped.feedback {
            episode.summary.feedback_count += 1;
            self.feedback_count += 1;
            self.tell_feedback(at.step, f)?;
        }
        let record = self.transition_record(at, episode, state, proposed, &stepped, &step);
        self.notify(SessionEvent::Transition(&record))?;
        // The step is done before the observers hear of it: a checkpoint a teacher asks for
        // counts the step and continues at the next one's time.
        if self.ticker.is_none() {
            self.now_ns += self.dt_ns;
        }
        self.global_steps += 1;
        self.notify(SessionEvent::Executed {
            at,
            action: &stepped.executed,
            reward: step.reward,
            terminated: step.terminated,
            truncated: step.truncated,
        })?;
        let summary = &mut episode.summary;
        summary.episode_return += step.reward;
        summary.length += 1;
        (summary.terminated, summary.truncated) = (step.terminated, step.truncated);
        let done = step.done();
        episode.image = self.observed_image(step.obs)?;
        std::mem::swap(&mut episode.obs, &mut episode.next_obs);
        Ok(done)
    }

    /// The teacher's feedback on a taught step (none in other phases), the label it gives
    /// (learned at the credited steps) and the action to execute: the label's, or the
    /// agent's own.
    fn decide(
        &mut self,
        at: StepIndex,
        obs: &[f32],
        proposed: &Action,
    ) -> Result<Stepped, RunError> {
        if at.phase != Phase::Train {
            return Ok(Stepped {
                feedback: None,
                label: None,
                credited_steps: None,
                executed: proposed.clone(),
                expert: None,
            });
        }
        let feedback = self.teacher.feedback(TeacherView {
            env: self.env.as_ref(),
            obs,
            proposed,
            t: self.taught_steps,
        })?;
        self.credit.push(at.step, obs, proposed);
        let (label, credited_steps) = match &feedback {
            Some(f) => {
                let (label, steps) = self.label_and_learn(at.step, obs, proposed, f)?;
                (Some(label), Some(steps))
            }
            None => (None, None),
        };
        let expert = Some(self.env.expert());
        let executed = label.as_ref().map_or(proposed, |l| &l.action).clone();
        Ok(Stepped {
            feedback,
            label,
            credited_steps,
            executed,
            expert,
        })
    }

    /// The executed transition for the agent: pre-training data (TIPS) or a taught step.
    fn learn_from_step(
        &mut self,
        episode: &mut Episode,
        executed: &Action,
    ) -> Result<(), RunError> {
        let transition = Executed {
            obs: &episode.obs,
            action: executed,
            next_obs: &episode.next_obs,
        };
        match episode.phase {
            Phase::Pretrain => {
                if let Some(u) = self.agent.pretrain(transition)? {
                    self.updated(u)?;
                    episode.last = u;
                }
            }
            Phase::Train => {
                let u = self.agent.step_done(transition)?;
                self.updated(u)?;
                self.taught_steps += 1;
            }
            Phase::Eval | Phase::Test => {}
        }
        Ok(())
    }

    /// The step's record for the log.
    fn transition_record(
        &self,
        at: StepIndex,
        episode: &Episode,
        state: Vec<f32>,
        proposed: &Action,
        stepped: &Stepped,
        step: &StepResult,
    ) -> Transition {
        Transition {
            run: self.run.name.clone(),
            episode: at.episode,
            step: at.step,
            phase: at.phase,
            obs: episode.image.is_none().then(|| episode.obs.clone()),
            state,
            proposed: to_env_action(proposed),
            feedback: stepped
                .feedback
                .as_ref()
                .map(|f| applied(f, &stepped.executed, self.teacher.source())),
            label: stepped.label.as_ref().map(|l| action_values(&l.action)),
            desired_state: stepped.label.as_ref().and_then(|l| l.desired_state.clone()),
            credited_steps: stepped.credited_steps.clone(),
            expert: stepped.expert.clone(),
            executed: to_env_action(&stepped.executed),
            reward: step.reward,
            terminated: step.terminated,
            truncated: step.truncated,
            info: step
                .info
                .iter()
                .map(|&(k, v)| (k.to_string(), v))
                .collect::<BTreeMap<_, _>>(),
        }
    }

    /// Ends the episode: the late ticks and the agent's episode end (taught episodes), the
    /// summary told to the observers.
    fn end(&mut self, mut episode: Episode) -> Result<(EpisodeSummary, Updates), RunError> {
        let summary = &mut episode.summary;
        if episode.phase == Phase::Train {
            self.feedback_after_end(summary.episode, summary.length)?;
            episode.last = self.agent.end_episode()?;
            self.updated(episode.last)?;
        }
        summary.feedback_rate = match summary.length {
            0 => 0.0,
            n => summary.feedback_count as f64 / n as f64,
        };
        let clock = self.take_tick_stats();
        self.notify(SessionEvent::EpisodeEnd {
            summary,
            clock: clock.as_ref(),
        })?;
        Ok((episode.summary, episode.last))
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
            self.tick(Phase::Train)?;
            let at = StepIndex {
                phase: Phase::Train,
                episode,
                step: length - 1 + tick,
            };
            self.notify(SessionEvent::Late { at, tick, ticks })?;
            let answer = self
                .teacher
                .feedback_after_end(self.env.as_ref(), self.taught_steps)?;
            let Some(feedback) = answer else {
                continue;
            };
            self.feedback_count += 1;
            let credited = self.credit.credited_after(tick).unwrap_or_default();
            self.learn_credited(&credited, &feedback)?;
            self.tell_feedback(at.step, &feedback)?;
        }
        Ok(())
    }

    /// Tells the observers of an image observation; returns it with its sequence.
    fn observed_image(&mut self, obs: Observation) -> Result<Option<(u32, Image)>, RunError> {
        let Observation::Image(image) = obs else {
            return Ok(None);
        };
        let sequence = self.frames;
        self.frames += 1;
        self.notify(SessionEvent::Camera(Frame {
            sequence,
            image: &image,
        }))?;
        Ok(Some((sequence, image)))
    }

    /// Tells the observers of the feedback the teacher gave about step `step`.
    fn tell_feedback(&mut self, step: u64, feedback: &Feedback) -> Result<(), RunError> {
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
        self.notify(SessionEvent::Feedback(&event))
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
