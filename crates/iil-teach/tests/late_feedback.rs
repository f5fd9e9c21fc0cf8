//! Late feedback (`docs/algorithms.md`, "Late feedback"): on a toy task whose observation is drawn
//! afresh every step, a correction is only informative at the step the teacher reacted to. The
//! tests check where labels land (d = 0, 1, 10, windows, episode starts), that a delayed teacher is
//! learned with the matching credit delay and not without it, and that the log's delay estimate
//! finds the teacher's delay.

use std::path::Path;
use std::sync::{Arc, Mutex};

use iil_core::{
    Action, ActionCorrection, Agent, CoreError, DCoach, DCoachConfig, Feedback, Label, Mode,
    Moment, Transition as Executed, Updates, config::LearnerConfig,
};
use iil_envs::{
    ActionCorrection as EnvCorrection, Env, EnvError, EnvSpec, FeatureCorrection, FeedbackMap, Key,
    Keys, Observation, Options, Space, Step,
};
use iil_teach::algorithm::AlgorithmConfig;
use iil_teach::contract::{Observer, Teacher, TeacherError, TeacherView};
use iil_teach::credit::CreditKernel;
use iil_teach::log::{ChunkPolicy, Item, RunInfo, RunLog, Topic, inspect_reader, scan};
use iil_teach::person::{PersonModel, Preset};
use iil_teach::records::{FeedbackEvent, FeedbackSignal, Phase, Transition};
use iil_teach::run_config::ResolvedRun;
use iil_teach::session::{RunSummary, Session};
use iil_teach::teacher::{TeacherConfig, TeacherKind};

const STEPS: usize = 100;

/// The toy task: the observation x is uniform in [−1, 1], drawn afresh every step; the expert's
/// action is −0.8·x; the reward is −|a − expert|; episodes last 100 steps.
#[derive(Clone)]
struct Mirror {
    spec: EnvSpec,
    rng: u64,
    x: f32,
    t: usize,
}

impl Mirror {
    fn new() -> Self {
        Mirror {
            spec: EnvSpec {
                id: "Mirror-v0",
                observation_space: Space::uniform_box(1, -1.0, 1.0),
                action_space: Space::uniform_box(1, -1.0, 1.0),
                max_episode_steps: Some(STEPS),
                solved_threshold: -5.0,
                control_dt: 0.02,
                state_names: vec!["x"],
                render_modes: &[],
            },
            rng: 1,
            x: 0.0,
            t: 0,
        }
    }

    fn draw(&mut self) -> Observation {
        self.rng = self
            .rng
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.x = (self.rng >> 40) as f32 / (1u64 << 23) as f32 - 1.0;
        Observation::Vector(vec![self.x])
    }
}

impl Env for Mirror {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: Option<u64>, _: Option<&Options>) -> Result<Observation, EnvError> {
        if let Some(seed) = seed {
            self.rng = seed.wrapping_mul(2) + 1;
        }
        self.t = 0;
        Ok(self.draw())
    }

    fn step(&mut self, action: &iil_envs::Action) -> Result<Step, EnvError> {
        let iil_envs::Action::Continuous(a) = action else {
            panic!("Mirror takes a continuous action, not {action:?}");
        };
        let reward = -f64::from((a[0] + 0.8 * self.x).abs());
        self.t += 1;
        Ok(Step {
            obs: self.draw(),
            reward,
            terminated: false,
            truncated: self.t >= STEPS,
            info: Vec::new(),
        })
    }

    fn state(&self) -> Vec<f32> {
        vec![self.x]
    }

    fn expert(&self) -> iil_envs::Action {
        iil_envs::Action::Continuous(vec![-0.8 * self.x])
    }

    fn feedback(&self) -> &dyn FeedbackMap {
        &NoKeys
    }

    fn boxed_clone(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }
}

/// Mirror has no keys and φ = x.
struct NoKeys;

impl FeedbackMap for NoKeys {
    fn keys(&self) -> &[Key] {
        &[]
    }
    fn action_correction(&self, _: Keys, _: f32) -> Option<EnvCorrection> {
        None
    }
    fn feature_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn features(&self, obs: &[f32], out: &mut [f32]) {
        out[0] = obs[0];
    }
    fn feature_correction(&self, _: Keys, _: f32) -> Option<FeatureCorrection> {
        None
    }
}

fn dcoach_config() -> DCoachConfig {
    DCoachConfig {
        error_constant: 0.5,
        learner: LearnerConfig::new(&[16, 16], 16),
    }
}

/// A D-COACH agent for Mirror seeded with `seed`.
fn fresh_dcoach(seed: u64) -> DCoach {
    let space = iil_core::ActionSpace::uniform_box(1, -1.0, 1.0);
    DCoach::new(1, space, dcoach_config(), seed).unwrap()
}

