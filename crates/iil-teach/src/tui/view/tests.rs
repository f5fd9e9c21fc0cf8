//! The screen rendered into buffers: a real CartPole scene whose pole's braille cells follow
//! θ, the state list without a scene, the waiting banner, the summary, the help at 80 columns.

use std::time::Duration;

use iil_envs::{Action, Key, Options, make, scene::Geometry};

use super::*;
use crate::{
    keys::KeyInput,
    protocol::{DaemonMessage, ObsPayload, ObservationMessage, Ready},
    records::{EpisodeSummary, Phase},
    tui::{Pacing, app, keymap::Input, releases::TerminalKey},
};

const WIDE: Rect = Rect::new(0, 0, 120, 30);
const NARROW: Rect = Rect::new(0, 0, 80, 24);

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

fn ready(keys: Vec<KeyInput>) -> Ready {
    Ready {
        keys,
        ..app::tests::ready(Clock::Realtime { hz: 50.0 })
    }
}

fn cartpole_keys() -> Vec<KeyInput> {
    vec![
        KeyInput::Feedback(Key::Left),
        KeyInput::Feedback(Key::Right),
        KeyInput::Restart,
    ]
}

fn app(keys: Vec<KeyInput>, countdown: Option<Duration>) -> App {
    App::new(
        ready(keys),
        Releases::Timeout {
            repeat_gap: ms(120),
        },
        Pacing {
            lockstep_period: ms(20),
            countdown,
        },
    )
}

fn screen(app: &App, area: Rect) -> Buffer {
    let mut buf = Buffer::empty(area);
    render(app, area, &mut buf);
    buf
}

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

fn assert_shows(shown: &str, wanted: &[&str]) {
    for w in wanted {
        assert!(shown.contains(w), "{w:?} not in\n{shown}");
    }
}

fn braille(screen: &str) -> usize {
    screen
        .chars()
        .filter(|c| ('\u{2801}'..='\u{28ff}').contains(c))
        .count()
}

#[test]
fn without_a_scene_the_screen_lists_the_state_with_the_session_and_keys() {
    let mut app = app(cartpole_keys(), None);
    assert!(text(&screen(&app, WIDE)).contains("waiting for the first observation"));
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
        ms(0),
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
        ms(1),
    );
    let right = Input::Key(KeyInput::Feedback(Key::Right));
    app.input(right, TerminalKey::Down, ms(2));
    app.input(right, TerminalKey::Down, ms(40));
    let shown = text(&screen(&app, WIDE));
    assert_shows(
        &shown,
        &[
            "CartPole-v0 · train episode 3 · step 17",
            "theta =    0.1000",
            "last train ep 2: return 41.0, feedback 12/41 (29%)",
            "eval/test unwatched (fast)",
            "realtime 50 Hz, 1 obs/s",
            "held: right",
            "← left  → right  space restart  Enter start",
            "q quit (ends the session)",
        ],
    );
    assert_eq!(braille(&shown), 0, "nothing to draw without a scene");
    app.input(Input::TogglePause, TerminalKey::Down, ms(50));
    app.input(Input::ToggleWatch, TerminalKey::Down, ms(51));
    let shown = text(&screen(&app, WIDE));
    assert!(shown.contains("PAUSED: p resumes"), "{shown}");
    assert!(shown.contains("eval/test watched"), "{shown}");
}

/// A CartPole step of episode 0 after pushing with `push` until |θ| > 0.12, with its scene.
fn leaning(push: usize) -> ObservationMessage {
    let mut env = make("CartPole-v0", &Options::new()).unwrap();
    env.reset(Some(0), None).unwrap();
    let mut step = 0;
    while env.state()[2].abs() <= 0.12 {
        assert!(step < 50, "the pole did not lean");
        env.step(&Action::Discrete(push)).unwrap();
        step += 1;
    }
    let state = env.state();
    ObservationMessage {
        episode: 0,
        step,
        phase: Phase::Train,
        obs: ObsPayload::Vector(state.clone()),
        state,
        proposed: Action::Discrete(push),
        scene: env.scene(),
    }
}

/// The pole: the scene's polygon reaching highest, and its colour.
fn pole_color(o: &ObservationMessage) -> Color {
    let scene = o.scene.as_ref().unwrap();
    let top = |g: &Geometry| match g {
        Geometry::Polygon { points } => points.iter().map(|p| p[1]).fold(f32::MIN, f32::max),
        _ => f32::MIN,
    };
    let pole = scene
        .shapes
        .iter()
        .max_by(|a, b| top(&a.geometry).total_cmp(&top(&b.geometry)))
        .unwrap();
    scene::color(pole.fill.unwrap())
}

