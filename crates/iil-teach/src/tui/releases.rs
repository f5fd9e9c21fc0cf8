//! Press and release events from a terminal's keys.
//!
//! Most terminals report only that a key was typed: one event when it goes down and, while it
//! is held, the terminal's key repeat (an event every 30–90 ms after an initial delay of
//! 250–660 ms). They never report the release. [`Releases::Timeout`] turns that stream into the
//! protocol's press/release pairs:
//!
//! - an event of a key that is not held is a **tap**: `press` and `release` at once, so the
//!   daemon counts it for exactly one tick (`docs/teachers.md`, "A person at the keyboard": the
//!   short press);
//! - an event that follows the previous event of the same key within `repeat_gap` is key
//!   repeat: the key is **held** from then on (one `press`);
//! - a held key whose events stop for longer than `repeat_gap` is **released**.
//!
//! A long press is therefore one tick of feedback at the moment the key goes down, a pause of
//! the terminal's repeat delay, then feedback on every tick until `repeat_gap` after the key
//! went up. Terminals that speak the kitty keyboard protocol (kitty, foot, WezTerm, Ghostty,
//! recent Alacritty) report real releases; with them [`Releases::Reported`] passes the events
//! through.

use std::time::Duration;

use crate::keys::{KeyEvent, KeyInput};

/// The default `repeat_gap`: longer than the repeat interval of common terminal settings (X11
/// 25 Hz = 40 ms, macOS' default ≈ 83 ms), short enough that a release lags by at most 6 ticks
/// at 50 Hz.
pub const DEFAULT_REPEAT_GAP: Duration = Duration::from_millis(120);

/// How the client learns that a key went up.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Releases {
    /// The terminal reports presses, repeats and releases (kitty keyboard protocol).
    Reported,
    /// The terminal reports only typed keys; a key held by key repeat is released when its
    /// events stop for longer than `repeat_gap`.
    Timeout {
        /// The longest interval between two events of a key that still counts as key repeat.
        repeat_gap: Duration,
    },
}

/// What a terminal said about a key.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum TerminalKey {
    /// The key was typed (or went down).
    Down,
    /// Key repeat of a held key (kitty keyboard protocol only).
    Repeat,
    /// The key went up (kitty keyboard protocol only).
    Up,
}

#[derive(Copy, Clone, Debug, PartialEq)]
struct KeyState {
    key: KeyInput,
    /// The time of the key's latest terminal event.
    last: Duration,
    held: bool,
}

/// The keys of one client: terminal events in, protocol `key` events out. Times are durations
/// since the client started.
#[derive(Clone, Debug)]
pub struct Keyboard {
    releases: Releases,
    keys: Vec<KeyState>,
}

impl Keyboard {
    /// A keyboard with no key down.
    pub fn new(releases: Releases) -> Self {
        Keyboard {
            releases,
            keys: Vec::new(),
        }
    }

    /// How this keyboard learns of releases.
    pub fn releases(&self) -> Releases {
        self.releases
    }

    /// The protocol events for a terminal event of `key` at `now`.
    pub fn terminal(
        &mut self,
        key: KeyInput,
        what: TerminalKey,
        now: Duration,
    ) -> Vec<(KeyInput, KeyEvent)> {
        let index = match self.keys.iter().position(|s| s.key == key) {
            Some(i) => i,
            None => {
                self.keys.push(KeyState {
                    key,
                    last: Duration::MAX,
                    held: false,
                });
                self.keys.len() - 1
            }
        };
        let state = &mut self.keys[index];
        let previous = std::mem::replace(&mut state.last, now);
        match (self.releases, what) {
            (_, TerminalKey::Up) => {
                let was_held = std::mem::replace(&mut state.held, false);
                if was_held {
                    vec![(key, KeyEvent::Release)]
                } else {
                    vec![]
                }
            }
            (_, _) if state.held => vec![],
            (Releases::Reported, _) => {
                state.held = true;
                vec![(key, KeyEvent::Press)]
            }
            (Releases::Timeout { repeat_gap }, _) => {
                let repeat =
                    previous != Duration::MAX && now.saturating_sub(previous) <= repeat_gap;
                if repeat {
                    state.held = true;
                    vec![(key, KeyEvent::Press)]
                } else {
                    vec![(key, KeyEvent::Press), (key, KeyEvent::Release)]
                }
            }
        }
    }