fn resolved(delay: usize, window: usize, kernel: CreditKernel, episodes: usize) -> ResolvedRun {
    let teacher = TeacherConfig {
        kind: Some(TeacherKind::ActionCorrector),
        preset: Preset::Person,
        ..TeacherConfig::default()
    };
    ResolvedRun {
        name: format!("mirror-d{delay}-w{window}"),
        env: "Mirror-v0".into(),
        test_env_options: Options::new(),
        env_options: Options::new(),
        algorithm: AlgorithmConfig::DCoach(dcoach_config()),
        teacher_kind: TeacherKind::ActionCorrector,
        person: teacher.person_model(),
        teacher,
        episodes,
        eval_episodes: 1,
        test_episodes: 0,
        credit_delay: delay,
        credit_window: window,
        credit_kernel: kernel,
        seed: 3,
        log_path: "mirror.mcap".into(),
    }
}

/// Runs `run` with `agent` and `teacher` on Mirror; returns the summary and the log's bytes.
fn teach(
    run: ResolvedRun,
    agent: Box<dyn Agent>,
    teacher: Box<dyn Teacher>,
) -> (RunSummary, Vec<u8>) {
    let info = RunInfo {
        run: run.name.clone(),
        config: serde_json::to_value(&run).unwrap(),
        seed: run.seed,
    };
    let log = RunLog::new(
        Vec::new(),
        Path::new("mirror.mcap"),
        &info,
        ChunkPolicy::default(),
    );
    let session = Session::new(run, Box::new(Mirror::new()), agent, teacher, log.unwrap());
    session.run().unwrap()
}

/// The logged transitions.
fn transitions(log: &[u8]) -> Vec<Transition> {
    let mut out = Vec::new();
    scan(log, |item| {
        if let Item::Message(m) = item
            && m.channel.topic == Topic::Transition.name()
        {
            out.push(serde_json::from_slice(&m.data).unwrap());
        }
        Ok(())
    })
    .unwrap();
    out
}

/// A teacher that corrects every step with h = +1, and every tick after an episode's end.
struct EveryStep;

impl Observer for EveryStep {}

impl Teacher for EveryStep {
    fn new_episode(&mut self) {}
    fn feedback(&mut self, _: TeacherView<'_>) -> Result<Option<Feedback>, TeacherError> {
        Ok(Some(plus_one()))
    }
    fn feedback_after_end(
        &mut self,
        _: &dyn iil_envs::Env,
        _: u64,
    ) -> Result<Option<Feedback>, TeacherError> {
        Ok(Some(plus_one()))
    }
}

fn plus_one() -> Feedback {
    Feedback::Action(ActionCorrection::Shift { h: vec![Some(1.0)] })
}

/// What [`Spy`] saw: per training episode the observations acted on, and every learn call as
/// (episode, step it happened at, step whose observation was learned, label).
#[derive(Default)]
struct Seen {
    episodes: Vec<Vec<Vec<f32>>>,
    learned: Vec<(usize, usize, usize, Vec<f32>)>,
}

/// D-COACH, noting where each label is learned.
struct Spy {
    inner: DCoach,
    seen: Arc<Mutex<Seen>>,
    proposed: Vec<Action>,
}

impl Agent for Spy {
    fn algorithm(&self) -> &'static str {
        self.inner.algorithm()
    }
    fn act(&mut self, obs: &[f32], mode: Mode) -> Result<Action, CoreError> {
        let a = self.inner.act(obs, mode)?;
        if mode == Mode::Train {
            let mut seen = self.seen.lock().unwrap();
            if seen.episodes.is_empty() {
                seen.episodes.push(Vec::new());
            }
            seen.episodes.last_mut().unwrap().push(obs.to_vec());
            self.proposed.push(a.clone());
        }
        Ok(a)
    }
    fn label(&mut self, at: Moment<'_>, feedback: &Feedback) -> Result<Label, CoreError> {
        self.inner.label(at, feedback)
    }
    fn learn(&mut self, obs: &[f32], label: &Label) -> Result<Updates, CoreError> {
        let mut seen = self.seen.lock().unwrap();
        let episode = seen.episodes.len() - 1;
        let steps = &seen.episodes[episode];
        let now = steps.len() - 1;
        let at = steps.iter().position(|o| o == obs).unwrap_or_else(|| {
            panic!("learned an observation not seen in this episode (episode {episode})")
        });
        // D-COACH's label of a +1 correction is built from the action proposed at that step.
        let proposed = &self.proposed[self.proposed.len() - steps.len() + at];
        let Action::Continuous(p) = proposed else {
            unreachable!()
        };
        assert_eq!(
            label.action,
            Action::Continuous(vec![(p[0] + 0.5).min(1.0)])
        );
        let values = match &label.action {
            Action::Continuous(v) => v.clone(),
            Action::Discrete(k) => vec![*k as f32],
        };
        seen.learned.push((episode, now, at, values));
        drop(seen);
        self.inner.learn(obs, label)
    }
    fn step_done(&mut self, t: Executed<'_>) -> Result<Updates, CoreError> {
        self.inner.step_done(t)
    }
    fn end_episode(&mut self) -> Result<Updates, CoreError> {
        self.seen.lock().unwrap().episodes.push(Vec::new());
        self.inner.end_episode()
    }
    fn save(&self) -> Result<Vec<u8>, CoreError> {
        self.inner.save()
    }
    fn load(&mut self, checkpoint: &[u8]) -> Result<(), CoreError> {
        self.inner.load(checkpoint)
    }
}