/// The cells holding dots of `color`.
fn cells_of(buf: &Buffer, color: Color) -> Vec<(u16, u16)> {
    let area = buf.area;
    (area.top()..area.bottom())
        .flat_map(|y| (area.left()..area.right()).map(move |x| (x, y)))
        .filter(|&p| buf[p].fg == color && braille(buf[p].symbol()) == 1)
        .collect()
}

#[test]
fn the_cartpole_scene_is_drawn_and_its_pole_follows_theta() {
    let mut lean = vec![];
    for push in [0, 1] {
        let o = leaning(push);
        let theta = o.state[2];
        let color = pole_color(&o);
        let mut app = app(cartpole_keys(), None);
        app.daemon(DaemonMessage::Observation(o), ms(0));
        let buf = screen(&app, NARROW);
        let pole = cells_of(&buf, color);
        assert!(pole.len() >= 8, "{pole:?}\n{}", text(&buf));
        // The pole's top row against its bottom row: it leans the way θ turns it.
        let (top, bottom) = (
            pole.iter().min_by_key(|c| c.1),
            pole.iter().max_by_key(|c| c.1),
        );
        let mean_x = |row: u16| {
            let xs: Vec<f64> = pole
                .iter()
                .filter(|c| c.1 == row)
                .map(|c| f64::from(c.0))
                .collect();
            xs.iter().sum::<f64>() / xs.len() as f64
        };
        let shift = mean_x(top.unwrap().1) - mean_x(bottom.unwrap().1);
        assert!(
            shift.abs() >= 1.0,
            "θ {theta}: shift {shift}\n{}",
            text(&buf)
        );
        lean.push((theta.signum(), shift.signum(), pole));
        // The numbers beside it, and the proposed push as an arrow.
        let shown = text(&buf);
        assert!(shown.contains(&format!("theta = {theta:>9.4}")), "{shown}");
        assert!(!cells_of(&buf, PROPOSED).is_empty(), "no arrow\n{shown}");
    }
    let [(theta_a, shift_a, cells_a), (theta_b, shift_b, cells_b)] = &lean[..] else {
        unreachable!()
    };
    assert_ne!(theta_a, theta_b, "one leans each way");
    assert_ne!(shift_a, shift_b, "the drawn pole leans each way");
    assert_ne!(cells_a, cells_b);
}

#[test]
fn the_help_and_the_waiting_banner_fit_80_columns() {
    let all: Vec<KeyInput> = KeyInput::names().map(|n| n.parse().unwrap()).collect();
    let mut app = app(all.clone(), Some(ms(3_000)));
    app.daemon(DaemonMessage::Observation(leaning(0)), ms(0));
    app.daemon(DaemonMessage::Waiting { episode: 4 }, ms(0));
    app.tick(ms(100));
    let shown = text(&screen(&app, NARROW));
    let items = all
        .iter()
        .map(|&k| format!("{} {k}", label(k)))
        .chain(COMMANDS.map(String::from));
    for item in items {
        assert!(shown.contains(&item), "{item:?} cut or missing:\n{shown}");
    }
    let banner = "training episode 4 is ready: Enter starts it (or by itself in 3 s)";
    assert!(shown.contains(banner), "{shown}");
}

#[test]
fn the_summary_stays_on_screen_at_the_end() {
    let mut app = app(cartpole_keys(), None);
    app.daemon(DaemonMessage::Observation(leaning(1)), ms(0));
    app.daemon(
        DaemonMessage::Finished(FinishedMessage {
            run: "cartpole-person".into(),
            episodes: 5,
            threshold: 195.0,
            solved_at: None,
            final_eval_mean: Some(150.3),
            test_returns: vec![140.0, 160.0],
            test_mean: Some(150.0),
            global_step: 2_400,
            feedback_count: 87,
        }),
        ms(1),
    );
    let shown = text(&screen(&app, NARROW));
    assert_shows(
        &shown,
        &[
            "CartPole-v0 · the session is over",
            "Session cartpole-person is over.",
            "training episodes    5",
            "solved               not reached (threshold 195)",
            "final eval mean      150.3",
            "test mean            150.0 over 2 episodes",
            "steps with feedback  87 (of 2400 steps)",
            "Press any key to leave.",
        ],
    );
    assert_eq!(braille(&shown), 0, "the summary replaces the scene");
}
