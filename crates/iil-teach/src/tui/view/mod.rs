//! The screen: the env in a framed area — its scene with the state's numbers beside it, or
//! the state's numbers alone for an observation without a scene, or at the end the session's
//! summary — then the status lines, the key help and the latest notice, each wrapped to the
//! screen's width.

use iil_envs::Action;
use ratatui::{
    buffer::Buffer,
    layout::{Constraint, Layout, Rect},
    style::{Color, Modifier, Style},
    text::{Line, Span},
    widgets::{Block, Paragraph, Widget},
};

use super::{
    app::App,
    keymap::label,
    releases::Releases,
    scene::{self, Arrows, state_list},
};
use crate::protocol::{Clock, FinishedMessage, ObservationMessage};

/// The agent's proposed action (the page's blue).
pub const PROPOSED: Color = Color::Rgb(30, 90, 220);
/// A correction just executed (the page's orange).
pub const CORRECTION: Color = Color::Rgb(240, 120, 0);
/// The session's commands, after the env's keys in the help.
const COMMANDS: [&str; 6] = [
    "Enter start",
    "v watch eval/test",
    "p pause",
    "r reset",
    "c checkpoint",
    "q quit (ends the session)",
];

/// Draws the whole client screen into `area`.
pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let status = status_lines(app, area.width);
    let height = u16::try_from(status.len()).unwrap_or(u16::MAX);
    let [top, bottom] =
        Layout::vertical([Constraint::Fill(1), Constraint::Length(height)]).areas(area);
    let env = &app.ready().env;
    let title = match (app.finished(), app.observation()) {
        (Some(_), _) => format!(" {env} · the session is over "),
        (None, Some(o)) => format!(
            " {env} · {} episode {} · step {} ",
            o.phase.name(),
            o.episode,
            o.step
        ),
        (None, None) => format!(" {env} · waiting for the first observation "),
    };
    let block = Block::bordered().title(title);
    let inner = block.inner(top);
    block.render(top, buf);
    if let Some(f) = app.finished() {
        let mut lines: Vec<Line> = summary(f).into_iter().map(Line::from).collect();
        lines.push(Line::from(""));
        lines.push(Line::styled(
            "The log is closed. Press any key to leave.",
            Style::default().add_modifier(Modifier::BOLD),
        ));
        Paragraph::new(lines).render(inner, buf);
    } else if let Some(o) = app.observation() {
        observation(app, o, inner, buf);
    }
    Paragraph::new(status).render(bottom, buf);
}

/// The run's summary (`finished`), a line per figure.
pub fn summary(f: &FinishedMessage) -> Vec<String> {
    let one = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.1}"));
    let solved = match f.solved_at {
        Some(episode) => format!("at training episode {episode}"),
        None => format!("not reached (threshold {})", f.threshold),
    };
    vec![
        format!("Session {} is over.", f.run),
        format!("training episodes    {}", f.episodes),
        format!("solved               {solved}"),
        format!("final eval mean      {}", one(f.final_eval_mean)),
        format!(
            "test mean            {} over {} episodes",
            one(f.test_mean),
            f.test_returns.len()
        ),
        format!(
            "steps with feedback  {} (of {} steps)",
            f.feedback_count, f.global_step
        ),
    ]
}

/// The scene with the state's numbers and the actions beside it, or the numbers alone.
fn observation(app: &App, o: &ObservationMessage, area: Rect, buf: &mut Buffer) {
    let names = &app.ready().state_names;
    let Some(scene) = &o.scene else {
        state_list::draw(names, &o.state, area, buf);
        return;
    };
    let [picture, _, numbers] = Layout::horizontal([
        Constraint::Fill(1),
        Constraint::Length(1),
        Constraint::Length(state_list::COLUMN),
    ])
    .areas(area);
    let mut arrows = vec![Arrows {
        action: &o.proposed,
        color: PROPOSED,
        width: 1,
    }];
    let correction = app.correction();
    if let Some(action) = correction {
        arrows.push(Arrows {
            action,
            color: CORRECTION,
            width: 2,
        });
    }
    scene::draw(scene, &arrows, picture, buf);
    let [list, actions] =
        Layout::vertical([Constraint::Fill(1), Constraint::Length(2)]).areas(numbers);
    state_list::draw(names, &o.state, list, buf);
    let mut lines = vec![Line::styled(
        format!("proposed  {}", action_text(&o.proposed)),
        Style::default().fg(PROPOSED),
    )];
    if let Some(action) = correction {
        lines.push(Line::styled(
            format!("corrected {}", action_text(action)),
            Style::default().fg(CORRECTION),
        ));
    }
    Paragraph::new(lines).render(actions, buf);
}

