//! The scripted teachers as a client of the daemon (`iil-teach teacher --connect`). The
//! client keeps a mirror of the daemon's env: it resets it at every episode's first
//! observation (with the run's seed the first time, as the session does) and steps it with
//! every `executed` action, and checks at every step that the mirror's state is the one the
//! daemon shows, so a scripted teacher sees exactly what it sees in-process. With the
//! realtime clock it sends only its feedback (which the daemon applies at the next tick).

use std::io::{BufRead, BufReader, Read, Write};

use iil_envs::Env;

use super::{DaemonError, wire};
use crate::contract::{Teacher, TeacherView};
use crate::convert::{observation_vector, to_core_action};
use crate::protocol::{
    DaemonMessage, ErrorReply, ObservationMessage, PROTOCOL_VERSION, TeacherMessage,
};
use crate::records::Phase;
use crate::run_config::ResolvedRun;
use crate::session::PERSON_SEED_MIX;

/// What a client did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Taught {
    /// Observations answered.
    pub steps: u64,
    /// Of which with feedback.
    pub feedback: u64,
    /// Episodes the daemon reported finished.
    pub episodes: u64,
    /// Error replies the daemon sent (a scripted client expects none).
    pub errors: Vec<ErrorReply>,
}

/// Teaches `run` with its scripted teacher over a connection (`input` from the daemon,
/// `output` to it) until the daemon closes it.
pub fn teach(
    run: &ResolvedRun,
    input: impl Read,
    mut output: impl Write,
) -> Result<Taught, DaemonError> {
    let mut env =
        iil_envs::make(&run.env, &run.env_options).map_err(crate::contract::RunError::from)?;
    let mut teacher = run
        .teacher
        .build(run.teacher_kind, env.as_ref(), run.seed ^ PERSON_SEED_MIX)
        .map_err(crate::contract::RunError::from)?;
    let mut mirror = Mirror {
        seed: Some(run.seed),
        obs: Vec::new(),
        taught: 0,
    };
    let mut lines = BufReader::new(input).lines();
    let mut send = |message: &TeacherMessage| -> Result<(), DaemonError> {
        let mut line =
            serde_json::to_vec(message).map_err(|e| DaemonError::Protocol(e.to_string()))?;
        line.push(b'\n');
        output
            .write_all(&line)
            .and_then(|()| output.flush())
            .map_err(DaemonError::io("writing to the daemon"))
    };
    let hello = TeacherMessage::Hello {
        protocol: PROTOCOL_VERSION,
        client: Some(format!(
            "iil-teach teacher ({}, preset {})",
            run.teacher_kind,
            run.teacher.preset.name()
        )),
        scenes: false,
        wait_for_start: false,
    };
    send(&hello)?;
    let mut taught = Taught::default();
    let mut ready = false;
    // With the realtime clock nothing waits for `step`: only feedback is sent.
    let mut lockstep = true;
    for line in lines.by_ref() {
        let line = line.map_err(DaemonError::io("reading from the daemon"))?;
        let message: DaemonMessage = serde_json::from_str(&line)
            .map_err(|e| DaemonError::Protocol(format!("{e}: {line}")))?;
        match message {
            DaemonMessage::Ready(r) => {
                let space = wire::feedback_space(run, env.as_ref());
                if r.env != run.env || r.feedback != space {
                    return Err(DaemonError::Protocol(format!(
                        "the daemon teaches {} with feedback {:?}; this teacher is for {} with {:?}",
                        r.env, r.feedback, run.env, space
                    )));
                }
                ready = true;
                lockstep = r.clock == crate::protocol::Clock::Lockstep;
            }
            _ if !ready => {
                return Err(DaemonError::Protocol(format!(
                    "expected `ready` first, got {line}"
                )));
            }
            DaemonMessage::Observation(o) => {
                let answer = mirror.observe(&mut env, teacher.as_mut(), &o)?;
                taught.steps += 1;
                let given = !matches!(answer, TeacherMessage::Step { .. });
                taught.feedback += u64::from(given);
                if given || lockstep {
                    send(&answer)?;
                }
            }
            DaemonMessage::Late(l) => {
                let answer = mirror.late(env.as_ref(), teacher.as_mut(), l.step)?;
                let given = !matches!(answer, TeacherMessage::Step { .. });
                taught.feedback += u64::from(given);
                if given || lockstep {
                    send(&answer)?;
                }
            }
            DaemonMessage::Executed(e) => {
                let step = env
                    .step(&e.action)
                    .map_err(crate::contract::RunError::from)?;
                observation_vector(&step.obs, &mut mirror.obs);
            }
            DaemonMessage::EpisodeEnd(_) => taught.episodes += 1,
            DaemonMessage::Error(e) => taught.errors.push(e),
            DaemonMessage::Evaluation(_)
            | DaemonMessage::Status(_)
            | DaemonMessage::Checkpointed(_)
            | DaemonMessage::Finished(_)
            // It never asks to wait for a start.
            | DaemonMessage::Waiting { .. } => {}
        }
    }
    Ok(taught)
}

/// The client's copy of the daemon's env.
struct Mirror {
    /// The seed of the next reset (the run's, once).
    seed: Option<u64>,
    obs: Vec<f32>,
    /// Taught steps so far (the person model's t).
    taught: u64,
}

impl Mirror {
    /// The teacher's answer to `o`, after bringing the mirror to it.
    fn observe(
        &mut self,
        env: &mut Box<dyn Env>,
        teacher: &mut dyn Teacher,
        o: &ObservationMessage,
    ) -> Result<TeacherMessage, DaemonError> {
        if o.step == 0 {
            let first = env
                .reset(self.seed.take(), None)
                .map_err(crate::contract::RunError::from)?;
            observation_vector(&first, &mut self.obs);
            if o.phase == Phase::Train {
                teacher.new_episode();
            }
        }
        if env.state() != o.state {
            return Err(DaemonError::Protocol(format!(
                "the env mirror diverged at {} episode {} step {}: state {:?}, the daemon shows {:?}",
                o.phase.name(),
                o.episode,
                o.step,
                env.state(),
                o.state
            )));
        }
        if o.phase != Phase::Train {
            return Ok(TeacherMessage::Step { step: o.step });
        }
        let proposed = to_core_action(&o.proposed);
        let feedback = teacher
            .feedback(TeacherView {
                env: env.as_ref(),
                obs: &self.obs,
                proposed: &proposed,
                t: self.taught,
            })
            .map_err(crate::contract::RunError::from)?;
        self.taught += 1;
        Ok(answer(o.step, feedback, env.as_ref()))
    }

    /// The teacher's answer at the late tick `step` after a training episode ended.
    fn late(
        &self,
        env: &dyn Env,
        teacher: &mut dyn Teacher,
        step: u64,
    ) -> Result<TeacherMessage, DaemonError> {
        let feedback = teacher
            .feedback_after_end(env, self.taught)
            .map_err(crate::contract::RunError::from)?;
        Ok(answer(step, feedback, env))
    }
}

/// The message answering `step` with `feedback` (none: `step`).
fn answer(step: u64, feedback: Option<iil_core::Feedback>, env: &dyn Env) -> TeacherMessage {
    let dim = env.spec().action_space.flat_dim();
    match feedback {
        Some(f) => wire::to_message(step, &f, dim),
        None => TeacherMessage::Step { step },
    }
}
