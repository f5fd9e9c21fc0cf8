//! The teaching loop: one loop for every env, algorithm and teacher (acme's environment loop),
//! act → feedback → learn → step → notify. The loop keeps no file and speaks no protocol: it
//! tells every [`SessionEvent`] to its observers (`contract`) — the record first (the MCAP
//! log, `log::RunLog`), then the others ([`Session::observe`]: a progress display), then the
//! teacher (which the daemon's remote teacher relays to its client) — and acts on what they
//! ask ([`Requests`]). `docs/design.md` draws the layers.
//!
//! ```text
//! pre-training (TIPS): random policy until the agent has its n_dyn transitions  pretrain
//! for each training episode:
//!     until the episode ends:
//!         a = π(o)                           act                       agent.act(Train)
//!         f = teacher(env, o, a)             feedback                  Teacher::feedback
//!         if f: label, learn; a = label      learn                     agent.label, learn
//!         o' = env.step(a)                   step                      Env::step
//!         every-b-steps update                                         agent.step_done
//!         Feedback, Transition, Executed     notify                    Observer::notify
//!     episode end: late ticks, agent.end_episode; EpisodeEnd
//!     9 evaluation episodes: π(o) mean, no teacher, no updates (as one batch where the env
//!     runs them side by side, `batch`); Evaluation, Trained
//! test phase: N episodes with the frozen policy (batches of them, as the evaluations)
//! Finished: the agent's final state
//! ```
//!
//! [`SessionEvent`]: crate::contract::SessionEvent
//! [`Requests`]: crate::contract::Requests
//!
//! Time is the lockstep clock: every step advances the log time by the env's control period,
//! so two runs with one seed write byte-identical logs. A [`Session`] runs the phases one call
//! at a time ([`Session::pretrain`], [`Session::train_episode`], [`Session::test_episode`],
//! [`Session::finish`]), so a front end shows progress between them and decides when to stop;
//! [`Session::run`] runs the whole protocol.
//!
//! Late feedback: with `credit_delay = d` a correction given at step t is labelled and learned
//! at step t − d (the moment a person with that reaction delay reacted to) and executed now;
//! `credit_window = w` spreads it over t − d − w … t − d + w with a kernel (`credit`).
//!
//! Numerical trouble: an update whose loss is not finite is undone by restoring the agent's
//! state from the start of the training episode (the last good weights); the episode's
//! [`TrainingRecord::numerical_trouble`] counts it.

mod batch;
mod clock;
mod control;
mod episode;

use std::io::Write;
use std::path::Path;

pub use crate::records::{RunSummary, mean};
pub use clock::{Ticker, realtime_priority};

use iil_core::{Agent, Mode, Updates};
use iil_envs::Env;

use crate::contract::{ConfigError, Observer, Record, RunError, SessionEvent, Teacher};
use crate::credit::CreditHistory;
use crate::log::{ChunkPolicy, RunInfo, RunLog};
use crate::records::{EpisodeSummary, Phase, TrainingRecord};
use crate::run_config::ResolvedRun;

/// Mixed into the run's seed for the person model's PRNG (so it is not the agent's stream).
pub const PERSON_SEED_MIX: u64 = 0x9e37_79b9_7f4a_7c15;

/// The privileged state component that labels an episode's learned pairs with their group
/// ([`iil_core::Agent::set_group`], what the learner's `balance_groups` balances over):
/// KukaReach's target position. Envs without it leave every pair in group 0.
pub const GROUP_STATE: &str = "target_index";

/// One run in progress.
pub struct Session<R: Record> {
    run: ResolvedRun,
    env: Box<dyn Env>,
    agent: Box<dyn Agent>,
    teacher: Box<dyn Teacher>,
    /// The session's record (the MCAP log): the first observer told of every event.
    record: R,
    /// Observers told after the record and before the teacher (a progress display).
    observers: Vec<Box<dyn Observer>>,
    /// Simulated time of the next step, ns.
    now_ns: u64,
    /// The log time the session started at (0 in lockstep, the wall time with the realtime
    /// clock): feedback arrivals count from it.
    origin_ns: u64,
    dt_ns: u64,
    /// Episodes started per phase.
    episodes: [u64; Phase::ALL.len()],
    /// Steps of every phase so far.
    global_steps: u64,
    /// Steps of taught episodes so far (the person model's t).
    taught_steps: u64,
    /// Taught steps and ticks after an episode's end that had feedback.
    feedback_count: u64,
    /// The seed of the env's next reset (the run's seed at first, then none: the stream goes on).
    next_seed: Option<u64>,
    /// Pre-training transitions given to the agent.
    pretrain_steps: usize,
    /// Image observations so far.
    frames: u32,
    /// What the teacher asked that is still to be done.
    pending: control::Pending,
    /// The realtime clock (`None`: lockstep, simulated time).
    ticker: Option<Ticker>,
    /// The phases besides training paced at the realtime clock (watched by a person).
    watched: Vec<Phase>,
    /// The agent's state at the start of the current training episode.
    last_good: Option<Vec<u8>>,
    /// Updates undone in the current training episode.
    trouble: usize,
    /// Policy updates in the current training episode.
    policy_updates: usize,
    /// The evaluation and test episodes run one after another even where they could run as
    /// batches.
    serial_evaluation: bool,
    /// Test episodes computed ahead, in the order they come (`batch`).
    test_ahead: std::collections::VecDeque<batch::Ahead>,
    credit: CreditHistory,
    summary: RunSummary,
    /// Where [`GROUP_STATE`] is in the env's state, if it has one.
    group_component: Option<usize>,
}

