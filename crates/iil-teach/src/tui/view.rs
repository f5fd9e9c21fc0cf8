//! The screen: the env in a framed area, then the status lines, the key help and the latest
//! notice.

use ratatui::{
    buffer::Buffer,
    layout::{Constraint, Layout, Rect},
    style::{Color, Modifier, Style},
    text::{Line, Span},
    widgets::{Block, Paragraph, Widget},
};

use super::{app::App, keymap::label, releases::Releases};
use crate::protocol::Clock;

/// Draws the whole client screen into `area`.
pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let [scene_area, status_area] =
        Layout::vertical([Constraint::Fill(1), Constraint::Length(4)]).areas(area);
    let title = match app.observation() {
        Some(o) => format!(
            " {} · {} episode {} · step {} ",
            app.ready().env,
            o.phase.name(),
            o.episode,
            o.step
        ),
        None => format!(" {} · waiting for the first observation ", app.ready().env),
    };
    let block = Block::bordered().title(title);
    let inner = block.inner(scene_area);
    block.render(scene_area, buf);
    if let Some(o) = app.observation() {
        app.scene().render(&o.state, &o.proposed, inner, buf);
    }
    Paragraph::new(status_lines(app)).render(status_area, buf);
}

/// The four lines under the scene: the session, the person's keys, the key help, the notice.
pub fn status_lines(app: &App) -> Vec<Line<'static>> {
    let dim = Style::default().fg(Color::DarkGray);
    let mut session = vec![];
    if app.paused() {
        session.push(Span::styled(
            "PAUSED │ ",
            Style::default()
                .fg(Color::Yellow)
                .add_modifier(Modifier::BOLD),
        ));
    }
    if let Some(o) = app.observation() {
        session.push(Span::raw(format!(
            "{} ep {} step {}: return {:.1}",
            o.phase.name(),
            o.episode,
            o.step,
            app.episode_return()
        )));
    }
    if let Some(e) = app.last_episode() {
        session.push(Span::raw(format!(
            " │ last {} ep {}: return {:.1}, feedback {}/{} ({:.0}%)",
            e.phase.name(),
            e.episode,
            e.episode_return,
            e.feedback_count,
            e.length,
            100.0 * e.feedback_rate
        )));
    }
    if let Some(e) = app.last_evaluation() {
        session.push(Span::raw(format!(
            " │ eval after ep {}: mean {:.1}{}",
            e.after_episode,
            e.mean,
            if e.solved { " solved" } else { "" }
        )));
    }
    if let Some(s) = app.status() {
        session.push(Span::raw(format!(" │ run feedback {}", s.feedback_count)));
    }

    let clock = match app.ready().clock {
        Clock::Lockstep => "lockstep".to_string(),
        Clock::Realtime { hz } => format!("realtime {hz} Hz"),
    };
    let keyed = app.keyed();
    let rate = if keyed.steps == 0 {
        0.0
    } else {
        100.0 * keyed.with_keys as f64 / keyed.steps as f64
    };
    let held: Vec<String> = app.held().iter().map(|k| k.to_string()).collect();
    let releases = match app.releases() {
        Releases::Reported => "releases reported".to_string(),
        Releases::Timeout { repeat_gap } => {
            format!("release {} ms after repeat", repeat_gap.as_millis())
        }
    };
    let person = Line::from(vec![
        Span::raw(format!(
            "{clock}, {} obs/s │ keys on {}/{} steps ({rate:.0}%) │ held: ",
            app.observation_rate(),
            keyed.with_keys,
            keyed.steps
        )),
        Span::styled(
            if held.is_empty() {
                "-".to_string()
            } else {
                held.join(" ")
            },
            Style::default()
                .fg(Color::Green)
                .add_modifier(Modifier::BOLD),
        ),
        Span::styled(format!(" │ {releases}"), dim),
    ]);

    let keys: Vec<String> = app
        .ready()
        .keys
        .iter()
        .map(|&k| format!("{} {k}", label(k)))
        .collect();
    let help = Line::styled(
        format!(
            "{} │ p pause/resume  r reset  c checkpoint  q quit (shuts the session down)",
            keys.join("  ")
        ),
        dim,
    );
    let notice = Line::styled(
        app.notice().unwrap_or("").to_string(),
        Style::default().fg(Color::Yellow),
    );
    vec![Line::from(session), person, help, notice]
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use iil_envs::{Action, Key, Space};

    use super::*;
    use crate::{
        keys::KeyInput,
        protocol::{DaemonMessage, FeedbackSpace, ObsPayload, ObservationMessage, Ready},
        records::{EpisodeSummary, Phase},
        tui::{keymap::Input, releases::TerminalKey},
    };

    fn text(buf: &Buffer) -> String {
        (0..buf.area.height)
            .map(|y| {
                (0..buf.area.width)
                    .map(|x| buf[(x, y)].symbol())
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn the_screen_shows_env_step_keys_and_summaries() {
        let ready = Ready {
            protocol: 1,
            env: "CartPole-v0".into(),
            observation_space: Space::uniform_box(4, -1.0, 1.0),
            action_space: Space::Discrete { n: 2 },
            state_names: ["x", "x_dot", "theta", "theta_dot"]
                .map(String::from)
                .to_vec(),
            feedback: FeedbackSpace::DiscreteAction { n: 2 },
            keys: vec![
                KeyInput::Feedback(Key::Left),
                KeyInput::Feedback(Key::Right),
                KeyInput::Restart,
            ],
            clock: Clock::Realtime { hz: 50.0 },
            late_ticks: 0,
        };
        let mut app = App::new(
            ready,
            Releases::Timeout {
                repeat_gap: Duration::from_millis(120),
            },
            Duration::ZERO,
        );
        let mut buf = Buffer::empty(Rect::new(0, 0, 120, 30));
        render(&app, buf.area, &mut buf);
        assert!(text(&buf).contains("waiting for the first observation"));
        let t = Duration::from_millis;
        app.daemon(
            DaemonMessage::EpisodeEnd(EpisodeSummary {
                run: "r".into(),
                phase: Phase::Train,
                episode: 2,
                episode_return: 41.0,
                length: 41,
                feedback_count: 12,
                feedback_rate: 12.0 / 41.0,
                terminated: true,
                truncated: false,
            }),
            t(0),
        );
        app.daemon(
            DaemonMessage::Observation(ObservationMessage {
                episode: 3,
                step: 17,
                phase: Phase::Train,
                obs: ObsPayload::Vector(vec![0.0; 4]),
                state: vec![0.5, 0.0, 0.1, 0.0],
                proposed: Action::Discrete(1),
                scene: None,
            }),
            t(1),
        );
        let right = Input::Key(KeyInput::Feedback(Key::Right));
        app.input(right, TerminalKey::Down, t(2));
        app.input(right, TerminalKey::Down, t(40));
        let mut buf = Buffer::empty(Rect::new(0, 0, 120, 30));
        render(&app, buf.area, &mut buf);
        let screen = text(&buf);
        for wanted in [
            "CartPole-v0 · train episode 3 · step 17",
            "last train ep 2: return 41.0, feedback 12/41 (29%)",
            "realtime 50 Hz, 1 obs/s",
            "held: right",
            "← left  → right  space restart",
            "q quit (shuts the session down)",
        ] {
            assert!(screen.contains(wanted), "{wanted:?} not in\n{screen}");
        }
        app.input(Input::TogglePause, TerminalKey::Down, t(50));
        let mut buf = Buffer::empty(Rect::new(0, 0, 120, 30));
        render(&app, buf.area, &mut buf);
        let status_line = text(&buf).lines().nth(26).unwrap_or_default().to_string();
        assert!(
            status_line.starts_with("PAUSED │ train ep 3 step 17"),
            "{status_line}"
        );
        // The pole is drawn: braille cells in the scene area.
        let braille = screen
            .chars()
            .filter(|c| ('\u{2801}'..='\u{28ff}').contains(c))
            .count();
        assert!(braille > 20, "{braille}\n{screen}");
    }
}
