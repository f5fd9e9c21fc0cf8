//! The replay itself: the log's messages in order drive the env as the session did, and every
//! logged observation, state, reward and episode end is checked against the env's.

use std::collections::VecDeque;

use iil_envs::{Env, Image, Observation};
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::ReplayError;
use super::index::{EpisodeRef, parse};
use super::overlay::{self, Note};
use super::text::Painter;
use crate::contract::StepIndex;
use crate::log::{LoggedRun, RawImage, Topic, base64};
use crate::records::{EpisodeSummary, Phase, Transition};
use crate::run_config::test_options;

/// The episode being replayed.
#[derive(Copy, Clone, Debug)]
struct Open {
    phase: Phase,
    episode: u64,
    /// Its steps replayed so far.
    steps: u64,
}

impl Open {
    fn at(&self) -> StepIndex {
        StepIndex {
            phase: self.phase,
            episode: self.episode,
            step: self.steps,
        }
    }
}

/// The env replaying a log, message by message.
pub(super) struct Replayer<'a> {
    run: &'a LoggedRun,
    target: EpisodeRef,
    size: (usize, usize),
    env: Box<dyn Env>,
    /// The seed of the next reset (the run's at first, as in the session).
    next_seed: Option<u64>,
    /// Episodes begun per phase.
    begun: [u64; Phase::ALL.len()],
    open: Option<Open>,
    /// The env's observation now.
    obs: Observation,
    images: Images,
    /// Steps replayed.
    steps: u64,
    /// The text of the chosen episode's frames (made at its first frame).
    painter: Option<Painter>,
    /// The chosen episode has ended.
    done: bool,
}

impl<'a> Replayer<'a> {
    /// The env of `run`, before its first reset.
    pub(super) fn new(
        run: &'a LoggedRun,
        target: EpisodeRef,
        size: (usize, usize),
    ) -> Result<Self, ReplayError> {
        let env = make(run, &run.env_options)?;
        Ok(Replayer {
            run,
            target,
            size,
            env,
            next_seed: Some(run.seed),
            begun: [0; Phase::ALL.len()],
            open: None,
            obs: Observation::Vector(Vec::new()),
            images: Images::default(),
            steps: 0,
            painter: None,
            done: false,
        })
    }

    /// Replays one message of the log.
    pub(super) fn message<E: From<ReplayError>>(
        &mut self,
        topic: &str,
        data: &[u8],
        frame: &mut impl FnMut(Image) -> Result<(), E>,
        progress: &mut impl FnMut(u64),
    ) -> Result<(), E> {
        match Topic::from_name(topic) {
            Some(Topic::Transition) => {
                let t: Transition = parse(Topic::Transition, data)?;
                self.transition(&t, frame)?;
                progress(self.steps);
            }
            Some(Topic::Episode) => {
                let s: EpisodeSummary = parse(Topic::Episode, data)?;
                self.episode_end(&s, frame)?;
            }
            Some(Topic::Camera) => {
                let image: RawImage = parse(Topic::Camera, data)?;
                self.images.logged(image)?;
            }
            _ => {}
        }
        Ok(())
    }

    /// The chosen episode has been replayed to its end.
    pub(super) fn done(&self) -> bool {
        self.done
    }

    /// Checks that the chosen episode was replayed to its end.
    pub(super) fn finished(&self) -> Result<(), ReplayError> {
        if self.done {
            return Ok(());
        }
        let at = self.open.map(|o| o.at());
        Err(ReplayError::not_replayable(
            at,
            format!(
                "the log ends before the end of {} episode {}",
                self.target.phase.name(),
                self.target.episode
            ),
        ))
    }

    fn is_target(&self, o: &Open) -> bool {
        (o.phase, o.episode) == (self.target.phase, self.target.episode)
    }

