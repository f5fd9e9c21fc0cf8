//! The client's state machine: keys, commands, counters and lockstep pacing.
use iil_envs::{Action, Key, Space};

use super::*;
use crate::protocol::{ErrorCode, ErrorReply, FeedbackSpace, ObsPayload};

const LEFT: KeyInput = KeyInput::Feedback(Key::Left);

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

fn ready(clock: Clock) -> Ready {
    Ready {
        protocol: 1,
        env: "CartPole-v0".into(),
        observation_space: Space::uniform_box(4, -1.0, 1.0),
        action_space: Space::Discrete { n: 2 },
        state_names: ["x", "x_dot", "theta", "theta_dot"]
            .map(String::from)
            .to_vec(),
        feedback: FeedbackSpace::DiscreteAction { n: 2 },
        keys: vec![LEFT, KeyInput::Feedback(Key::Right), KeyInput::Restart],
        clock,
        late_ticks: 0,
    }
}

fn observation(episode: u64, step: u64) -> DaemonMessage {
    DaemonMessage::Observation(ObservationMessage {
        episode,
        step,
        phase: Phase::Train,
        obs: ObsPayload::Vector(vec![0.0; 4]),
        state: vec![0.0; 4],
        proposed: Action::Discrete(0),
        scene: None,
    })
}

fn realtime() -> App {
    App::new(
        ready(Clock::Realtime { hz: 50.0 }),
        Releases::Timeout {
            repeat_gap: ms(120),
        },
        ms(20),
    )
}

fn key(key: KeyInput, event: KeyEvent) -> TeacherMessage {
    TeacherMessage::Key { key, event }
}

#[test]
fn keys_of_the_env_become_key_events_and_others_a_notice() {
    let mut app = realtime();
    let down = TerminalKey::Down;
    assert_eq!(
        app.input(Input::Key(LEFT), down, ms(0)),
        vec![key(LEFT, KeyEvent::Press), key(LEFT, KeyEvent::Release)]
    );
    let up = Input::Key(KeyInput::Feedback(Key::Up));
    assert_eq!(app.input(up, down, ms(5)), vec![]);
    assert_eq!(app.notice(), Some("`up` has no meaning in CartPole-v0"));
    assert_eq!(
        app.input(Input::Key(KeyInput::Restart), down, ms(9)).len(),
        2
    );
}

#[test]
fn held_keys_are_released_on_tick_and_on_quit() {
    let mut app = realtime();
    app.input(Input::Key(LEFT), TerminalKey::Down, ms(0));
    assert_eq!(
        app.input(Input::Key(LEFT), TerminalKey::Down, ms(30)),
        vec![key(LEFT, KeyEvent::Press)]
    );
    assert_eq!(app.held(), vec![LEFT]);
    assert_eq!(app.next_deadline(), ms(0));
    // The first tick asks for the status; the release is due 120 ms after the last event.
    assert_eq!(app.tick(ms(100)), vec![TeacherMessage::Status {}]);
    assert_eq!(app.next_deadline(), ms(150));
    assert_eq!(app.tick(ms(151)), vec![key(LEFT, KeyEvent::Release)]);
    app.input(Input::Key(LEFT), TerminalKey::Down, ms(400));
    app.input(Input::Key(LEFT), TerminalKey::Down, ms(420));
    assert_eq!(
        app.input(Input::Quit, TerminalKey::Down, ms(430)),
        vec![key(LEFT, KeyEvent::Release), TeacherMessage::Shutdown {}]
    );
    assert!(app.quitting());
}

