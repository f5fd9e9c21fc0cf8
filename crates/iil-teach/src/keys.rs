//! A person's keys: press and release events turned into the held [`Keys`] of each control tick.
//!
//! The rule (`docs/teachers.md`, "A person at the keyboard"): a key is active from its press to its
//! release. The feedback of a control tick is the set of keys that were held at any moment of the
//! tick, or pressed and released within it. A short press therefore counts for exactly one tick, a
//! long press for every tick it is held, and two arrows held at once combine.

use std::{collections::VecDeque, fmt, str::FromStr, time::Duration};

use iil_envs::{Key, Keys};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A key as a client names it: one of the env's feedback [`Key`]s, or `restart` (space: end the
/// episode), which is a command to the daemon rather than feedback.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum KeyInput {
    /// A feedback key of the env.
    Feedback(Key),
    /// End the episode (space).
    Restart,
}

impl KeyInput {
    /// The protocol name of every key, in a stable order.
    pub fn names() -> impl Iterator<Item = String> {
        Key::ALL
            .into_iter()
            .map(|k| KeyInput::Feedback(k).to_string())
            .chain(std::iter::once("restart".to_string()))
    }
}

impl fmt::Display for KeyInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KeyInput::Restart => f.write_str("restart"),
            KeyInput::Feedback(key) => match serde_json::to_value(key) {
                Ok(serde_json::Value::String(name)) => f.write_str(&name),
                _ => write!(f, "{key:?}"),
            },
        }
    }
}

impl FromStr for KeyInput {
    type Err = String;

    fn from_str(name: &str) -> Result<Self, String> {
        if name == "restart" {
            return Ok(KeyInput::Restart);
        }
        serde_json::from_value(serde_json::Value::String(name.to_string()))
            .map(KeyInput::Feedback)
            .map_err(|_| {
                let known: Vec<String> = KeyInput::names().collect();
                format!("unknown key {name:?}; known keys: {}", known.join(", "))
            })
    }
}

impl Serialize for KeyInput {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for KeyInput {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

/// Whether a key went down or up.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KeyEvent {
    /// The key went down.
    Press,
    /// The key went up.
    Release,
}

/// Turns timestamped press/release events into the [`Keys`] of each control tick.
///
/// Times are durations since the start of the session. A tick covers the time after the previous
/// tick's end up to and including its own end; events stamped later than a tick's end wait for
/// the tick they fall in, and an event stamped before the previous tick's end (a late arrival)
/// counts in the next tick. A release of a key that is not held changes nothing, and a repeated
/// press of a held key (terminal key repeat) is the same as one press.
#[derive(Clone, Debug, Default)]
pub struct KeyTracker {
    held: Keys,
    pending: VecDeque<(Duration, Key, KeyEvent)>,
}

impl KeyTracker {
    /// A tracker with no key held.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records a key event at `time`. Events are expected in time order; one stamped before an
    /// earlier event is applied after it.
    pub fn event(&mut self, time: Duration, key: Key, event: KeyEvent) {
        let time = self
            .pending
            .back()
            .map_or(time, |&(last, _, _)| time.max(last));
        self.pending.push_back((time, key, event));
    }

    /// The keys of the tick that ends at `end`: those held at its start, plus every key pressed
    /// during it (even if released again before `end`).
    pub fn tick(&mut self, end: Duration) -> Keys {
        let mut active = self.held;
        while let Some(&(time, key, event)) = self.pending.front() {
            if time > end {
                break;
            }
            self.pending.pop_front();
            match event {
                KeyEvent::Press => {
                    self.held = self.held.with(key);
                    active = active.with(key);
                }
                KeyEvent::Release => self.held = self.held.without(key),
            }
        }
        active
    }

