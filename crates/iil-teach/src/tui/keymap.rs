//! The terminal's keys: which one is which protocol key or session command.
//!
//! | terminal key | meaning |
//! |---|---|
//! | ← → ↑ ↓ | `left`, `right`, `up`, `down` |
//! | Shift+← → ↑ ↓, or `a` `d` `w` `s` | `fine_left`, `fine_right`, `fine_up`, `fine_down` |
//! | `f` / `b` (or PageUp / PageDown) | `forward` / `back` (3-D envs) |
//! | `z` | `hold` (stop / stay here) |
//! | `x` | `nothing` (an explicit "do nothing") |
//! | space | `restart` (end the episode) |
//! | Enter | start the training episode the daemon waits with |
//! | `v` | watch the evaluation and test episodes, or stop watching them |
//! | `p` | pause / resume the session |
//! | `r` | reset: end the episode now |
//! | `c` | checkpoint: attach the current weights to the log |
//! | `q`, Ctrl-C | quit: shut the session down (the daemon finishes the step, writes the summary, closes its log) |
//!
//! The daemon teaches one session with one teacher, and a teacher that disconnects ends it; so
//! quitting says so explicitly with `shutdown` rather than just closing the socket.

use iil_envs::Key;
use ratatui::crossterm::event::{KeyCode, KeyModifiers};

use crate::keys::KeyInput;

/// What a terminal key asks for.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Input {
    /// A protocol key (feedback or `restart`).
    Key(KeyInput),
    /// Start the training episode the daemon waits with (`resume`).
    Start,
    /// Watch the evaluation and test episodes, or stop watching them (`watch`).
    ToggleWatch,
    /// Pause the session, or resume it when paused.
    TogglePause,
    /// End the episode now (`reset`).
    Reset,
    /// Attach the current weights to the log (`checkpoint`).
    Checkpoint,
    /// Shut the session down (`shutdown`) and quit.
    Quit,
}

/// The meaning of a terminal key, if it has one.
pub fn input(code: KeyCode, modifiers: KeyModifiers) -> Option<Input> {
    let shift = modifiers.contains(KeyModifiers::SHIFT);
    let feedback = |key| Some(Input::Key(KeyInput::Feedback(key)));
    match code {
        KeyCode::Char('c') if modifiers.contains(KeyModifiers::CONTROL) => Some(Input::Quit),
        KeyCode::Left if shift => feedback(Key::FineLeft),
        KeyCode::Right if shift => feedback(Key::FineRight),
        KeyCode::Up if shift => feedback(Key::FineUp),
        KeyCode::Down if shift => feedback(Key::FineDown),
        KeyCode::Left => feedback(Key::Left),
        KeyCode::Right => feedback(Key::Right),
        KeyCode::Up => feedback(Key::Up),
        KeyCode::Down => feedback(Key::Down),
        KeyCode::PageUp => feedback(Key::Forward),
        KeyCode::PageDown => feedback(Key::Back),
        KeyCode::Enter => Some(Input::Start),
        KeyCode::Char(c) => char_input(c),
        _ => None,
    }
}

fn char_input(c: char) -> Option<Input> {
    let feedback = |key| Some(Input::Key(KeyInput::Feedback(key)));
    match c {
        'q' | 'Q' => Some(Input::Quit),
        'a' => feedback(Key::FineLeft),
        'd' => feedback(Key::FineRight),
        'w' => feedback(Key::FineUp),
        's' => feedback(Key::FineDown),
        'f' => feedback(Key::Forward),
        'b' => feedback(Key::Back),
        'z' => feedback(Key::Hold),
        'x' => feedback(Key::Nothing),
        ' ' => Some(Input::Key(KeyInput::Restart)),
        'v' => Some(Input::ToggleWatch),
        'p' => Some(Input::TogglePause),
        'r' => Some(Input::Reset),
        'c' => Some(Input::Checkpoint),
        _ => None,
    }
}

/// The terminal key of a protocol key, for the help line.
pub fn label(key: KeyInput) -> &'static str {
    match key {
        KeyInput::Restart => "space",
        KeyInput::Feedback(key) => match key {
            Key::Left => "←",
            Key::Right => "→",
            Key::Up => "↑",
            Key::Down => "↓",
            Key::FineLeft => "a",
            Key::FineRight => "d",
            Key::FineUp => "w",
            Key::FineDown => "s",
            Key::Forward => "f",
            Key::Back => "b",
            Key::Hold => "z",
            Key::Nothing => "x",
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_protocol_key_has_a_terminal_key_and_its_label_names_it() {
        let none = KeyModifiers::NONE;
        for name in KeyInput::names() {
            let key: KeyInput = name.parse().unwrap();
            let code = match label(key) {
                "←" => KeyCode::Left,
                "→" => KeyCode::Right,
                "↑" => KeyCode::Up,
                "↓" => KeyCode::Down,
                "space" => KeyCode::Char(' '),
                l => KeyCode::Char(l.chars().next().unwrap()),
            };
            assert_eq!(input(code, none), Some(Input::Key(key)), "{name}");
        }
    }

    #[test]
    fn shift_arrows_are_fine_and_commands_are_not_keys() {
        let shift = KeyModifiers::SHIFT;
        let fine = |k| Some(Input::Key(KeyInput::Feedback(k)));
        assert_eq!(input(KeyCode::Left, shift), fine(Key::FineLeft));
        assert_eq!(input(KeyCode::Up, shift), fine(Key::FineUp));
        assert_eq!(
            input(KeyCode::PageDown, KeyModifiers::NONE),
            fine(Key::Back)
        );
        let none = KeyModifiers::NONE;
        assert_eq!(input(KeyCode::Char('q'), none), Some(Input::Quit));
        assert_eq!(input(KeyCode::Char('Q'), shift), Some(Input::Quit));
        assert_eq!(
            input(KeyCode::Char('c'), KeyModifiers::CONTROL),
            Some(Input::Quit)
        );
        assert_eq!(input(KeyCode::Char('c'), none), Some(Input::Checkpoint));
        assert_eq!(input(KeyCode::Char('p'), none), Some(Input::TogglePause));
        assert_eq!(input(KeyCode::Char('r'), none), Some(Input::Reset));
        assert_eq!(input(KeyCode::Char('v'), none), Some(Input::ToggleWatch));
        assert_eq!(input(KeyCode::Enter, none), Some(Input::Start));
        assert_eq!(input(KeyCode::Char('k'), none), None);
    }
}