impl<W: Write + Send> Session<RunLog<W>> {
    /// A session of `run` with its scripted teacher, logging to `out` (`path` names the log
    /// in errors). The env is reset with the run's seed, the agent seeded with it, the
    /// person with a seed derived from it.
    pub fn scripted(run: ResolvedRun, out: W, path: &Path) -> Result<Self, RunError> {
        Self::with_teacher(run, out, path, |run, env| {
            Ok(run
                .teacher
                .build(run.teacher_kind, env, run.seed ^ PERSON_SEED_MIX)?)
        })
    }

    /// A session of `run` with the teacher `teacher` builds for its env, logging to `out`;
    /// env and agent as in [`Session::scripted`].
    pub fn with_teacher(
        run: ResolvedRun,
        out: W,
        path: &Path,
        teacher: impl FnOnce(&ResolvedRun, &dyn Env) -> Result<Box<dyn Teacher>, RunError>,
    ) -> Result<Self, RunError> {
        let env = iil_envs::make(&run.env, &run.env_options)?;
        let agent = run.algorithm.build(env.as_ref(), run.seed)?;
        let teacher = teacher(&run, env.as_ref())?;
        let info = RunInfo {
            run: run.name.clone(),
            config: serde_json::to_value(&run)
                .map_err(|e| ConfigError::new("(run)", e.to_string()))?,
            seed: run.seed,
        };
        let log = RunLog::new(out, path, &info, ChunkPolicy::default())?;
        Ok(Session::new(run, env, agent, teacher, log))
    }
}

impl<R: Record> Session<R> {
    /// A session of `run` teaching `agent` in `env` with `teacher`, keeping `record`.
    pub fn new(
        run: ResolvedRun,
        env: Box<dyn Env>,
        agent: Box<dyn Agent>,
        teacher: Box<dyn Teacher>,
        record: R,
    ) -> Self {
        let spec = env.spec();
        let summary = RunSummary {
            name: run.name.clone(),
            log_path: run.log_path.clone(),
            threshold: spec.solved_threshold,
            pretraining_steps: agent.pretraining_steps(),
            training: Vec::new(),
            solved_at: None,
            solved_after_steps: None,
            test_returns: Vec::new(),
        };
        let group_component = spec.state_names.iter().position(|&n| n == GROUP_STATE);
        Session {
            group_component,
            credit: CreditHistory::new(run.credit_delay, run.credit_window, run.credit_kernel),
            dt_ns: (spec.control_dt * 1e9).round() as u64,
            next_seed: Some(run.seed),
            run,
            env,
            agent,
            teacher,
            record,
            observers: Vec::new(),
            now_ns: 0,
            origin_ns: 0,
            episodes: [0; Phase::ALL.len()],
            global_steps: 0,
            taught_steps: 0,
            feedback_count: 0,
            pretrain_steps: 0,
            frames: 0,
            pending: control::Pending::default(),
            ticker: None,
            watched: Vec::new(),
            last_good: None,
            trouble: 0,
            policy_updates: 0,
            serial_evaluation: false,
            test_ahead: Default::default(),
            summary,
        }
    }

    /// Adds an observer of every event, told after the record and before the teacher.
    pub fn observe(&mut self, observer: Box<dyn Observer>) {
        self.observers.push(observer);
    }

    /// Ticks the loop at `hz` (the realtime clock): log times become wall time (Unix ns) and
    /// every episode's tick jitter is logged as an `iil.clock` metadata record. Training
    /// steps are paced at the clock; the other phases run as fast as the machine goes unless
    /// watched ([`Session::watch`]).
    pub fn realtime(&mut self, hz: f64) -> &Ticker {
        let ticker = Ticker::new(hz);
        self.now_ns = ticker.wall_ns(ticker.start());
        self.origin_ns = self.now_ns;
        self.ticker.insert(ticker)
    }