/// Every learn call of 3 episodes taught by [`EveryStep`], the logged transitions and the
/// steps of the logged feedback events.
fn spied(delay: usize, window: usize, kernel: CreditKernel) -> (Seen, Vec<Transition>, Vec<u64>) {
    let seen = Arc::new(Mutex::new(Seen::default()));
    let spy = Spy {
        inner: fresh_dcoach(5),
        seen: seen.clone(),
        proposed: Vec::new(),
    };
    let (_, log) = teach(
        resolved(delay, window, kernel, 3),
        Box::new(spy),
        Box::new(EveryStep),
    );
    let seen = Arc::try_unwrap(seen).ok().unwrap().into_inner().unwrap();
    let mut events = Vec::new();
    scan(log.as_slice(), |item| {
        if let Item::Message(m) = item
            && m.channel.topic == Topic::Feedback.name()
        {
            let e: FeedbackEvent = serde_json::from_slice(&m.data).unwrap();
            let FeedbackSignal::Correction { step, .. } = e.signal else {
                panic!("{e:?}")
            };
            events.push(step);
        }
        Ok(())
    })
    .unwrap();
    (seen, transitions(&log), events)
}

#[test]
fn labels_land_d_steps_back_and_at_the_first_step_of_the_episode() {
    for d in [0usize, 1, 10] {
        let (seen, log, events) = spied(d, 0, CreditKernel::Uniform);
        // One learn call per step of the 3 episodes, each at max(t − d, 0) of its episode,
        // then one per tick of the d ticks after the episode's end, at its last d steps.
        assert_eq!(seen.learned.len(), 3 * (STEPS + d), "d = {d}");
        for episode in 0..3 {
            let at: Vec<usize> = seen
                .learned
                .iter()
                .filter(|l| l.0 == episode)
                .map(|l| l.2)
                .collect();
            let during = (0..STEPS).map(|t| t.saturating_sub(d));
            let after = STEPS - d..STEPS;
            assert_eq!(at, during.chain(after).collect::<Vec<_>>(), "d = {d}");
        }
        // The feedback events: one per step, and the ticks after the end as steps 100, 101, ...
        let per_episode: Vec<u64> = (0..(STEPS + d) as u64).collect();
        assert_eq!(events, per_episode.repeat(3), "d = {d}");
        let taught: Vec<&Transition> = log.iter().filter(|t| t.phase == Phase::Train).collect();
        assert_eq!(taught.len(), 3 * STEPS);
        for t in taught {
            let want = t.step.saturating_sub(d as u64);
            assert_eq!(
                t.credited_steps,
                Some(vec![want]),
                "d = {d}, step {}",
                t.step
            );
            assert!(t.expert.is_some());
        }
        assert!(
            log.iter()
                .filter(|t| t.phase == Phase::Eval)
                .all(|t| t.credited_steps.is_none() && t.expert.is_none())
        );
    }
}

