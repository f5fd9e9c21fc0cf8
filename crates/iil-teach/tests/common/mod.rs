//! Synthetic CartPole-sized runs for the log's tests, its benchmark and its example.
#![allow(dead_code)]

use std::io::Write;

use iil_envs::Action;
use iil_envs::Key;
use iil_teach::{
    contract::LogError,
    keys::{KeyEvent, KeyInput},
    log::{RunInfo, RunLog},
    records::{
        AppliedFeedback, EpisodeSummary, EvaluationSummary, FeedbackEvent, FeedbackSignal,
        FeedbackSource, Phase, Transition,
    },
};

/// Simulated nanoseconds per step (CartPole's 0.02 s).
pub const DT_NS: u64 = 20_000_000;

/// (topic, log time, data) of a message.
pub type Msg = (String, u64, Vec<u8>);

/// The (topic, log time, data) of `m`.
pub fn msg(m: mcap::Message<'_>) -> Msg {
    (m.channel.topic.clone(), m.log_time, m.data.into_owned())
}

/// (topic, log_time, data) of every message of a finished file, read strictly (footer,
/// summary, CRCs).
pub fn messages(bytes: &[u8]) -> Vec<Msg> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| msg(m.unwrap()))
        .collect()
}

/// The run's name.
pub const RUN: &str = "cartpole-dcoach-s0";

pub fn info() -> RunInfo {
    RunInfo {
        run: RUN.into(),
        config: serde_json::json!({"env": "CartPole-v0", "algorithm": "d-coach", "teacher": "oracle"}),
        seed: 0,
    }
}

/// A small deterministic generator (SplitMix64) so the samples need no PRNG crate.
pub struct Gen(pub u64);

impl Gen {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [-1, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 23) as f32 - 1.0
    }
}

/// A CartPole-like transition: 4 observation floats drifting like a balancing pole, the same
/// state, a discrete action, feedback on about 60% of the steps.
pub fn transition(
    g: &mut Gen,
    state: &mut [f32; 4],
    episode: u64,
    step: u64,
    last: bool,
) -> Transition {
    for (i, x) in state.iter_mut().enumerate() {
        *x = (*x * 0.98 + 0.02 * g.unit() * (i as f32 + 1.0)).clamp(-2.4, 2.4);
    }
    let proposed = (g.next() & 1) as usize;
    // Mostly action corrections, now and then the other kinds (for schema coverage).
    let feedback = (g.next() % 10 < 6).then(|| match g.next() % 8 {
        0 => AppliedFeedback::StateCorrection {
            h: vec![Some(1.0), None],
            source: FeedbackSource::Keyboard,
        },
        1 => AppliedFeedback::Intervention {
            action: Action::Discrete(1 - proposed),
            source: FeedbackSource::Protocol,
        },
        _ => AppliedFeedback::ActionCorrection {
            h: vec![Some((1 - proposed) as f32)],
            source: FeedbackSource::Scripted,
        },
    });
    let label = feedback.as_ref().map(|_| vec![(1 - proposed) as f32]);
    let credited_steps = feedback.as_ref().map(|_| vec![step.saturating_sub(2)]);
    Transition {
        run: RUN.to_string(),
        episode,
        step,
        phase: Phase::Train,
        obs: Some(state.to_vec()),
        state: state.to_vec(),
        proposed: Action::Discrete(proposed),
        feedback,
        label,
        desired_state: None,
        credited_steps,
        expert: Some(Action::Discrete(1 - proposed)),
        executed: Action::Discrete(proposed),
        reward: 1.0,
        terminated: last,
        truncated: false,
        info: if last {
            [("final_distance".to_string(), f64::from(state[0].abs()))].into()
        } else {
            Default::default()
        },
    }
}

/// Writes `episodes` episodes of `steps` steps: transitions, a key event every 10 steps, an
/// episode summary, an evaluation; weights attached at the end. Calls `closed(episode, steps
/// so far)` after each episode (when its chunk is on disk). Returns the transitions written.
pub fn write_run<W: Write>(
    log: &mut RunLog<W>,
    seed: u64,
    episodes: u64,
    steps: u64,
    mut closed: impl FnMut(u64, u64),
) -> Result<Vec<Transition>, LogError> {
    let mut g = Gen(seed);
    let mut written = Vec::new();
    let mut t = 0u64;
    for episode in 0..episodes {
        let mut state = [0.0f32; 4];
        let mut feedback = 0;
        for step in 0..steps {
            let tr = transition(&mut g, &mut state, episode, step, step + 1 == steps);
            feedback += tr.feedback.is_some() as u64;
            log.transition(t * DT_NS, &tr)?;
            if step % 10 == 0 {
                let event = FeedbackEvent {
                    run: RUN.to_string(),
                    arrival_ns: t * DT_NS,
                    global_step: t,
                    source: FeedbackSource::Keyboard,
                    signal: match step % 30 {
                        0 => FeedbackSignal::Key {
                            key: KeyInput::Feedback(Key::Left),
                            event: KeyEvent::Press,
                        },
                        10 => FeedbackSignal::Correction {
                            step,
                            h: vec![Some(-1.0), None],
                        },
                        _ => FeedbackSignal::Intervention {
                            step,
                            action: Action::Continuous(vec![0.5, -0.25]),
                        },
                    },
                };
                log.feedback(t * DT_NS, &event)?;
            }
            written.push(tr);
            t += 1;
        }
        log.episode(
            t * DT_NS,
            &EpisodeSummary {
                run: RUN.to_string(),
                phase: Phase::Train,
                episode,
                episode_return: steps as f64,
                length: steps,
                feedback_count: feedback,
                feedback_rate: feedback as f64 / steps as f64,
                terminated: true,
                truncated: false,
            },
        )?;
        let returns: Vec<f64> = (0..9).map(|i| (episode * 20 + i) as f64).collect();
        let mean = returns.iter().sum::<f64>() / 9.0;
        log.evaluation(
            t * DT_NS,
            &EvaluationSummary {
                run: RUN.to_string(),
                after_episode: episode,
                mean,
                solved: mean >= 195.0,
                returns,
            },
        )?;
        closed(episode, written.len() as u64);
    }
    log.attach(
        t * DT_NS,
        "policy.safetensors",
        b"not really safetensors, just bytes",
    )?;
    Ok(written)
}
