//! The person model of the scripted teachers: any teacher's ideal signal, given the way an
//! imperfect person gives it — sometimes (p(t)), not for small differences (dead zone), now
//! and then wrong (error rate), late (reaction delay), and held (press duration).

mod model;

use std::collections::VecDeque;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

pub use model::{PersonError, PersonModel, Preset};

/// What the person sees at one step, reduced to what their decision needs.
#[derive(Clone, Debug, PartialEq)]
pub enum View {
    /// Desired minus current, per component: `a_expert − a_agent` (action corrector),
    /// `φ(s'_expert) − φ(s'_agent)` (state corrector), `goal − fingertip` (Reacher).
    Difference(Vec<f32>),
    /// A discrete choice: the expert's action and the agent's, of `n` actions.
    Discrete {
        /// The expert's action.
        desired: usize,
        /// The agent's action.
        proposed: usize,
        /// The number of actions.
        n: usize,
    },
}

/// The feedback the person gives at one step.
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    /// h per component, each −1, 0 or +1 (0: inside the dead zone, not corrected).
    Signs(Vec<f32>),
    /// The discrete action the person asks for.
    Discrete(usize),
}

/// A simulated person: a [`PersonModel`] with its own seeded PRNG and its memory of what it
/// was shown (for the delay) and of the signal it is holding (for the press duration).
#[derive(Clone, Debug)]
pub struct Person {
    model: PersonModel,
    rng: Pcg64Mcg,
    /// The last `delay + 1` views of this episode, oldest first (`None`: a tick after the
    /// episode ended, nothing new shown).
    shown: VecDeque<Option<View>>,
    /// The signal being held and how many more steps it is held.
    held: Option<(Signal, usize)>,
}

impl Person {
    /// A person following `model`, its randomness seeded by `seed`.
    pub fn new(model: PersonModel, seed: u64) -> Result<Self, PersonError> {
        model.validate()?;
        Ok(Person {
            shown: VecDeque::with_capacity(model.delay + 1),
            model,
            rng: Pcg64Mcg::seed_from_u64(seed),
            held: None,
        })
    }

    /// The model this person follows.
    pub fn model(&self) -> &PersonModel {
        &self.model
    }

    /// Forgets the previous episode: nothing seen yet, no key held.
    pub fn new_episode(&mut self) {
        self.shown.clear();
        self.held = None;
    }

    /// The person's feedback at global step `t`, having been shown `view` now.
    ///
    /// A held press repeats its signal. Otherwise the decision is about the view shown `delay`
    /// steps ago (none in the first `delay` steps of an episode): with probability p(t) the
    /// person reacts, gives the ideal signal of that view outside the dead zone (none if
    /// nothing is outside it), each component flipped (discrete: another action) with
    /// probability `error_rate`, and holds it for `press_steps` steps.
    pub fn decide(&mut self, t: u64, view: View) -> Option<Signal> {
        self.decide_on(t, Some(view))
    }

    /// The person's feedback at global step `t` in one of the `delay` ticks after the episode
    /// ended: nothing new is shown, but a late person is still reacting to the episode's last
    /// steps (the view of `delay` ticks ago), as [`Person::decide`] does.
    pub fn decide_after_end(&mut self, t: u64) -> Option<Signal> {
        self.decide_on(t, None)
    }

    fn decide_on(&mut self, t: u64, view: Option<View>) -> Option<Signal> {
        if self.shown.len() > self.model.delay {
            self.shown.pop_front();
        }
        self.shown.push_back(view);
        // A tick after the episode's end whose view of `delay` ticks ago is past the end.
        self.shown[0].as_ref()?;
        if let Some((signal, remaining)) = self.held.take() {
            if remaining > 1 {
                self.held = Some((signal.clone(), remaining - 1));
            }
            return Some(signal);
        }
        if self.shown.len() <= self.model.delay {
            return None;
        }
        if !self.rng.random_bool(self.model.feedback_probability(t)) {
            return None;
        }
        let ideal = ideal_signal(self.shown[0].as_ref()?, self.model.dead_zone)?;
        let signal = self.with_errors(ideal);
        if self.model.press_steps > 1 {
            self.held = Some((signal.clone(), self.model.press_steps - 1));
        }
        Some(signal)
    }

    fn with_errors(&mut self, signal: Signal) -> Signal {
        let e = self.model.error_rate;
        match signal {
            Signal::Signs(mut h) => {
                for x in h.iter_mut().filter(|x| **x != 0.0) {
                    if self.rng.random_bool(e) {
                        *x = -*x;
                    }
                }
                Signal::Signs(h)
            }
            Signal::Discrete(desired) => match &self.shown[0] {
                Some(View::Discrete { n, .. }) if *n > 1 && self.rng.random_bool(e) => {
                    let other = self.rng.random_range(0..n - 1);
                    Signal::Discrete(if other >= desired { other + 1 } else { other })
                }
                _ => Signal::Discrete(desired),
            },
        }
    }
}

/// The signal a perfect teacher gives for `view`: signs outside the dead zone, the desired
/// action when it differs from the proposed one; `None` when there is nothing to correct.
fn ideal_signal(view: &View, dead_zone: f32) -> Option<Signal> {
    match view {
        View::Difference(d) => {
            let h: Vec<f32> = d
                .iter()
                .map(|&x| if x.abs() > dead_zone { x.signum() } else { 0.0 })
                .collect();
            h.iter().any(|&x| x != 0.0).then_some(Signal::Signs(h))
        }
        View::Discrete {
            desired, proposed, ..
        } => (desired != proposed).then_some(Signal::Discrete(*desired)),
    }
}

#[cfg(test)]
mod tests;
