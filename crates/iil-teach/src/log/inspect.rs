//! A summary of a log: runs, episodes, evaluations, feedback, per-channel message counts, and
//! the teacher's estimated reaction delay ([`super::delay`]). Works on a file without footer
//! or with damaged chunks too (it reads linearly, see [`scan`]; the damage is listed).

use std::{
    collections::BTreeMap,
    fmt,
    fs::File,
    io::{BufReader, Read},
    path::Path,
};

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::delay::{DelayEstimate, TaughtEpisodes};
use super::final_agent::{final_agent, policy_action};
use super::{CONFIG_METADATA, Damage, Item, Topic, scan};
use crate::contract::LogError;
use crate::log::{AGENT_ATTACHMENT, CLIENT_METADATA};
use crate::records::{EpisodeSummary, EvaluationSummary, FeedbackEvent, Phase, Transition};

/// Figures of one run in a log.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RunStats {
    /// Transitions per phase.
    pub steps: BTreeMap<Phase, u64>,
    /// Transitions that had feedback, per phase.
    pub steps_with_feedback: BTreeMap<Phase, u64>,
    /// Raw feedback events received.
    pub feedback_events: u64,
    /// Finished episodes per phase.
    pub episodes: BTreeMap<Phase, u64>,
    /// Mean feedback rate of the training episodes.
    pub train_feedback_rate: Option<f64>,
    /// Evaluations (one per training episode).
    pub evaluations: u64,
    /// The mean of the last evaluation.
    pub last_evaluation_mean: Option<f64>,
    /// The best evaluation mean.
    pub best_evaluation_mean: Option<f64>,
    /// The first training episode (counted from 1) whose evaluation was solved.
    pub solved_at: Option<u64>,
    /// The teacher's reaction delay estimated from the action corrections, against the
    /// logged expert actions and against the final policy (`log::delay`).
    pub delay_estimates: Vec<DelayEstimate>,
    /// Why an estimate is missing (no corrections, no expert actions, no agent attachment).
    pub delay_notes: Vec<String>,
    /// Test episodes per target, for envs whose last step's info has `target` and `success`
    /// (KukaReach: the thesis reports success and final distance per target position).
    pub test_targets: BTreeMap<u32, TargetOutcome>,
}

/// The test episodes that had one target.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct TargetOutcome {
    /// Episodes.
    pub episodes: u64,
    /// Episodes that ended with `success` = 1.
    pub successes: u64,
    /// The mean of the last step's `final_distance` (absent: `distance`).
    pub mean_final_distance: f64,
}

/// The summary of a log file.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Inspection {
    /// The data section ended properly (the writer finished the file).
    pub complete: bool,
    /// Why reading stopped early (a cut file), if it did.
    pub stopped: Option<String>,
    /// Intact chunks read.
    pub chunks: u64,
    /// The damaged records skipped (the file's other records are all counted).
    pub damaged: Vec<Damage>,
    /// Messages per channel topic.
    pub channels: BTreeMap<String, u64>,
    /// Figures per run name.
    pub runs: BTreeMap<String, RunStats>,
    /// Metadata record names, in file order.
    pub metadata: Vec<String>,
    /// The clients that taught through the daemon (`iil.client`: name, protocol version), in
    /// file order; none for a run taught in-process by its config's teacher.
    pub clients: Vec<(String, String)>,
    /// Attachment names and sizes in bytes, in file order.
    pub attachments: Vec<(String, usize)>,
    /// Messages on our channels that do not parse as their record type.
    pub unreadable: u64,
    /// The first of those parse errors.
    pub first_unreadable: Option<String>,
}

/// Inspects the log at `path`.
pub fn inspect(path: &Path) -> Result<Inspection, LogError> {
    let file = File::open(path).map_err(|e| LogError::io(path, e))?;
    inspect_reader(BufReader::new(file))
}

/// Inspects a log read from `input`.
pub fn inspect_reader(input: impl Read) -> Result<Inspection, LogError> {
    let mut out = Inspection::default();
    let mut seen = Seen::default();
    let end = scan(input, |item| {
        match item {
            Item::Message(m) => {
                *out.channels.entry(m.channel.topic.clone()).or_default() += 1;
                if let Some(topic) = Topic::from_name(&m.channel.topic) {
                    out.record(topic, &m.data, &mut seen);
                }
            }
            Item::Metadata(m) => {
                if m.name == CONFIG_METADATA
                    && let Some(run) = m.metadata.get("run")
                {
                    out.runs.entry(run.clone()).or_default();
                    if let Some(config) = m.metadata.get("config") {
                        seen.configs.insert(run.clone(), config.clone());
                    }
                }
                if m.name == CLIENT_METADATA {
                    out.clients.push(client_of(&m.metadata));
                }
                out.metadata.push(m.name);
            }
            Item::Attachment(a) => {
                out.attachments.push((a.name.clone(), a.data.len()));
                if a.name == AGENT_ATTACHMENT {
                    seen.agent = Some(a.data.into_owned());
                }
            }
            Item::Header(_) | Item::Channel(_) | Item::ChunkEnd => {}
        }
        Ok(())
    })?;
    for (run, (sum, n)) in std::mem::take(&mut seen.rates) {
        out.runs.entry(run).or_default().train_feedback_rate = Some(sum / n as f64);
    }
    seen.estimate_delays(&mut out.runs);
    out.complete = end.complete;
    out.stopped = end.stopped;
    out.chunks = end.chunks;
    out.damaged = end.damaged;
    Ok(out)
}

