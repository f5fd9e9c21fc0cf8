//! The client's state machine: keys, commands, counters and lockstep pacing.
use iil_envs::{Action, Key, Space};

use super::*;
use crate::protocol::{ErrorCode, ErrorReply, FeedbackSpace, ObsPayload};

const LEFT: KeyInput = KeyInput::Feedback(Key::Left);

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

/// A CartPole session's `ready` (the screen's tests use it too).
pub(in crate::tui) fn ready(clock: Clock) -> Ready {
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
        key_meanings: Vec::new(),
        clock,
        late_ticks: 0,
    }
}

fn observation(episode: u64, step: u64) -> DaemonMessage {
    observation_in(Phase::Train, episode, step)
}

fn observation_in(phase: Phase, episode: u64, step: u64) -> DaemonMessage {
    DaemonMessage::Observation(ObservationMessage {
        episode,
        step,
        phase,
        obs: ObsPayload::Vector(vec![0.0; 4]),
        state: vec![0.0; 4],
        proposed: Action::Discrete(0),
        scene: None,
    })
}

fn paced(period: Duration) -> Pacing {
    Pacing {
        lockstep_period: period,
        countdown: None,
    }
}

fn realtime() -> App {
    App::new(
        ready(Clock::Realtime { hz: 50.0 }),
        Releases::Timeout {
            repeat_gap: ms(120),
        },
        paced(ms(20)),
    )
}