    /// The keys held now (after the last tick), for a client's display.
    pub fn held(&self) -> Keys {
        self.held
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    /// Ticks every 20 ms (50 Hz) from 20 ms to `20 * n` ms.
    fn ticks(tracker: &mut KeyTracker, n: u64) -> Vec<Keys> {
        (1..=n).map(|i| tracker.tick(ms(20 * i))).collect()
    }

    #[test]
    fn short_press_counts_for_exactly_one_tick() {
        let mut t = KeyTracker::new();
        t.event(ms(23), Key::Left, KeyEvent::Press);
        t.event(ms(27), Key::Left, KeyEvent::Release);
        let keys = ticks(&mut t, 4);
        let left = Keys::new(&[Key::Left]);
        assert_eq!(
            keys,
            vec![Keys::default(), left, Keys::default(), Keys::default()]
        );
    }

    #[test]
    fn long_press_counts_for_every_tick_it_is_held() {
        let mut t = KeyTracker::new();
        t.event(ms(30), Key::Right, KeyEvent::Press);
        t.event(ms(95), Key::Right, KeyEvent::Release);
        let keys = ticks(&mut t, 6);
        let r = Keys::new(&[Key::Right]);
        // Ticks (20,40], (40,60], (60,80], (80,100] see the key; (0,20] and (100,120] do not.
        assert_eq!(keys, vec![Keys::default(), r, r, r, r, Keys::default()]);
    }

    #[test]
    fn two_arrows_combine_and_part() {
        let mut t = KeyTracker::new();
        t.event(ms(5), Key::Left, KeyEvent::Press);
        t.event(ms(25), Key::Up, KeyEvent::Press);
        t.event(ms(45), Key::Left, KeyEvent::Release);
        t.event(ms(65), Key::Up, KeyEvent::Release);
        let keys = ticks(&mut t, 4);
        assert_eq!(keys[0], Keys::new(&[Key::Left]));
        assert_eq!(keys[1], Keys::new(&[Key::Left, Key::Up]));
        assert_eq!(keys[2], Keys::new(&[Key::Left, Key::Up]));
        assert_eq!(keys[3], Keys::new(&[Key::Up]));
        assert!(t.held().is_empty());
    }

    #[test]
    fn release_without_press_changes_nothing() {
        let mut t = KeyTracker::new();
        t.event(ms(5), Key::Down, KeyEvent::Release);
        t.event(ms(30), Key::Left, KeyEvent::Press);
        t.event(ms(35), Key::Down, KeyEvent::Release);
        let keys = ticks(&mut t, 3);
        let l = Keys::new(&[Key::Left]);
        assert_eq!(keys, vec![Keys::default(), l, l]);
    }

    #[test]
    fn repeated_presses_in_a_tick_count_once_and_key_repeat_holds() {
        let mut t = KeyTracker::new();
        for i in 0..4 {
            t.event(ms(21 + 4 * i), Key::Hold, KeyEvent::Press);
            t.event(ms(23 + 4 * i), Key::Hold, KeyEvent::Release);
        }
        // Terminal key repeat: presses without releases, then one release.
        t.event(ms(61), Key::Up, KeyEvent::Press);
        t.event(ms(70), Key::Up, KeyEvent::Press);
        t.event(ms(90), Key::Up, KeyEvent::Press);
        t.event(ms(105), Key::Up, KeyEvent::Release);
        let keys = ticks(&mut t, 7);
        let hold = Keys::new(&[Key::Hold]);
        let up = Keys::new(&[Key::Up]);
        assert_eq!(
            keys,
            vec![
                Keys::default(),
                hold,
                Keys::default(),
                up,
                up,
                up,
                Keys::default()
            ]
        );
    }

    #[test]
    fn events_after_a_tick_wait_and_late_events_count_next() {
        let mut t = KeyTracker::new();
        assert!(t.tick(ms(20)).is_empty());
        // Stamped inside the first tick but arrived after it: counts in the second.
        t.event(ms(10), Key::Left, KeyEvent::Press);
        t.event(ms(12), Key::Left, KeyEvent::Release);
        // Stamped in the third tick.
        t.event(ms(55), Key::Right, KeyEvent::Press);
        t.event(ms(56), Key::Right, KeyEvent::Release);
        assert_eq!(t.tick(ms(40)), Keys::new(&[Key::Left]));
        assert_eq!(t.tick(ms(60)), Keys::new(&[Key::Right]));
        assert!(t.tick(ms(80)).is_empty());
    }

    #[test]
    fn key_names_round_trip() {
        for name in KeyInput::names() {
            let key: KeyInput = name.parse().unwrap();
            assert_eq!(key.to_string(), name);
            let json = serde_json::to_string(&key).unwrap();
            assert_eq!(serde_json::from_str::<KeyInput>(&json).unwrap(), key);
        }
        assert_eq!("fine_left".parse(), Ok(KeyInput::Feedback(Key::FineLeft)));
        let e = "jump".parse::<KeyInput>().unwrap_err();
        assert!(e.contains("jump") && e.contains("restart"), "{e}");
    }
}
