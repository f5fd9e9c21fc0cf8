//! Late-feedback credit (`docs/algorithms.md`, "Late feedback"): a correction that arrives at step
//! t is about step t − d, so it is labelled from and learned at that step (optionally at the steps
//! of a window around it); the label of step t still acts now.
//!
//! The credited steps of a correction at step t, with delay d and window w, are
//! c − w … c + w, where the centre c = max(t − d, first step of the episode), clipped to the
//! episode (never before its first step, so never into the previous episode) and to the
//! present (never after t). The kernel weights a step s by how many times its label is
//! learned — each time the pair joins the algorithm's buffer and its immediate and batch
//! updates run (`Agent::learn`):
//!
//! | kernel | learn calls at s |
//! |---|---|
//! | `uniform` | 1 |
//! | `triangular` | w + 1 − abs(s − c) (the centre w + 1 times, the window's ends once) |
//!
//! With w = 0 both kernels learn the centre once.

use std::collections::VecDeque;
use std::fmt;

use iil_core::Action;
use serde::{Deserialize, Serialize};

/// How a credit window weights its steps (see the module's table).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", try_from = "String")]
pub enum CreditKernel {
    /// Every step of the window learned once.
    #[default]
    Uniform,
    /// The centre learned w + 1 times, one time fewer per step away from it.
    Triangular,
}

impl CreditKernel {
    /// Every kernel.
    pub const ALL: [CreditKernel; 2] = [CreditKernel::Uniform, CreditKernel::Triangular];

    /// The config / CLI name.
    pub fn name(self) -> &'static str {
        match self {
            CreditKernel::Uniform => "uniform",
            CreditKernel::Triangular => "triangular",
        }
    }

    /// How many times the step `offset` steps from the centre of a window of half-width
    /// `window` is learned (0 outside the window).
    pub fn learn_calls(self, offset: usize, window: usize) -> usize {
        match (self, offset <= window) {
            (_, false) => 0,
            (CreditKernel::Uniform, true) => 1,
            (CreditKernel::Triangular, true) => window + 1 - offset,
        }
    }
}

impl TryFrom<String> for CreditKernel {
    type Error = String;

    fn try_from(name: String) -> Result<Self, String> {
        CreditKernel::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                format!("credit_kernel: unknown kernel {name:?}; one of uniform, triangular")
            })
    }
}

impl fmt::Display for CreditKernel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One step a correction is credited to: labelled from its observation and proposed action,
/// learned `learn_calls` times.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Credited {
    /// The step's index in the episode.
    pub step: u64,
    /// Its observation.
    pub obs: Vec<f32>,
    /// The action the agent proposed there.
    pub proposed: Action,
    /// The kernel's weight: how many times its label is learned.
    pub learn_calls: usize,
}

/// The last `delay + window + 1` (step, observation, proposed action) of the episode.
pub(crate) struct CreditHistory {
    delay: usize,
    window: usize,
    kernel: CreditKernel,
    past: VecDeque<(u64, Vec<f32>, Action)>,
}

impl CreditHistory {
    /// Credit `delay` steps back over ± `window` steps weighted by `kernel` (0 and 0: the
    /// thesis' behaviour, nothing kept).
    pub(crate) fn new(delay: usize, window: usize, kernel: CreditKernel) -> Self {
        CreditHistory {
            delay,
            window,
            kernel,
            past: VecDeque::with_capacity(delay + window + 1),
        }
    }

    /// A new episode: no history.
    pub(crate) fn clear(&mut self) {
        self.past.clear();
    }

    fn keeps_history(&self) -> bool {
        self.delay + self.window > 0
    }

    /// Notes the current step (`step`, its index in the episode), its observation and proposed
    /// action.
    pub(crate) fn push(&mut self, step: u64, obs: &[f32], proposed: &Action) {
        if !self.keeps_history() {
            return;
        }
        if self.past.len() > self.delay + self.window {
            self.past.pop_front();
        }
        self.past.push_back((step, obs.to_vec(), proposed.clone()));
    }

    /// The steps a correction given at the last pushed step is credited to, oldest first;
    /// `None` with no delay and no window (the current step, once).
    pub(crate) fn credited(&self) -> Option<Vec<Credited>> {
        self.credited_after(0)
    }