    /// Resets the env for episode `episode` of `phase`, as the session does.
    fn begin(&mut self, phase: Phase, episode: u64) -> Result<Open, ReplayError> {
        let open = Open {
            phase,
            episode,
            steps: 0,
        };
        let next = self.begun[phase as usize];
        if episode != next {
            let reason = if self.begun == [0; Phase::ALL.len()] {
                "the log does not start at the run's start: it continues a resumed session \
                 (`serve --resume` reseeds the env at its checkpoint) or its first records are lost"
                    .to_string()
            } else {
                format!(
                    "the log goes on at this episode where {} episode {} was next: episodes are missing",
                    phase.name(),
                    next
                )
            };
            return Err(ReplayError::not_replayable(Some(open.at()), reason));
        }
        self.begun[phase as usize] += 1;
        if phase == Phase::Test && episode == 0 && !self.run.test_env_options.is_empty() {
            let options = test_options(&self.run.env_options, &self.run.test_env_options);
            self.env = make(self.run, &options)?;
            self.next_seed = Some(self.run.seed);
        }
        let env_refused = |e| ReplayError::not_replayable(Some(open.at()), format!("reset: {e}"));
        self.obs = self
            .env
            .reset(self.next_seed.take(), None)
            .map_err(env_refused)?;
        self.images.replayed(open.at(), &self.obs)?;
        self.open = Some(open);
        Ok(open)
    }

    /// One logged step: checked against the env before and after it, drawn if it is the
    /// chosen episode's, and taken with the logged executed action.
    fn transition<E: From<ReplayError>>(
        &mut self,
        t: &Transition,
        frame: &mut impl FnMut(Image) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut open = match self.open {
            Some(o) if (o.phase, o.episode) == (t.phase, t.episode) => o,
            Some(o) => {
                return Err(ReplayError::not_replayable(
                    Some(o.at()),
                    format!(
                        "the log has no end of this episode before {} episode {} starts",
                        t.phase.name(),
                        t.episode
                    ),
                )
                .into());
            }
            None => self.begin(t.phase, t.episode)?,
        };
        let at = open.at();
        let differs = |reason: String| ReplayError::not_replayable(Some(at), reason);
        if t.step != open.steps {
            return Err(differs(format!(
                "the log goes on at step {}: steps are missing",
                t.step
            ))
            .into());
        }
        match (&t.obs, &self.obs) {
            (Some(logged), Observation::Vector(obs)) => {
                same_values("observation", logged, obs).map_err(differs)?;
            }
            (None, Observation::Image(_)) => {}
            _ => {
                return Err(differs(
                    "the logged observation is not of the env's kind (vector or image)".into(),
                )
                .into());
            }
        }
        same_values("state", &t.state, &self.env.state()).map_err(differs)?;
        if self.is_target(&open) {
            self.draw(&Note::Step(t, self.target.length), frame)?;
        }
        let step = self
            .env
            .step(&t.executed)
            .map_err(|e| differs(format!("the env refused the logged executed action: {e}")))?;
        if as_logged(&step.reward).to_bits() != t.reward.to_bits() {
            return Err(differs(format!(
                "the replayed reward {} differs from the logged {}",
                step.reward, t.reward
            ))
            .into());
        }
        if (step.terminated, step.truncated) != (t.terminated, t.truncated) {
            return Err(differs(format!(
                "the replayed step ends the episode as (terminated {}, truncated {}), the logged one as ({}, {})",
                step.terminated, step.truncated, t.terminated, t.truncated
            ))
            .into());
        }
        self.obs = step.obs;
        open.steps += 1;
        self.images.replayed(open.at(), &self.obs)?;
        self.open = Some(open);
        self.steps += 1;
        Ok(())
    }

    /// An episode's summary: the episode must have had its steps; the chosen one's last frame.
    fn episode_end<E: From<ReplayError>>(
        &mut self,
        s: &EpisodeSummary,
        frame: &mut impl FnMut(Image) -> Result<(), E>,
    ) -> Result<(), E> {
        let open = match self.open {
            Some(o) => o,
            // An episode cut before its first step still reset the env.
            None => self.begin(s.phase, s.episode)?,
        };
        let differs = |reason: String| ReplayError::not_replayable(Some(open.at()), reason);
        if (open.phase, open.episode) != (s.phase, s.episode) {
            return Err(differs(format!(
                "the log ends {} episode {} here",
                s.phase.name(),
                s.episode
            ))
            .into());
        }
        if s.length != open.steps {
            return Err(differs(format!(
                "the episode's summary counts {} steps, the log has {}",
                s.length, open.steps
            ))
            .into());
        }
        self.images.settled(open.at())?;
        if self.is_target(&open) {
            self.draw(&Note::End(s), frame)?;
            self.done = true;
        }
        self.open = None;
        Ok(())
    }