/// An action short enough for the numbers' column: an index, or components to 2 decimals.
fn action_text(action: &Action) -> String {
    match action {
        Action::Discrete(k) => k.to_string(),
        Action::Continuous(a) => a
            .iter()
            .map(|x| format!("{x:+.2}"))
            .collect::<Vec<_>>()
            .join(" "),
    }
}

/// The lines under the env: what the session waits for, the session's figures, the person's
/// keys, the key help, the notice.
pub fn status_lines(app: &App, width: u16) -> Vec<Line<'static>> {
    let dim = Style::default().fg(Color::DarkGray);
    let bar = Span::styled(" │ ", dim);
    let mut lines = vec![];
    if let Some(line) = banner(app) {
        lines.push(line);
    }

    let mut session = vec![];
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
            "last {} ep {}: return {:.1}, feedback {}/{} ({:.0}%)",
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
            "eval after ep {}: mean {:.1}{}",
            e.after_episode,
            e.mean,
            if e.solved { " solved" } else { "" }
        )));
    }
    if let Some(s) = app.status() {
        session.push(Span::raw(format!("run feedback {}", s.feedback_count)));
    }
    session.push(Span::raw(if app.watching() {
        "eval/test watched"
    } else {
        "eval/test unwatched (fast)"
    }));
    lines.extend(wrap(session, &bar, width));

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
    let person = vec![
        Span::raw(format!("{clock}, {} obs/s", app.observation_rate())),
        Span::raw(format!(
            "keys on {}/{} steps ({rate:.0}%)",
            keyed.with_keys, keyed.steps
        )),
        Span::styled(
            format!(
                "held: {}",
                if held.is_empty() {
                    "-".to_string()
                } else {
                    held.join(" ")
                }
            ),
            Style::default()
                .fg(Color::Green)
                .add_modifier(Modifier::BOLD),
        ),
        Span::styled(releases, dim),
    ];
    lines.extend(wrap(person, &bar, width));

    let help = app
        .ready()
        .keys
        .iter()
        .map(|&k| format!("{} {k}", label(k)))
        .chain(COMMANDS.map(String::from))
        .map(|item| Span::styled(item, dim))
        .collect();
    lines.extend(wrap(help, &Span::raw("  "), width));
    lines.push(Line::styled(
        app.notice().unwrap_or("").to_string(),
        Style::default().fg(Color::Yellow),
    ));
    lines
}

/// What the session waits for, if anything: the person's start, the person's resume.
fn banner(app: &App) -> Option<Line<'static>> {
    let loud = |text: String, color| {
        Line::styled(
            text,
            Style::default().fg(color).add_modifier(Modifier::BOLD),
        )
    };
    if let Some(w) = app.waiting() {
        let by_itself = app.countdown_left().map_or(String::new(), |left| {
            format!(" (or by itself in {} s)", left.as_secs_f64().ceil())
        });
        let text = format!(
            "training episode {} is ready: Enter starts it{by_itself}",
            w.episode
        );
        return Some(loud(text, Color::Cyan));
    }
    app.paused()
        .then(|| loud("PAUSED: p resumes".into(), Color::Yellow))
}

/// `items` on as few lines of `width` columns as hold them, `separator` between two on a
/// line; an item wider than a line has one to itself.
fn wrap(items: Vec<Span<'static>>, separator: &Span<'static>, width: u16) -> Vec<Line<'static>> {
    let width = usize::from(width);
    let mut lines: Vec<Line<'static>> = vec![];
    for item in items {
        match lines.last_mut() {
            Some(line) if line.width() + separator.width() + item.width() <= width => {
                line.push_span(separator.clone());
                line.push_span(item);
            }
            _ => lines.push(Line::from(item)),
        }
    }
    lines
}

#[cfg(test)]
mod tests;