/// What the summary gathers besides its counts.
#[derive(Default)]
struct Seen {
    /// (sum, count) of the training episodes' feedback rates per run.
    rates: BTreeMap<String, (f64, u64)>,
    /// The training steps per run.
    taught: BTreeMap<String, TaughtEpisodes>,
    /// The `iil.config` record per run.
    configs: BTreeMap<String, String>,
    /// The last agent attachment.
    agent: Option<Vec<u8>>,
}

impl Seen {
    /// Each run's delay estimates against the expert and against the final policy (the agent
    /// attachment, when the log holds one run).
    fn estimate_delays(self, runs: &mut BTreeMap<String, RunStats>) {
        let single = self.configs.len() == 1;
        for (name, taught) in &self.taught {
            let stats = runs.entry(name.clone()).or_default();
            if !taught.has_corrections() {
                stats.delay_notes.push(
                    "no action corrections (state corrections and interventions are not compared)"
                        .into(),
                );
                continue;
            }
            match taught.against_expert() {
                Some(e) => stats.delay_estimates.push(e),
                None => stats
                    .delay_notes
                    .push("expert: the training steps do not all record the expert's action, or too few corrections".into()),
            }
            let policy = match (self.configs.get(name), &self.agent) {
                (Some(config), Some(state)) if single => {
                    final_agent(config, state).and_then(|mut agent| {
                        taught
                            .against_policy(|obs| policy_action(agent.as_mut(), obs))
                            .map_err(|e| e.to_string())
                    })
                }
                _ => Err(format!(
                    "no iil.config record and {AGENT_ATTACHMENT} attachment of this run alone"
                )),
            };
            match policy {
                Ok(Some(e)) => stats.delay_estimates.push(e),
                Ok(None) => stats
                    .delay_notes
                    .push("final policy: image observations or too few corrections".into()),
                Err(e) => stats.delay_notes.push(format!("final policy: {e}")),
            }
        }
    }
}

impl Inspection {
    fn record(&mut self, topic: Topic, data: &[u8], seen: &mut Seen) {
        match topic {
            Topic::Transition => {
                if let Some(t) = self.parse::<Transition>(data) {
                    let run = self.runs.entry(t.run.clone()).or_default();
                    if t.phase == Phase::Test && (t.terminated || t.truncated) {
                        run.record_target(&t);
                    }
                    *run.steps.entry(t.phase).or_default() += 1;
                    if t.feedback.is_some() {
                        *run.steps_with_feedback.entry(t.phase).or_default() += 1;
                    }
                    if t.phase == Phase::Train {
                        seen.taught.entry(t.run.clone()).or_default().push(t);
                    }
                }
            }
            Topic::Feedback => {
                if let Some(e) = self.parse::<FeedbackEvent>(data) {
                    self.runs.entry(e.run).or_default().feedback_events += 1;
                }
            }
            Topic::Episode => {
                if let Some(s) = self.parse::<EpisodeSummary>(data) {
                    if s.phase == Phase::Train {
                        let rate = seen.rates.entry(s.run.clone()).or_default();
                        *rate = (rate.0 + s.feedback_rate, rate.1 + 1);
                    }
                    let run = self.runs.entry(s.run).or_default();
                    *run.episodes.entry(s.phase).or_default() += 1;
                }
            }
            Topic::Evaluation => {
                if let Some(s) = self.parse::<EvaluationSummary>(data) {
                    let run = self.runs.entry(s.run).or_default();
                    run.evaluations += 1;
                    run.last_evaluation_mean = Some(s.mean);
                    let best = run.best_evaluation_mean.map_or(s.mean, |b| b.max(s.mean));
                    run.best_evaluation_mean = Some(best);
                    if s.solved && run.solved_at.is_none() {
                        run.solved_at = Some(s.after_episode + 1);
                    }
                }
            }
            Topic::Camera => {}
        }
    }