    /// Gives `frame` the env's scene now with `note`'s overlays.
    fn draw<E: From<ReplayError>>(
        &mut self,
        note: &Note<'_>,
        frame: &mut impl FnMut(Image) -> Result<(), E>,
    ) -> Result<(), E> {
        let scene = self
            .env
            .scene()
            .ok_or_else(|| ReplayError::NoScene(self.run.env.clone()))?;
        let painter = self
            .painter
            .get_or_insert_with(|| Painter::for_height(self.size.1));
        frame(overlay::frame(scene, note, self.size, painter))
    }
}

/// The env of `run` with `options`.
pub(super) fn make(
    run: &LoggedRun,
    options: &iil_envs::Options,
) -> Result<Box<dyn Env>, ReplayError> {
    iil_envs::make(&run.env, options)
        .map_err(|e| ReplayError::not_replayable(None, format!("its env: {e}")))
}

/// `value` as the log stores it: written as JSON and read back.
fn as_logged<T: Serialize + DeserializeOwned + Copy>(value: &T) -> T {
    serde_json::to_vec(value)
        .ok()
        .and_then(|json| serde_json::from_slice(&json).ok())
        .unwrap_or(*value)
}

/// Checks that the env's `replayed` values, as the log stores them, are the `logged` ones bit
/// for bit; else says where they part.
fn same_values(what: &str, logged: &[f32], replayed: &[f32]) -> Result<(), String> {
    if logged.len() != replayed.len() {
        return Err(format!(
            "the replayed {what} has {} components, the logged one {}",
            replayed.len(),
            logged.len()
        ));
    }
    let first = logged
        .iter()
        .zip(replayed)
        .position(|(l, r)| as_logged(r).to_bits() != l.to_bits());
    match first {
        None => Ok(()),
        Some(i) => Err(format!(
            "the replayed {what} differs from the logged one at component {i} (logged {}, replayed {})",
            logged[i], replayed[i]
        )),
    }
}

/// The camera images of the log and of the replay, paired in order: the log writes an image
/// observation's `/iil/camera` message before the step that sees it (at a reset, before the
/// episode's first transition) or after the step that made it.
#[derive(Default)]
struct Images {
    logged: VecDeque<RawImage>,
    /// The replay's images and the step whose observation each is.
    replayed: VecDeque<(StepIndex, Image)>,
}

impl Images {
    fn logged(&mut self, image: RawImage) -> Result<(), ReplayError> {
        match self.replayed.pop_front() {
            Some((at, replayed)) => same_image(at, &image, &replayed),
            None => {
                self.logged.push_back(image);
                Ok(())
            }
        }
    }

    /// The observation of step `at`, if it is an image.
    fn replayed(&mut self, at: StepIndex, obs: &Observation) -> Result<(), ReplayError> {
        let Observation::Image(image) = obs else {
            return Ok(());
        };
        match self.logged.pop_front() {
            Some(logged) => same_image(at, &logged, image),
            None => {
                self.replayed.push_back((at, image.clone()));
                Ok(())
            }
        }
    }

    /// At an episode's end every image is paired.
    fn settled(&self, at: StepIndex) -> Result<(), ReplayError> {
        if let Some((step, _)) = self.replayed.front() {
            return Err(ReplayError::not_replayable(
                Some(*step),
                "the log has no camera image of this step's observation",
            ));
        }
        if !self.logged.is_empty() {
            return Err(ReplayError::not_replayable(
                Some(at),
                "the log has a camera image the replay does not see",
            ));
        }
        Ok(())
    }
}

/// Checks a replayed image observation against the logged `/iil/camera` image.
fn same_image(at: StepIndex, logged: &RawImage, replayed: &Image) -> Result<(), ReplayError> {
    let size = (replayed.width as u32, replayed.height as u32);
    if (logged.width, logged.height) != size || logged.data != base64(&replayed.rgb) {
        return Err(ReplayError::not_replayable(
            Some(at),
            "the replayed camera image differs from the logged one",
        ));
    }
    Ok(())
}
