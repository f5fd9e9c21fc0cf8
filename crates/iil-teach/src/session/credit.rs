//! Late-feedback credit (`algorithms.md`, "Late feedback"): a correction that arrives at step t
//! is about step t − d, so it is learned there; the executed label still acts now.

use std::collections::VecDeque;

use iil_core::Action;

/// The last `delay + 1` (observation, proposed action) pairs of the episode.
pub(super) struct CreditHistory {
    delay: usize,
    past: VecDeque<(Vec<f32>, Action)>,
}

impl CreditHistory {
    /// Credit `delay` steps back (0: the thesis' behaviour, nothing kept).
    pub(super) fn new(delay: usize) -> Self {
        CreditHistory {
            delay,
            past: VecDeque::with_capacity(delay + 1),
        }
    }

    /// A new episode: no history.
    pub(super) fn clear(&mut self) {
        self.past.clear();
    }

    /// Notes the current step's observation and proposed action.
    pub(super) fn push(&mut self, obs: &[f32], proposed: &Action) {
        if self.delay == 0 {
            return;
        }
        if self.past.len() > self.delay {
            self.past.pop_front();
        }
        self.past.push_back((obs.to_vec(), proposed.clone()));
    }

    /// The step feedback given now is credited to: t − d, or the episode's first step when
    /// fewer than d steps were taken; `None` with no delay (the current step).
    pub(super) fn credited(&self) -> Option<(&[f32], &Action)> {
        self.past.front().map(|(o, a)| (o.as_slice(), a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn credit_goes_d_steps_back() {
        let mut h = CreditHistory::new(2);
        for t in 0..5 {
            h.push(&[t as f32], &Action::Discrete(t));
            let want = t.saturating_sub(2);
            assert_eq!(h.credited().unwrap().1, &Action::Discrete(want), "t = {t}");
        }
        h.clear();
        assert!(h.credited().is_none());
        let mut none = CreditHistory::new(0);
        none.push(&[1.0], &Action::Discrete(0));
        assert!(none.credited().is_none());
    }
}