#[test]
fn a_window_spreads_the_label_with_its_kernel_inside_the_episode_and_the_present() {
    let (seen, log, _) = spied(4, 2, CreditKernel::Triangular);
    // The learn calls of a correction at `now` (past the last step 99: after the end).
    let window = |now: usize| {
        let centre = now.saturating_sub(4);
        let mut want = Vec::new();
        for s in centre.saturating_sub(2)..=(centre + 2).min(now).min(STEPS - 1) {
            want.extend(std::iter::repeat_n(s, 3 - s.abs_diff(centre)));
        }
        want
    };
    for t in 0..STEPS {
        let mut want = window(t);
        if t == STEPS - 1 {
            // The 4 ticks after the end, credited to steps 96..=99 and their windows.
            want.extend((STEPS..STEPS + 4).flat_map(window));
        }
        for episode in 0..3 {
            let got: Vec<usize> = seen
                .learned
                .iter()
                .filter(|l| l.0 == episode && l.1 == t)
                .map(|l| l.2)
                .collect();
            assert_eq!(got, want, "episode {episode}, step {t}");
        }
    }
    let first = log
        .iter()
        .find(|t| t.phase == Phase::Train && t.step == 9)
        .unwrap();
    assert_eq!(first.credited_steps, Some(vec![3, 4, 5, 6, 7]));
    let (uniform, _, _) = spied(0, 3, CreditKernel::Uniform);
    let at_50: Vec<usize> = uniform
        .learned
        .iter()
        .filter(|l| l.0 == 1 && l.1 == 50)
        .map(|l| l.2)
        .collect();
    assert_eq!(at_50, [47, 48, 49, 50]);
}

/// Mean |π(x) − expert(x)| over a grid of x, and the least-squares slope of π(x).
fn fit(agent: &mut dyn Agent) -> (f32, f32) {
    let xs: Vec<f32> = (0..41).map(|i| i as f32 / 20.0 - 1.0).collect();
    let ys: Vec<f32> = xs
        .iter()
        .map(|&x| match agent.act(&[x], Mode::Eval).unwrap() {
            Action::Continuous(a) => a[0],
            Action::Discrete(_) => unreachable!(),
        })
        .collect();
    let error = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (y + 0.8 * x).abs())
        .sum::<f32>()
        / 41.0;
    let mean = ys.iter().sum::<f32>() / 41.0;
    let slope = xs.iter().zip(&ys).map(|(x, y)| x * (y - mean)).sum::<f32>()
        / xs.iter().map(|x| x * x).sum::<f32>();
    (error, slope)
}

/// A run of `episodes` episodes taught by the `person` preset (10 steps late, 10% wrong) with
/// `delay` steps of credit: the final policy's (error, slope), the evaluation means, the log.
fn taught_by_a_person(delay: usize, episodes: usize) -> ((f32, f32), Vec<f64>, Vec<u8>) {
    let run = resolved(delay, 0, CreditKernel::Uniform, episodes);
    let env = Mirror::new();
    let teacher = run
        .teacher
        .build(TeacherKind::ActionCorrector, &env, 11)
        .unwrap();
    assert_eq!(run.person, PersonModel::person());
    let (summary, log) = teach(run, Box::new(fresh_dcoach(5)), teacher);
    let evals = summary.training.iter().map(|r| r.eval_mean).collect();
    let mut agent = final_mirror_agent(&log);
    (fit(agent.as_mut()), evals, log)
}

/// The agent attached to a Mirror log (Mirror is not in the env registry, so it is rebuilt
/// here from the config this test uses).
fn final_mirror_agent(log: &[u8]) -> Box<dyn Agent> {
    let mut state = None;
    scan(log, |item| {
        if let Item::Attachment(a) = item {
            state = Some(a.data.into_owned());
        }
        Ok(())
    })
    .unwrap();
    let mut agent = fresh_dcoach(0);
    agent.load(&state.unwrap()).unwrap();
    Box::new(agent)
}

#[test]
fn a_late_teacher_is_learned_with_the_matching_credit_delay_and_not_without() {
    let ((credited_error, credited_slope), _, log) = taught_by_a_person(10, 15);
    let ((plain_error, plain_slope), plain_evals, _) = taught_by_a_person(0, 45);
    // Credited to the step the person reacted to, the policy is the teacher's −0.8·x within
    // 15 episodes.
    assert!(
        credited_error < 0.15 && (credited_slope + 0.8).abs() < 0.2,
        "{credited_error} {credited_slope}"
    );
    // Credited to the step it arrived at, a correction says nothing about that step's x (it
    // is drawn afresh): the policy is biased, not slower. After three times the episodes its
    // slope is not the teacher's and no evaluation of the last 30 episodes comes near the
    // credited policy's error (an evaluation mean of −100·error).
    assert!(
        plain_error > 0.3 && (plain_slope + 0.8).abs() > 0.5,
        "{plain_error} {plain_slope}"
    );
    let best_late = plain_evals[15..].iter().copied().fold(f64::MIN, f64::max);
    assert!(best_late < -30.0, "{plain_evals:?}");
    // The log's estimate finds the person's 10 steps against the logged expert.
    let stats = inspect_reader(log.as_slice()).unwrap();
    let e = &stats.runs["mirror-d10-w0"].delay_estimates[0];
    assert!(e.lag.abs_diff(10) <= 2 && e.agreement > 0.8, "{e:?}");
}