    /// The releases due at `now`: held keys whose repeat stopped (timeout mode only).
    pub fn tick(&mut self, now: Duration) -> Vec<(KeyInput, KeyEvent)> {
        let Releases::Timeout { repeat_gap } = self.releases else {
            return vec![];
        };
        let mut out = Vec::new();
        for state in &mut self.keys {
            if state.held && now.saturating_sub(state.last) > repeat_gap {
                state.held = false;
                out.push((state.key, KeyEvent::Release));
            }
        }
        out
    }

    /// Releases every held key (before the client disconnects).
    pub fn release_all(&mut self) -> Vec<(KeyInput, KeyEvent)> {
        let mut out = Vec::new();
        for state in &mut self.keys {
            if std::mem::replace(&mut state.held, false) {
                out.push((state.key, KeyEvent::Release));
            }
        }
        out
    }

    /// The keys held now, in the order they went down.
    pub fn held(&self) -> Vec<KeyInput> {
        self.keys.iter().filter(|s| s.held).map(|s| s.key).collect()
    }

    /// The earliest time [`tick`](Self::tick) has a release to give, if a key is held.
    pub fn next_deadline(&self) -> Option<Duration> {
        let Releases::Timeout { repeat_gap } = self.releases else {
            return None;
        };
        self.keys
            .iter()
            .filter(|s| s.held)
            .map(|s| s.last + repeat_gap)
            .min()
    }
}

#[cfg(test)]
mod tests {
    use iil_envs::Key;

    use super::*;
    use crate::keys::KeyTracker;

    const LEFT: KeyInput = KeyInput::Feedback(Key::Left);
    const UP: KeyInput = KeyInput::Feedback(Key::Up);

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    fn timeout() -> Keyboard {
        Keyboard::new(Releases::Timeout {
            repeat_gap: DEFAULT_REPEAT_GAP,
        })
    }

    /// Runs terminal events (time, key, what) and ticks every `step` ms through a keyboard and
    /// the daemon's [`KeyTracker`]; returns the keys of each 20 ms tick.
    fn daemon_ticks(
        keyboard: &mut Keyboard,
        events: &[(u64, KeyInput, TerminalKey)],
        ticks: u64,
    ) -> Vec<usize> {
        let mut tracker = KeyTracker::new();
        let mut events = events.iter().peekable();
        let mut counts = Vec::new();
        for t in 1..=ticks * 20 {
            let now = ms(t);
            while let Some(&&(at, key, what)) = events.peek() {
                if at > t {
                    break;
                }
                events.next();
                for (k, e) in keyboard.terminal(key, what, now) {
                    if let KeyInput::Feedback(k) = k {
                        tracker.event(now, k, e);
                    }
                }
            }
            for (k, e) in keyboard.tick(now) {
                if let KeyInput::Feedback(k) = k {
                    tracker.event(now, k, e);
                }
            }
            if t % 20 == 0 {
                counts.push(tracker.tick(now).iter().count());
            }
        }
        counts
    }

    #[test]
    fn a_typed_key_is_a_tap_counted_for_exactly_one_tick() {
        let mut k = timeout();
        assert_eq!(
            k.terminal(LEFT, TerminalKey::Down, ms(5)),
            vec![(LEFT, KeyEvent::Press), (LEFT, KeyEvent::Release)]
        );
        assert!(k.held().is_empty());
        assert_eq!(k.next_deadline(), None);
        let counts = daemon_ticks(&mut timeout(), &[(25, LEFT, TerminalKey::Down)], 5);
        assert_eq!(counts, vec![0, 1, 0, 0, 0]);
    }