    /// The steps a correction given `ticks` ticks after the last pushed step is credited to
    /// (a late teacher still reacting after the episode ended): centred on now − d, clipped to
    /// the episode's steps; none once now − d is past the last step.
    pub(crate) fn credited_after(&self, ticks: u64) -> Option<Vec<Credited>> {
        if !self.keeps_history() {
            return None;
        }
        let (Some(&(first, ..)), Some(&(last, ..))) = (self.past.front(), self.past.back()) else {
            return Some(Vec::new());
        };
        let centre = (last + ticks).saturating_sub(self.delay as u64).max(first);
        if centre > last {
            return Some(Vec::new());
        }
        let w = self.window as u64;
        let (lo, hi) = (centre.saturating_sub(w).max(first), (centre + w).min(last));
        let credited = self
            .past
            .iter()
            .filter(|(s, ..)| (lo..=hi).contains(s))
            .map(|(s, obs, proposed)| Credited {
                step: *s,
                obs: obs.clone(),
                proposed: proposed.clone(),
                learn_calls: self
                    .kernel
                    .learn_calls(s.abs_diff(centre) as usize, self.window),
            })
            .collect();
        Some(credited)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (step, learn calls) of a correction at the last of `steps` pushed steps.
    fn credit(h: &mut CreditHistory, steps: u64) -> Vec<(u64, usize)> {
        h.clear();
        for t in 0..steps {
            h.push(t, &[t as f32], &Action::Discrete(t as usize));
        }
        let credited = h.credited().unwrap();
        for c in &credited {
            assert_eq!(
                (c.obs[0], &c.proposed),
                (c.step as f32, &Action::Discrete(c.step as usize))
            );
        }
        credited.iter().map(|c| (c.step, c.learn_calls)).collect()
    }

    #[test]
    fn credit_goes_d_steps_back_or_to_the_first_step() {
        let mut h = CreditHistory::new(2, 0, CreditKernel::Uniform);
        for t in 1..=6 {
            assert_eq!(
                credit(&mut h, t),
                vec![(t.saturating_sub(3), 1)],
                "t = {}",
                t - 1
            );
        }
        h.clear();
        assert_eq!(h.credited(), Some(Vec::new()));
        assert!(
            CreditHistory::new(0, 0, CreditKernel::Triangular)
                .credited()
                .is_none()
        );
    }

    #[test]
    fn a_window_is_clipped_to_the_episode_and_the_present() {
        let mut h = CreditHistory::new(3, 2, CreditKernel::Triangular);
        // t = 9: centre 6, steps 4..=8 weighted 1 2 3 2 1.
        assert_eq!(credit(&mut h, 10), [(4, 1), (5, 2), (6, 3), (7, 2), (8, 1)]);
        // t = 4: centre 1, steps 0..=3 (the episode starts at 0).
        assert_eq!(credit(&mut h, 5), [(0, 2), (1, 3), (2, 2), (3, 1)]);
        // t = 1: centre 0 (fewer than d steps), steps 0..=1 (the present is 1).
        assert_eq!(credit(&mut h, 2), [(0, 3), (1, 2)]);
        let mut h = CreditHistory::new(0, 1, CreditKernel::Uniform);
        assert_eq!(credit(&mut h, 5), [(3, 1), (4, 1)]);
    }

    #[test]
    fn after_the_end_credit_stays_in_the_episode() {
        let mut h = CreditHistory::new(3, 1, CreditKernel::Uniform);
        credit(&mut h, 10);
        let after = |k| -> Vec<u64> {
            h.credited_after(k)
                .unwrap()
                .iter()
                .map(|c| c.step)
                .collect()
        };
        // The last step is 9: one tick later the centre is 7, three ticks later it is 9.
        assert_eq!(after(1), [6, 7, 8]);
        assert_eq!(after(3), [8, 9]);
        assert!(after(4).is_empty());
    }

    #[test]
    fn kernels_parse_by_name_and_weigh_as_documented() {
        let k: CreditKernel = serde_json::from_str("\"triangular\"").unwrap();
        assert_eq!(k, CreditKernel::Triangular);
        let e = serde_json::from_str::<CreditKernel>("\"gauss\"").unwrap_err();
        assert!(e.to_string().contains("credit_kernel") && e.to_string().contains("gauss"));
        assert_eq!(CreditKernel::Uniform.learn_calls(3, 3), 1);
        assert_eq!(CreditKernel::Triangular.learn_calls(0, 3), 4);
        assert_eq!(CreditKernel::Triangular.learn_calls(4, 3), 0);
    }
}