    /// Parses one message, counting it as unreadable if it does not parse.
    fn parse<T: DeserializeOwned>(&mut self, data: &[u8]) -> Option<T> {
        match serde_json::from_slice(data) {
            Ok(record) => Some(record),
            Err(e) => {
                self.unreadable += 1;
                self.first_unreadable.get_or_insert_with(|| e.to_string());
                None
            }
        }
    }
}

impl RunStats {
    /// Counts the last step `t` of a test episode under its target, if its info has one.
    fn record_target(&mut self, t: &Transition) {
        let (Some(&target), Some(&success)) = (t.info.get("target"), t.info.get("success")) else {
            return;
        };
        let distance = t.info.get("final_distance").or(t.info.get("distance"));
        let o = self.test_targets.entry(target as u32).or_default();
        let n = o.episodes as f64;
        o.mean_final_distance =
            (o.mean_final_distance * n + distance.copied().unwrap_or(f64::NAN)) / (n + 1.0);
        o.episodes += 1;
        o.successes += u64::from(success >= 0.5);
    }
}

fn per_phase(counts: &BTreeMap<Phase, u64>) -> String {
    if counts.is_empty() {
        return "0".into();
    }
    let parts: Vec<String> = counts
        .iter()
        .map(|(p, n)| format!("{} {n}", p.name()))
        .collect();
    parts.join(", ")
}

/// (name, protocol version) of an `iil.client` record; a client that gave no name is "unnamed".
fn client_of(fields: &BTreeMap<String, String>) -> (String, String) {
    let field = |key: &str, absent: &str| {
        let value = fields.get(key).filter(|v| !v.is_empty());
        value.map_or(absent.to_string(), Clone::clone)
    };
    (field("client", "unnamed"), field("protocol", "?"))
}

/// `items` joined by commas, or `none` when there are none.
fn listed(items: impl Iterator<Item = String>, none: &str) -> String {
    let items: Vec<String> = items.collect();
    if items.is_empty() {
        none.to_string()
    } else {
        items.join(", ")
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.2}"))
}

impl fmt::Display for Inspection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let state = match (&self.stopped, self.complete) {
            (_, true) => "complete".to_string(),
            (Some(reason), false) => {
                format!("incomplete (read up to the last complete record: {reason})")
            }
            (None, false) => "incomplete".to_string(),
        };
        writeln!(f, "file:         {state}, {} chunks", self.chunks)?;
        for damage in &self.damaged {
            writeln!(f, "damaged:      {damage}")?;
        }
        writeln!(f, "channels:")?;
        for (topic, n) in &self.channels {
            writeln!(f, "  {topic:<18} {n:>9} messages")?;
        }
        writeln!(f, "metadata:     {}", self.metadata.join(", "))?;
        let clients = self
            .clients
            .iter()
            .map(|(name, protocol)| format!("{name} over the daemon (protocol {protocol})"));
        writeln!(
            f,
            "taught by:    {}",
            listed(clients, "the config's teacher, in-process")
        )?;
        let attachments = self
            .attachments
            .iter()
            .map(|(name, n)| format!("{name} ({n} bytes)"));
        writeln!(f, "attachments:  {}", listed(attachments, "none"))?;
        for (name, run) in &self.runs {
            writeln!(f, "run {name}:")?;
            writeln!(f, "  steps:          {}", per_phase(&run.steps))?;
            writeln!(
                f,
                "  with feedback:  {}",
                per_phase(&run.steps_with_feedback)
            )?;
            writeln!(f, "  feedback events {}", run.feedback_events)?;
            writeln!(f, "  episodes:       {}", per_phase(&run.episodes))?;
            writeln!(f, "  train feedback rate {}", opt(run.train_feedback_rate))?;
            writeln!(
                f,
                "  evaluations:    {} (last mean {}, best {}, solved at {})",
                run.evaluations,
                opt(run.last_evaluation_mean),
                opt(run.best_evaluation_mean),
                run.solved_at.map_or("-".into(), |e| format!("episode {e}"))
            )?;
            for e in &run.delay_estimates {
                writeln!(
                    f,
                    "  teacher delay:  {} steps against {} (agreement {:.2}, {} at lag 0; {} corrections)",
                    e.lag,
                    e.reference.describe(),
                    e.agreement,
                    opt(e.agreement_at_zero),
                    e.corrections
                )?;
            }
            for note in &run.delay_notes {
                writeln!(f, "  teacher delay:  not estimated ({note})")?;
            }
            for (target, o) in &run.test_targets {
                writeln!(
                    f,
                    "  test target {target}:  {} of {} successes, mean final distance {:.4}",
                    o.successes, o.episodes, o.mean_final_distance
                )?;
            }
        }
        if let Some(e) = &self.first_unreadable {
            writeln!(f, "unreadable:   {} messages (first: {e})", self.unreadable)?;
        }
        Ok(())
    }
}