    #[test]
    fn key_repeat_holds_the_key_until_the_repeat_stops() {
        // Down at 10 ms, the terminal's repeat from 510 ms every 40 ms up to 990 ms.
        let mut events = vec![(10, LEFT, TerminalKey::Down)];
        events.extend((0..=12).map(|i| (510 + 40 * i, LEFT, TerminalKey::Down)));
        let counts = daemon_ticks(&mut timeout(), &events, 60);
        // Tick 1 (0, 20]: the tap. Tick 26 (500, 520]: a tap again (the first repeat).
        assert_eq!(counts[0], 1);
        assert!(counts[1..25].iter().all(|&c| c == 0), "{counts:?}");
        assert_eq!(counts[25..27], [1, 0]);
        // Held from the second repeat (550 ms) until 120 ms after the last (990 ms).
        assert!(counts[27..=55].iter().all(|&c| c == 1), "{counts:?}");
        assert!(counts[56..].iter().all(|&c| c == 0), "{counts:?}");
    }

    #[test]
    fn the_release_comes_after_the_repeat_gap() {
        let mut k = timeout();
        k.terminal(UP, TerminalKey::Down, ms(0));
        assert_eq!(
            k.terminal(UP, TerminalKey::Down, ms(40)),
            vec![(UP, KeyEvent::Press)]
        );
        assert_eq!(k.terminal(UP, TerminalKey::Down, ms(80)), vec![]);
        assert_eq!(k.held(), vec![UP]);
        assert_eq!(k.next_deadline(), Some(ms(200)));
        assert_eq!(k.tick(ms(200)), vec![]);
        assert_eq!(k.tick(ms(201)), vec![(UP, KeyEvent::Release)]);
        assert_eq!(k.tick(ms(400)), vec![]);
        // After the release, a slow next event is a tap again.
        assert_eq!(k.terminal(UP, TerminalKey::Down, ms(500)).len(), 2);
    }

    #[test]
    fn two_slow_taps_stay_taps_and_two_keys_are_independent() {
        let mut k = timeout();
        assert_eq!(k.terminal(LEFT, TerminalKey::Down, ms(0)).len(), 2);
        assert_eq!(k.terminal(UP, TerminalKey::Down, ms(10)).len(), 2);
        assert_eq!(k.terminal(LEFT, TerminalKey::Down, ms(300)).len(), 2);
        assert_eq!(k.terminal(UP, TerminalKey::Down, ms(340)).len(), 2);
        assert!(k.held().is_empty());
    }

    #[test]
    fn reported_releases_pass_through() {
        let mut k = Keyboard::new(Releases::Reported);
        assert_eq!(
            k.terminal(LEFT, TerminalKey::Down, ms(0)),
            vec![(LEFT, KeyEvent::Press)]
        );
        assert_eq!(k.terminal(LEFT, TerminalKey::Repeat, ms(500)), vec![]);
        assert_eq!(k.tick(ms(5000)), vec![]);
        assert_eq!(k.held(), vec![LEFT]);
        assert_eq!(
            k.terminal(LEFT, TerminalKey::Up, ms(5001)),
            vec![(LEFT, KeyEvent::Release)]
        );
        assert_eq!(k.terminal(LEFT, TerminalKey::Up, ms(5002)), vec![]);
        let counts = daemon_ticks(
            &mut Keyboard::new(Releases::Reported),
            &[(30, LEFT, TerminalKey::Down), (95, LEFT, TerminalKey::Up)],
            6,
        );
        assert_eq!(counts, vec![0, 1, 1, 1, 1, 0]);
    }

    #[test]
    fn release_all_lets_every_held_key_go() {
        let mut k = timeout();
        for t in [0, 30, 60] {
            k.terminal(LEFT, TerminalKey::Down, ms(t));
            k.terminal(UP, TerminalKey::Down, ms(t + 1));
        }
        assert_eq!(k.held(), vec![LEFT, UP]);
        assert_eq!(
            k.release_all(),
            vec![(LEFT, KeyEvent::Release), (UP, KeyEvent::Release)]
        );
        assert!(k.held().is_empty() && k.release_all().is_empty());
    }
}