    /// With the realtime clock, paces the steps of `phases` too (a person watches them), and
    /// no longer those of phases watched before.
    pub fn watch(&mut self, phases: &[Phase]) {
        self.watched = phases.to_vec();
    }

    /// The run being taught.
    pub fn run_config(&self) -> &ResolvedRun {
        &self.run
    }

    /// The agent.
    pub fn agent(&self) -> &dyn Agent {
        self.agent.as_ref()
    }

    /// The summary so far.
    pub fn summary(&self) -> &RunSummary {
        &self.summary
    }

    /// The whole protocol: pre-training, the training episodes with their evaluations, the
    /// test phase; returns the summary and the record's output.
    pub fn run(mut self) -> Result<(RunSummary, R::Output), RunError> {
        self.pretrain()?;
        for _ in 0..self.run.episodes {
            self.train_episode()?;
        }
        for _ in 0..self.run.test_episodes {
            self.test_episode()?;
        }
        self.finish()
    }

    /// The random-policy stage (TIPS): episodes of `Mode::Random` until the agent has its
    /// pre-training transitions (the last episode is cut there). Returns the updates made.
    pub fn pretrain(&mut self) -> Result<Updates, RunError> {
        let mut updates = Updates::default();
        let mut left = self.agent.pretraining_steps();
        left = left.saturating_sub(self.pretrain_steps);
        while left > 0 && !self.pending.stop {
            let (summary, u) = self.episode(Phase::Pretrain, Some(left))?;
            left -= summary.length as usize;
            self.pretrain_steps += summary.length as usize;
            updates = u;
        }
        Ok(updates)
    }

    /// One taught episode and the evaluation after it. When the run is stopped during the
    /// episode, there is no evaluation: the record's `eval_mean` is NaN and the summary does
    /// not count it.
    pub fn train_episode(&mut self) -> Result<TrainingRecord, RunError> {
        self.last_good = Some(self.agent.save()?);
        (self.trouble, self.policy_updates) = (0, 0);
        self.teacher.new_episode();
        let (train, _) = self.episode(Phase::Train, None)?;
        let mut record = TrainingRecord {
            episode: train.episode + 1,
            episode_return: train.episode_return,
            length: train.length,
            feedback_rate: train.feedback_rate,
            policy_updates: self.policy_updates,
            eval_mean: f64::NAN,
            numerical_trouble: self.trouble,
        };
        if self.pending.stop {
            return Ok(record);
        }
        let evaluation = self.evaluate(train.episode)?;
        if self.pending.stop {
            return Ok(record);
        }
        record.eval_mean = evaluation.mean;
        if evaluation.solved && self.summary.solved_at.is_none() {
            self.summary.solved_at = Some(record.episode);
            self.summary.solved_after_steps = Some(self.taught_steps);
        }
        self.summary.training.push(record.clone());
        self.notify(SessionEvent::Trained(&record))?;
        Ok(record)
    }

    /// One episode of the test phase (frozen policy); returns its summary.
    /// With `test_env_options`, the first one replaces the env by one built with the test
    /// phase's options, reset with the run's seed. Where the env runs episodes side by side,
    /// a call computes the next ones ahead (up to 64, `batch`) and the next calls replay them.
    pub fn test_episode(&mut self) -> Result<EpisodeSummary, RunError> {
        if self.episodes[Phase::Test as usize] == 0 && !self.run.test_env_options.is_empty() {
            self.env = iil_envs::make(&self.run.env, &self.run.test_options())?;
            self.next_seed = Some(self.run.seed);
        }
        let summary = self.next_test_episode()?;
        self.summary.test_returns.push(summary.episode_return);
        Ok(summary)
    }

    /// Tells the agent's final state, closes the record; returns the summary and the
    /// record's output.
    pub fn finish(mut self) -> Result<(RunSummary, R::Output), RunError> {
        let state = self.agent.save()?;
        let summary = std::mem::take(&mut self.summary);
        self.notify(SessionEvent::Finished {
            agent_state: &state,
            summary: &summary,
        })?;
        Ok((summary, self.record.close()?))
    }

    /// Which action the agent takes in `phase`.
    fn mode(phase: Phase) -> Mode {
        match phase {
            Phase::Pretrain => Mode::Random,
            Phase::Train => Mode::Train,
            Phase::Eval | Phase::Test => Mode::Eval,
        }
    }

    /// Notes `updates`; a non-finite loss restores the last good state.
    fn updated(&mut self, updates: Updates) -> Result<(), RunError> {
        let finite = |loss: Option<f32>| loss.is_none_or(f32::is_finite);
        if finite(updates.policy_loss) && finite(updates.dynamics_loss) {
            self.policy_updates += updates.policy_updates();
            return Ok(());
        }
        self.trouble += 1;
        if let Some(state) = &self.last_good {
            self.agent.load(state)?;
        }
        Ok(())
    }
}