#[test]
fn commands_toggle_pause_and_follow_the_status_reply() {
    let mut app = realtime();
    let down = TerminalKey::Down;
    assert_eq!(
        app.input(Input::TogglePause, down, ms(0)),
        vec![TeacherMessage::Pause {}]
    );
    assert!(app.paused());
    assert_eq!(
        app.input(Input::TogglePause, TerminalKey::Up, ms(1)),
        vec![]
    );
    assert_eq!(
        app.input(Input::TogglePause, down, ms(2)),
        vec![TeacherMessage::Resume {}]
    );
    assert_eq!(
        app.input(Input::Reset, down, ms(3)),
        vec![TeacherMessage::Reset {}]
    );
    assert_eq!(
        app.input(Input::Checkpoint, down, ms(4)),
        vec![TeacherMessage::Checkpoint {}]
    );
    app.daemon(
        DaemonMessage::Status(StatusReply {
            run: "r".into(),
            phase: Phase::Train,
            episode: 0,
            step: 3,
            global_step: 3,
            paused: true,
            clock: Clock::Realtime { hz: 50.0 },
            feedback_count: 2,
        }),
        ms(5),
    );
    assert!(app.paused() && app.status().unwrap().feedback_count == 2);
    assert!(!app.quitting());
}

#[test]
fn steps_with_keys_are_counted_per_episode() {
    let mut app = realtime();
    app.daemon(observation(0, 0), ms(0));
    app.input(Input::Key(LEFT), TerminalKey::Down, ms(5));
    app.daemon(observation(0, 1), ms(20));
    app.daemon(observation(0, 2), ms(40));
    assert_eq!(
        app.keyed(),
        KeyedSteps {
            steps: 3,
            with_keys: 1
        }
    );
    // Held keys count for every step they are held.
    app.input(Input::Key(LEFT), TerminalKey::Down, ms(45));
    app.input(Input::Key(LEFT), TerminalKey::Down, ms(50));
    app.daemon(observation(0, 3), ms(60));
    app.daemon(observation(0, 4), ms(80));
    assert_eq!(
        app.keyed(),
        KeyedSteps {
            steps: 5,
            with_keys: 3
        }
    );
    let executed = |step, reward| {
        DaemonMessage::Executed(ExecutedMessage {
            episode: 0,
            step,
            phase: Phase::Train,
            action: Action::Discrete(1),
            reward,
            terminated: false,
            truncated: false,
        })
    };
    app.daemon(executed(4, 1.0), ms(81));
    app.daemon(executed(3, 5.0), ms(82));
    assert_eq!(
        app.episode_return(),
        1.0,
        "only the current step's reward counts"
    );
    app.daemon(observation(0, 5), ms(90));
    app.daemon(executed(5, 0.5), ms(91));
    assert_eq!(app.episode_return(), 1.5);
    assert_eq!(app.executed().unwrap().step, 5);
    app.daemon(observation(1, 0), ms(100));
    assert_eq!(app.keyed().steps, 1);
    assert_eq!(app.episode_return(), 0.0);
    assert_eq!(app.observation_rate(), 7);
    app.daemon(
        DaemonMessage::Error(ErrorReply::at(4, ErrorCode::WrongStep, "step 6 is not 7")),
        ms(101),
    );
    assert_eq!(
        app.notice(),
        Some("daemon: line 4: wrong_step: step 6 is not 7")
    );
}

#[test]
fn lockstep_observations_are_answered_after_the_period_unless_paused() {
    let mut app = App::new(ready(Clock::Lockstep), Releases::Reported, ms(50));
    app.tick(ms(0));
    app.daemon(observation(0, 7), ms(10));
    assert_eq!(app.next_deadline(), ms(60));
    assert_eq!(app.tick(ms(59)), vec![]);
    assert_eq!(app.tick(ms(60)), vec![TeacherMessage::Step { step: 7 }]);
    assert_eq!(app.tick(ms(70)), vec![]);
    // The next answer is one period after the previous one, not after the arrival.
    app.daemon(observation(0, 8), ms(80));
    assert_eq!(app.next_deadline(), ms(110));
    app.input(Input::TogglePause, TerminalKey::Down, ms(81));
    assert_eq!(app.tick(ms(200)), vec![]);
    app.input(Input::TogglePause, TerminalKey::Down, ms(300));
    assert_eq!(app.tick(ms(301)), vec![TeacherMessage::Step { step: 8 }]);
    // The realtime clock owes nothing.
    let mut rt = realtime();
    rt.tick(ms(0));
    rt.daemon(observation(0, 0), ms(1));
    assert_eq!(rt.tick(ms(500)), vec![]);
}
