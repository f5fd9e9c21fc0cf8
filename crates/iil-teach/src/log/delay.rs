//! The teacher's reaction delay, estimated from a finished log: the lag at which the action
//! corrections of the training episodes best agree with a reference of what was right.
//!
//! A correction h given at step t by a teacher reacting d steps late is about step t − d, so
//! it agrees best with the reference's correction of that step. For each lag L in
//! 0 ..= [`MAX_LAG`] and every correction at a step t ≥ L of its episode:
//!
//! - continuous actions: each corrected component (h_k ≠ 0) agrees when
//!   h_k · (r_k − a_k) > 0, with a the action the agent proposed at t − L and r the reference's
//!   action there;
//! - discrete actions: the correction (the action k asked for) agrees when r = k and the agent
//!   proposed another action at t − L.
//!
//! The agreement at L is the fraction of agreeing comparisons; the estimate is the lag of the
//! highest agreement (the smallest such lag on a tie), among lags with at least
//! [`MIN_COMPARISONS`] comparisons. The references: the env's expert action, which the
//! training transitions record (`expert`; scripted and human runs alike), and the final
//! policy (the log's agent attachment, run on the logged observations) — for a human teacher,
//! whose target is their own, not the env's expert. State corrections and interventions are
//! not compared (a state correction's sign depends on the env's dynamics, an intervention
//! carries the teacher's own action).

use iil_envs::Action;
use serde::Serialize;

use crate::records::{AppliedFeedback, Phase, Transition};

/// The largest lag compared, in steps (0.8 s at 50 Hz).
pub const MAX_LAG: usize = 40;

/// Comparisons a lag needs to count.
pub const MIN_COMPARISONS: usize = 20;

/// What the corrections are compared with.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DelayReference {
    /// The env's expert action logged at each training step.
    Expert,
    /// The final policy's mean action on each logged observation.
    FinalPolicy,
}

impl DelayReference {
    /// How the text summary names it.
    pub fn describe(self) -> &'static str {
        match self {
            DelayReference::Expert => "the expert",
            DelayReference::FinalPolicy => "the final policy",
        }
    }
}

/// The estimated delay against one reference.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DelayEstimate {
    /// What the corrections were compared with.
    pub reference: DelayReference,
    /// The estimated delay in steps.
    pub lag: usize,
    /// The agreement at that lag.
    pub agreement: f64,
    /// The agreement at lag 0 (crediting every correction to its own step).
    pub agreement_at_zero: Option<f64>,
    /// The action corrections compared.
    pub corrections: usize,
    /// The agreement per lag 0 ..= MAX_LAG (`None`: too few comparisons).
    pub curve: Vec<Option<f64>>,
}

/// One training step as the estimate needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct TaughtStep {
    /// The observation (`None` for images).
    pub obs: Option<Vec<f32>>,
    /// The action the agent proposed.
    pub proposed: Action,
    /// The expert's action, when the log has it.
    pub expert: Option<Action>,
    /// The action correction given at this step, if any.
    pub h: Option<Vec<Option<f32>>>,
}

/// The training episodes of one run, step by step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TaughtEpisodes {
    /// Training episode index and its steps, in log order.
    episodes: Vec<(u64, Vec<TaughtStep>)>,
}

impl TaughtEpisodes {
    /// Notes `t` if it is a step of a training episode.
    pub fn push(&mut self, t: Transition) {
        if t.phase != Phase::Train {
            return;
        }
        let h = match t.feedback {
            Some(AppliedFeedback::ActionCorrection { h, .. }) => Some(h),
            _ => None,
        };
        let step = TaughtStep {
            obs: t.obs,
            proposed: t.proposed,
            expert: t.expert,
            h,
        };
        match self.episodes.last_mut() {
            Some((e, steps)) if *e == t.episode => steps.push(step),
            _ => self.episodes.push((t.episode, vec![step])),
        }
    }

    /// Any action correction was logged.
    pub fn has_corrections(&self) -> bool {
        self.steps().any(|s| s.h.is_some())
    }

    /// Every step, in order.
    pub fn steps(&self) -> impl Iterator<Item = &TaughtStep> {
        self.episodes.iter().flat_map(|(_, steps)| steps)
    }

    /// The estimate against the logged expert actions (`None`: the log has none, or too few
    /// corrections).
    pub fn against_expert(&self) -> Option<DelayEstimate> {
        let references: Option<Vec<Vec<Action>>> = self
            .episodes
            .iter()
            .map(|(_, steps)| steps.iter().map(|s| s.expert.clone()).collect())
            .collect();
        estimate(self, &references?, DelayReference::Expert)
    }

    /// The estimate against `policy`'s action on each logged observation (`None`: too few
    /// corrections, or image observations, which the log does not hold).
    pub fn against_policy<E>(
        &self,
        mut policy: impl FnMut(&[f32]) -> Result<Action, E>,
    ) -> Result<Option<DelayEstimate>, E> {
        let mut references = Vec::with_capacity(self.episodes.len());
        for (_, steps) in &self.episodes {
            let mut actions = Vec::with_capacity(steps.len());
            for step in steps {
                let Some(obs) = &step.obs else {
                    return Ok(None);
                };
                actions.push(policy(obs)?);
            }
            references.push(actions);
        }
        Ok(estimate(self, &references, DelayReference::FinalPolicy))
    }
}

