//! Feedback mappings: what the teacher's keys mean in each env, in action space (D-COACH,
//! HG-DAgger) and in state space (TIPS). The envs say what a key means; the learning side
//! (iil-core) turns that meaning into a label.

use serde::{Deserialize, Serialize};

/// A key a teacher can press (`docs/teachers.md`, "A person at the keyboard"). `Fine*` are the
/// thesis' two-level feedback, `Hold` its Z (stop / stay here), `Nothing` its X (an explicit "do
/// nothing" label).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Key {
    Left,
    Right,
    Up,
    Down,
    FineLeft,
    FineRight,
    FineUp,
    FineDown,
    Forward,
    Back,
    Hold,
    Nothing,
}

impl Key {
    pub const ALL: [Key; 12] = [
        Key::Left,
        Key::Right,
        Key::Up,
        Key::Down,
        Key::FineLeft,
        Key::FineRight,
        Key::FineUp,
        Key::FineDown,
        Key::Forward,
        Key::Back,
        Key::Hold,
        Key::Nothing,
    ];

    fn bit(self) -> u16 {
        1 << (self as u16)
    }

    /// The coarse key of a fine key (`FineLeft` → `Left`), and whether it was fine.
    pub fn coarse(self) -> (Key, bool) {
        match self {
            Key::FineLeft => (Key::Left, true),
            Key::FineRight => (Key::Right, true),
            Key::FineUp => (Key::Up, true),
            Key::FineDown => (Key::Down, true),
            k => (k, false),
        }
    }
}

/// The keys held during one control tick (two arrows at once combine).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct Keys(u16);

impl Keys {
    pub fn new(keys: &[Key]) -> Self {
        keys.iter().fold(Keys::default(), |s, &k| s.with(k))
    }
    pub fn with(self, key: Key) -> Self {
        Keys(self.0 | key.bit())
    }
    pub fn without(self, key: Key) -> Self {
        Keys(self.0 & !key.bit())
    }
    pub fn contains(self, key: Key) -> bool {
        self.0 & key.bit() != 0
    }
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    pub fn iter(self) -> impl Iterator<Item = Key> {
        Key::ALL.into_iter().filter(move |&k| self.contains(k))
    }

    /// The signed strength of an axis given its negative and positive keys: ±1 for a coarse
    /// key, ±`fine` for a fine one, 0 when neither or both directions are held.
    pub fn axis(self, negative: Key, positive: Key, fine: f32) -> f32 {
        let strength = |key: Key| {
            self.iter()
                .map(Key::coarse)
                .filter(|&(k, _)| k == key)
                .map(|(_, is_fine)| if is_fine { fine } else { 1.0 })
                .fold(0.0f32, f32::max)
        };
        strength(positive) - strength(negative)
    }
}

/// What held keys mean in action space.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ActionCorrection {
    /// Per action dimension: `None` keeps the agent's value, `Some(0)` sets it to 0
    /// (Reacher's joint-based keyboard mapping), `Some(h)` moves it by `e·h` (±1 coarse,
    /// ±fine for fine keys); the label is clipped into the box.
    Shift { h: Vec<Option<f32>> },
    /// The label is this discrete action (one-hot).
    Discrete { action: usize },
    /// The label is the zero action (the thesis' hold / stop key).
    Stop,
}

impl ActionCorrection {
    /// The shift by the key axes `h`, leaving the dimensions without a key alone (`None`: no
    /// key held).
    pub fn moving(h: &[f32]) -> Option<Self> {
        let h = h.iter().map(|&x| (x != 0.0).then_some(x));
        Self::shift_if_any(h.collect())
    }

    /// The shift by the key axes `h`, setting the dimensions without a key to 0 (a joint-based
    /// mapping: the other joints stop; `None`: no key held).
    pub fn joints(h: &[f32]) -> Option<Self> {
        Self::shift_if_any(h.iter().map(|&x| Some(x)).collect())
    }

    fn shift_if_any(h: Vec<Option<f32>>) -> Option<Self> {
        h.iter()
            .any(|x| x.is_some_and(|x| x != 0.0))
            .then_some(ActionCorrection::Shift { h })
    }
}

/// What held keys mean in state space: per feature of φ, the desired change in units of the
/// error constant e (`None`: that feature is not corrected and stays out of TIPS' cost;
/// `Some(0.0)`: "stay here").
pub type FeatureCorrection = Vec<Option<f32>>;

/// An env's feedback mappings (`docs/envs.md`, "Feedback mappings").
pub trait FeedbackMap: Send + Sync {
    /// The keys this env gives a meaning to, for key maps shown to clients.
    fn keys(&self) -> &[Key];

    /// The action-space meaning of `keys` (`None`: no correction). `fine` is the ratio of the
    /// fine to the coarse constant (default 1/4).
    fn action_correction(&self, keys: Keys, fine: f32) -> Option<ActionCorrection>;

    /// Names of the features of φ, the state-space feedback coordinates.
    fn feature_names(&self) -> &[&'static str];

    /// φ(obs): the features TIPS' teacher corrects, computed from an observation vector (also
    /// from a predicted one). `out.len() == feature_names().len()`.
    fn features(&self, obs: &[f32], out: &mut [f32]);

    /// The observation components [`features`](Self::features) reads (`None`: it may read any
    /// component). A forward model then needs to predict only these.
    fn feature_inputs(&self) -> Option<&[usize]> {
        None
    }

    /// The state-space meaning of `keys` (`None`: no correction).
    fn feature_correction(&self, keys: Keys, fine: f32) -> Option<FeatureCorrection>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_combines_coarse_fine_and_opposites() {
        let k = Keys::new(&[Key::Left]);
        assert_eq!(k.axis(Key::Left, Key::Right, 0.25), -1.0);
        let k = Keys::new(&[Key::FineRight]);
        assert_eq!(k.axis(Key::Left, Key::Right, 0.25), 0.25);
        let k = Keys::new(&[Key::Left, Key::Right]);
        assert_eq!(k.axis(Key::Left, Key::Right, 0.25), 0.0);
        let k = Keys::new(&[Key::Up, Key::Right]);
        assert_eq!(k.axis(Key::Down, Key::Up, 0.25), 1.0);
        assert!(Keys::default().is_empty());
        assert_eq!(
            Keys::new(&[Key::Hold]).iter().collect::<Vec<_>>(),
            vec![Key::Hold]
        );
    }
}