fn lockstep(pacing: Pacing) -> App {
    App::new(ready(Clock::Lockstep), Releases::Reported, pacing)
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
    let mut app = lockstep(paced(ms(50)));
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

#[test]
fn a_waiting_episode_starts_on_enter_and_its_first_step_is_answered_a_period_later() {
    let mut app = lockstep(paced(ms(50)));
    app.tick(ms(0));
    assert_eq!(app.input(Input::Start, TerminalKey::Down, ms(1)), vec![]);
    app.daemon(observation(2, 0), ms(10));
    app.daemon(DaemonMessage::Waiting { episode: 2 }, ms(10));
    assert_eq!(
        app.waiting(),
        Some(Waiting {
            episode: 2,
            starts_at: None
        })
    );
    // The daemon's pause for the start is not the person's, and holds the answer back.
    app.daemon(DaemonMessage::Status(status(true)), ms(20));
    assert!(!app.paused());
    assert_eq!(app.tick(ms(900)), vec![]);
    assert_eq!(app.countdown_left(), None);
    assert_eq!(
        app.input(Input::Start, TerminalKey::Down, ms(950)),
        vec![TeacherMessage::Resume {}]
    );
    assert_eq!(app.waiting(), None);
    assert_eq!(app.next_deadline(), ms(1_000));
    assert_eq!(app.tick(ms(999)), vec![]);
    assert_eq!(
        app.tick(ms(1_000)),
        vec![TeacherMessage::Status {}, TeacherMessage::Step { step: 0 }]
    );
    // Enter once the episode runs does nothing.
    assert_eq!(
        app.input(Input::Start, TerminalKey::Down, ms(1_010)),
        vec![]
    );
}

#[test]
fn a_countdown_starts_the_waiting_episode_by_itself() {
    let mut app = App::new(
        ready(Clock::Realtime { hz: 50.0 }),
        Releases::Reported,
        Pacing {
            lockstep_period: ms(20),
            countdown: Some(ms(3_000)),
        },
    );
    app.tick(ms(0));
    app.daemon(observation(0, 0), ms(100));
    app.daemon(DaemonMessage::Waiting { episode: 0 }, ms(100));
    assert_eq!(app.next_deadline(), ms(1_000), "the status comes first");
    app.tick(ms(1_000));
    assert_eq!(app.countdown_left(), Some(ms(2_100)));
    assert_eq!(app.next_deadline(), ms(2_000));
    app.tick(ms(2_000));
    assert_eq!(app.next_deadline(), ms(3_000));
    app.tick(ms(3_000));
    assert_eq!(app.next_deadline(), ms(3_100));
    assert_eq!(app.tick(ms(3_099)), vec![]);
    assert_eq!(app.countdown_left(), Some(ms(1)));
    assert_eq!(app.tick(ms(3_100)), vec![TeacherMessage::Resume {}]);
    assert_eq!((app.waiting(), app.countdown_left()), (None, None));
    assert_eq!(app.tick(ms(3_200)), vec![]);
    // Enter before the countdown ends starts the next one at once.
    app.daemon(DaemonMessage::Waiting { episode: 1 }, ms(4_000));
    assert_eq!(
        app.input(Input::Start, TerminalKey::Down, ms(4_500)),
        vec![TeacherMessage::Resume {}]
    );
    assert_eq!(app.tick(ms(7_500)), vec![TeacherMessage::Status {}]);
}

#[test]
fn watching_toggles_and_lockstep_answers_unwatched_steps_at_once() {
    let mut app = lockstep(paced(ms(50)));
    app.tick(ms(0));
    assert!(!app.watching());
    app.daemon(observation_in(Phase::Eval, 0, 3), ms(10));
    assert_eq!(app.tick(ms(10)), vec![TeacherMessage::Step { step: 3 }]);
    app.daemon(observation_in(Phase::Pretrain, 0, 4), ms(11));
    assert_eq!(app.tick(ms(11)), vec![TeacherMessage::Step { step: 4 }]);
    assert_eq!(
        app.input(Input::ToggleWatch, TerminalKey::Down, ms(12)),
        vec![TeacherMessage::Watch {
            phases: vec![Phase::Eval, Phase::Test]
        }]
    );
    assert!(app.watching());
    app.daemon(observation_in(Phase::Test, 0, 5), ms(20));
    assert_eq!(app.tick(ms(20)), vec![]);
    assert_eq!(app.tick(ms(70)), vec![TeacherMessage::Step { step: 5 }]);
    // Pre-training is not one of the phases watched.
    app.daemon(observation_in(Phase::Pretrain, 0, 6), ms(80));
    assert_eq!(app.tick(ms(80)), vec![TeacherMessage::Step { step: 6 }]);
    assert_eq!(
        app.input(Input::ToggleWatch, TerminalKey::Down, ms(90)),
        vec![TeacherMessage::Watch { phases: vec![] }]
    );
    assert!(!app.watching());
    app.daemon(observation_in(Phase::Eval, 1, 0), ms(100));
    assert_eq!(app.tick(ms(100)), vec![TeacherMessage::Step { step: 0 }]);
    // A training step after the fast ones waits a whole period.
    app.daemon(observation(2, 0), ms(110));
    assert_eq!(app.tick(ms(159)), vec![]);
    assert_eq!(app.tick(ms(160)), vec![TeacherMessage::Step { step: 0 }]);
}

#[test]
fn a_correction_executed_is_shown_for_a_moment() {
    let mut app = realtime();
    app.daemon(observation(0, 4), ms(0));
    let executed = |step, action| {
        DaemonMessage::Executed(ExecutedMessage {
            episode: 0,
            step,
            phase: Phase::Train,
            action: Action::Discrete(action),
            reward: 1.0,
            terminated: false,
            truncated: false,
        })
    };
    // The proposed action executed is no correction.
    app.daemon(executed(4, 0), ms(1));
    assert_eq!(app.correction(), None);
    app.daemon(observation(0, 5), ms(20));
    app.daemon(executed(5, 1), ms(21));
    assert_eq!(app.correction(), Some(&Action::Discrete(1)));
    app.daemon(observation(0, 6), ms(40));
    app.tick(ms(320));
    assert_eq!(app.correction(), Some(&Action::Discrete(1)));
    app.tick(ms(321));
    assert_eq!(app.correction(), None);
}

#[test]
fn finished_keeps_the_summary_and_owes_nothing() {
    let mut app = lockstep(paced(ms(50)));
    app.tick(ms(0));
    app.daemon(observation(0, 9), ms(10));
    app.daemon(finished(), ms(11));
    assert_eq!(app.finished().unwrap().solved_at, Some(3));
    assert_eq!(app.tick(ms(500)), vec![]);
}

fn finished() -> DaemonMessage {
    DaemonMessage::Finished(crate::protocol::FinishedMessage {
        run: "cartpole-person".into(),
        episodes: 5,
        threshold: 195.0,
        solved_at: Some(3),
        final_eval_mean: Some(199.5),
        test_returns: vec![200.0, 198.0],
        test_mean: Some(199.0),
        global_step: 2_400,
        feedback_count: 87,
    })
}

fn status(paused: bool) -> StatusReply {
    StatusReply {
        run: "r".into(),
        phase: Phase::Train,
        episode: 0,
        step: 0,
        global_step: 0,
        paused,
        clock: Clock::Lockstep,
        feedback_count: 0,
    }
}