/// (agreeing, compared) of correction `h` with `reference` at a step where `proposed` was
/// proposed.
fn agreement(h: &[Option<f32>], proposed: &Action, reference: &Action) -> (usize, usize) {
    match (proposed, reference) {
        (Action::Discrete(p), Action::Discrete(r)) => match h.first().copied().flatten() {
            Some(k) => {
                let k = k.round() as usize;
                (usize::from(*r == k && *p != k), 1)
            }
            None => (0, 0),
        },
        (Action::Continuous(p), Action::Continuous(r)) => h
            .iter()
            .zip(p.iter().zip(r))
            .filter_map(|(h, (p, r))| h.filter(|&h| h != 0.0).map(|h| h * (r - p) > 0.0))
            .fold((0, 0), |(a, n), agrees| (a + usize::from(agrees), n + 1)),
        _ => (0, 0),
    }
}

/// The agreement curve of `taught`'s corrections with `references` (one action per step) and
/// its best lag.
fn estimate(
    taught: &TaughtEpisodes,
    references: &[Vec<Action>],
    reference: DelayReference,
) -> Option<DelayEstimate> {
    let mut counts = [(0usize, 0usize); MAX_LAG + 1];
    let mut corrections = 0;
    for ((_, steps), refs) in taught.episodes.iter().zip(references) {
        for (t, step) in steps.iter().enumerate() {
            let Some(h) = &step.h else { continue };
            corrections += 1;
            for (lag, count) in counts.iter_mut().enumerate().take(t + 1) {
                let past = &steps[t - lag];
                let (a, n) = agreement(h, &past.proposed, &refs[t - lag]);
                *count = (count.0 + a, count.1 + n);
            }
        }
    }
    let curve: Vec<Option<f64>> = counts
        .iter()
        .map(|&(a, n)| (n >= MIN_COMPARISONS).then(|| a as f64 / n as f64))
        .collect();
    let (lag, agreement) = curve
        .iter()
        .enumerate()
        .filter_map(|(lag, a)| a.map(|a| (lag, a)))
        .fold(None, |best: Option<(usize, f64)>, (lag, a)| match best {
            Some((_, b)) if b >= a => best,
            _ => Some((lag, a)),
        })?;
    Some(DelayEstimate {
        reference,
        lag,
        agreement,
        agreement_at_zero: curve[0],
        corrections,
        curve,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::FeedbackSource;

    /// A run of `episodes` episodes of 300 steps: the expert's action is a slow random walk,
    /// the agent proposes 0, and a teacher reacting `delay` steps late corrects with the sign
    /// of what it saw then on every third step, wrong one time in `wrong`.
    fn delayed_run(delay: usize, wrong: u64) -> TaughtEpisodes {
        let mut x = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut taught = TaughtEpisodes::default();
        for episode in 0..3 {
            let mut expert = Vec::new();
            let mut a = 0.0f32;
            for step in 0..300u64 {
                a = (a + ((next() % 2001) as f32 / 1000.0 - 1.0) * 0.3).clamp(-1.0, 1.0);
                expert.push(a);
                let t = step as usize;
                let feedback = (t >= delay && next() % 3 == 0).then(|| {
                    let seen = expert[t - delay].signum();
                    let h = if next() % wrong == 0 { -seen } else { seen };
                    AppliedFeedback::ActionCorrection {
                        h: vec![Some(h)],
                        source: FeedbackSource::Scripted,
                    }
                });
                taught.push(Transition {
                    run: "r".into(),
                    episode,
                    step,
                    phase: Phase::Train,
                    obs: Some(vec![a]),
                    state: vec![],
                    proposed: Action::Continuous(vec![0.0]),
                    feedback,
                    label: None,
                    desired_state: None,
                    credited_steps: None,
                    expert: Some(Action::Continuous(vec![a])),
                    executed: Action::Continuous(vec![0.0]),
                    reward: 0.0,
                    terminated: false,
                    truncated: false,
                    info: Default::default(),
                });
            }
        }
        taught
    }

    #[test]
    fn the_estimate_finds_the_teachers_delay() {
        for delay in [0, 3, 10, 25] {
            let taught = delayed_run(delay, 10);
            let e = taught.against_expert().unwrap();
            assert_eq!(e.lag, delay, "{e:?}");
            assert!(e.agreement > 0.85, "{e:?}");
            // The logged observation is the expert's action: the policy a = o agrees the same.
            let p = taught
                .against_policy(|o| Ok::<_, ()>(Action::Continuous(o.to_vec())))
                .unwrap()
                .unwrap();
            assert_eq!((p.lag, p.curve), (delay, e.curve));
        }
    }

    #[test]
    fn discrete_corrections_agree_when_the_reference_asks_for_them() {
        let (p, r) = (Action::Discrete(0), Action::Discrete(1));
        assert_eq!(agreement(&[Some(1.0)], &p, &r), (1, 1));
        assert_eq!(agreement(&[Some(1.0)], &r, &r), (0, 1));
        assert_eq!(agreement(&[Some(0.0)], &p, &r), (0, 1));
        let c = |v: &[f32]| Action::Continuous(v.to_vec());
        let h = [Some(1.0), None, Some(-1.0)];
        assert_eq!(agreement(&h, &c(&[0.0; 3]), &c(&[0.5, 9.0, 0.5])), (1, 2));
    }

    #[test]
    fn without_expert_or_corrections_there_is_no_estimate() {
        let mut taught = delayed_run(5, 10);
        assert!(taught.has_corrections());
        for (_, steps) in &mut taught.episodes {
            steps[7].expert = None;
        }
        assert!(taught.against_expert().is_none());
        assert!(!TaughtEpisodes::default().has_corrections());
        assert!(TaughtEpisodes::default().against_expert().is_none());
    }
}
