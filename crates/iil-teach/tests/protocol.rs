//! The protocol end to end: message round trips, one error reply per unusable line, fuzzing.

use iil_envs::{Action, Key, Space};
use iil_teach::{
    keys::{KeyEvent, KeyInput},
    protocol::{
        CheckpointedMessage, Clock, DaemonMessage, ErrorCode, ErrorReply, Expect, FeedbackSpace,
        FinishedMessage, ImageRef, Inbox, KeyMeaning, LateMessage, MAX_LINE_BYTES, ObsPayload,
        ObservationMessage, PROTOCOL_VERSION, Ready, StatusReply, TeacherMessage, decode,
    },
    records::{EpisodeSummary, EvaluationSummary, Phase},
};

fn action_feedback() -> FeedbackSpace {
    FeedbackSpace::Action {
        names: vec!["joint0".into(), "joint1".into()],
    }
}

fn expect<'a>(feedback: &'a FeedbackSpace, space: &'a Space, step: u64) -> Expect<'a> {
    Expect {
        step: Some(step),
        feedback,
        action_space: space,
        clock: Clock::Lockstep,
    }
}

fn code_of(line: &str, e: &Expect) -> Result<TeacherMessage, ErrorCode> {
    decode(1, line, e).map_err(|r| r.code)
}

#[test]
fn every_teacher_message_round_trips() {
    let messages = [
        TeacherMessage::Hello {
            protocol: 1,
            client: Some("tui".into()),
            scenes: false,
            wait_for_start: false,
        },
        TeacherMessage::Hello {
            protocol: 1,
            client: None,
            scenes: true,
            wait_for_start: true,
        },
        TeacherMessage::Feedback {
            step: 3,
            h: vec![Some(1.0), None],
        },
        TeacherMessage::Intervene {
            step: 3,
            action: Action::Continuous(vec![0.5, -0.25]),
        },
        TeacherMessage::Step { step: 3 },
        TeacherMessage::Key {
            key: KeyInput::Feedback(Key::FineUp),
            event: KeyEvent::Press,
        },
        TeacherMessage::Key {
            key: KeyInput::Restart,
            event: KeyEvent::Release,
        },
        TeacherMessage::Reset {},
        TeacherMessage::Pause {},
        TeacherMessage::Resume {},
        TeacherMessage::Watch {
            phases: vec![Phase::Eval, Phase::Test],
        },
        TeacherMessage::Watch { phases: vec![] },
        TeacherMessage::Checkpoint {},
        TeacherMessage::Status {},
        TeacherMessage::Shutdown {},
    ];
    for m in &messages {
        let line = serde_json::to_string(m).unwrap();
        let back: TeacherMessage = serde_json::from_str(&line).unwrap();
        assert_eq!(&back, m, "{line}");
        let kind = serde_json::from_str::<serde_json::Value>(&line).unwrap()["type"].clone();
        assert!(
            TeacherMessage::TYPES.contains(&kind.as_str().unwrap()),
            "{line}"
        );
    }
    assert_eq!(
        serde_json::to_string(&TeacherMessage::Reset {}).unwrap(),
        r#"{"type":"reset"}"#
    );
}

fn cartpole_scene() -> iil_envs::scene::Scene {
    let mut env = iil_envs::make("CartPole-v0", &iil_envs::Options::new()).unwrap();
    env.reset(Some(0), None).unwrap();
    env.scene().unwrap()
}

#[test]
fn every_daemon_message_round_trips() {
    let messages = [
        DaemonMessage::Ready(Ready {
            protocol: PROTOCOL_VERSION,
            env: "CartPole-v0".into(),
            observation_space: Space::uniform_box(4, f32::MIN, f32::MAX),
            action_space: Space::Discrete { n: 2 },
            state_names: vec![
                "x".into(),
                "x_dot".into(),
                "theta".into(),
                "theta_dot".into(),
            ],
            feedback: FeedbackSpace::DiscreteAction { n: 2 },
            keys: vec![
                KeyInput::Feedback(Key::Left),
                KeyInput::Feedback(Key::Right),
                KeyInput::Restart,
            ],
            key_meanings: vec![KeyMeaning {
                key: KeyInput::Restart,
                meaning: "end the episode".into(),
            }],
            clock: Clock::Realtime { hz: 50.0 },
            late_ticks: 10,
        }),
        DaemonMessage::Late(LateMessage {
            episode: 2,
            step: 40,
            tick: 1,
            ticks: 10,
        }),
        DaemonMessage::Checkpointed(CheckpointedMessage {
            global_step: 1022,
            feedback_count: 311,
        }),
        DaemonMessage::Observation(ObservationMessage {
            episode: 2,
            step: 17,
            phase: Phase::Train,
            obs: ObsPayload::Vector(vec![0.01, -0.2, 0.03, 0.4]),
            state: vec![0.01, -0.2, 0.03, 0.4],
            proposed: Action::Discrete(1),
            scene: None,
        }),
        DaemonMessage::Observation(ObservationMessage {
            episode: 2,
            step: 0,
            phase: Phase::Train,
            obs: ObsPayload::Vector(vec![0.01, -0.2, 0.03, 0.4]),
            state: vec![0.01, -0.2, 0.03, 0.4],
            proposed: Action::Discrete(1),
            scene: Some(cartpole_scene()),
        }),
        DaemonMessage::Waiting { episode: 3 },
        DaemonMessage::Finished(FinishedMessage {
            run: "r".into(),
            episodes: 10,
            threshold: 195.0,
            solved_at: Some(4),
            final_eval_mean: Some(200.0),
            test_returns: vec![200.0, 199.0],
            test_mean: Some(199.5),
            global_step: 21_000,
            feedback_count: 120,
        }),
        DaemonMessage::Observation(ObservationMessage {
            episode: 0,
            step: 0,
            phase: Phase::Eval,
            obs: ObsPayload::Image(ImageRef {
                topic: "/iil/camera".into(),
                sequence: 9,
                height: 64,
                width: 64,
            }),
            state: vec![0.0; 3],
            proposed: Action::Continuous(vec![0.1, 0.2, 0.3]),
            scene: None,
        }),
        DaemonMessage::EpisodeEnd(EpisodeSummary {
            run: "r".into(),
            phase: Phase::Train,
            episode: 4,
            episode_return: 200.0,
            length: 200,
            feedback_count: 31,
            feedback_rate: 0.155,
            terminated: false,
            truncated: true,
        }),
        DaemonMessage::Evaluation(EvaluationSummary {
            run: "r".into(),
            after_episode: 4,
            returns: vec![200.0; 9],
            mean: 200.0,
            solved: true,
        }),
        DaemonMessage::Error(ErrorReply::at(
            12,
            ErrorCode::WrongStep,
            "step 3 is not the current step 4",
        )),
        DaemonMessage::Error(ErrorReply {
            code: ErrorCode::Busy,
            message: "busy".into(),
            line: None,
        }),
        DaemonMessage::Status(StatusReply {
            run: "r".into(),
            phase: Phase::Test,
            episode: 7,
            step: 3,
            global_step: 12_000,
            paused: true,
            clock: Clock::Lockstep,
            feedback_count: 800,
        }),
    ];
    for m in &messages {
        let line = serde_json::to_string(m).unwrap();
        let back: DaemonMessage = serde_json::from_str(&line).unwrap();
        assert_eq!(&back, m, "{line}");
    }
}

#[test]
fn unknown_fields_are_refused_everywhere() {
    let f = action_feedback();
    let s = Space::uniform_box(2, -1.0, 1.0);
    let e = expect(&f, &s, 0);
    for line in [
        r#"{"type":"reset","now":true}"#,
        r#"{"type":"step","step":0,"h":[1,1]}"#,
        r#"{"type":"hello","protocol":1,"client":"x","version":2}"#,
        r#"{"type":"key","key":"left","event":"press","repeat":true}"#,
    ] {
        assert_eq!(code_of(line, &e), Err(ErrorCode::BadField), "{line}");
    }
    let bad_daemon = r#"{"type":"status","run":"r","phase":"train","episode":0,"step":0,"global_step":0,"paused":false,"clock":{"kind":"lockstep"},"feedback_count":0,"extra":1}"#;
    assert!(serde_json::from_str::<DaemonMessage>(bad_daemon).is_err());
}

#[test]
fn each_problem_gets_its_code() {
    let f = action_feedback();
    let s = Space::uniform_box(2, -1.0, 1.0);
    let e = expect(&f, &s, 5);
    let cases = [
        ("", ErrorCode::BadJson),
        ("{", ErrorCode::BadJson),
        ("[1,2]", ErrorCode::BadJson),
        (r#"{"step":5}"#, ErrorCode::MissingType),
        (r#"{"type":5}"#, ErrorCode::MissingType),
        (r#"{"type":"jump"}"#, ErrorCode::UnknownType),
        (r#"{"type":"feedback","step":5}"#, ErrorCode::BadField),
        (
            r#"{"type":"feedback","step":-5,"h":[1,0]}"#,
            ErrorCode::BadField,
        ),
        (
            r#"{"type":"key","key":"space","event":"press"}"#,
            ErrorCode::BadField,
        ),
        (
            r#"{"type":"feedback","step":5,"h":[NaN,0]}"#,
            ErrorCode::NotFinite,
        ),
        (
            r#"{"type":"feedback","step":5,"h":[Infinity,0]}"#,
            ErrorCode::NotFinite,
        ),
        (
            r#"{"type":"feedback","step":5,"h":[1e39,0]}"#,
            ErrorCode::NotFinite,
        ),
        (
            r#"{"type":"feedback","step":5,"h":[1e999,0]}"#,
            ErrorCode::NotFinite,
        ),
        (
            r#"{"type":"feedback","step":5,"h":[1]}"#,
            ErrorCode::WrongLength,
        ),
        (
            r#"{"type":"feedback","step":5,"h":[1,0,0]}"#,
            ErrorCode::WrongLength,
        ),
        (
            r#"{"type":"feedback","step":5,"h":[1.5,0]}"#,
            ErrorCode::OutOfRange,
        ),
        (
            r#"{"type":"feedback","step":4,"h":[1,0]}"#,
            ErrorCode::WrongStep,
        ),
        (r#"{"type":"step","step":6}"#, ErrorCode::WrongStep),
        (
            r#"{"type":"intervene","step":5,"action":[0.1,0.2]}"#,
            ErrorCode::NotAllowed,
        ),
        (
            r#"{"type":"hello","protocol":2}"#,
            ErrorCode::ProtocolVersion,
        ),
    ];
    for (line, code) in cases {
        assert_eq!(code_of(line, &e), Err(code), "{line}");
    }
    assert!(code_of(r#"{"type":"feedback","step":5,"h":[-1,null]}"#, &e).is_ok());
    assert!(code_of(r#"{"type":"feedback","step":5,"h":[0.25,-0.25]}"#, &e).is_ok());

    // Interventions, discrete feedback, the realtime clock.
    let space = Space::Discrete { n: 3 };
    let fi = FeedbackSpace::Intervention;
    let ei = expect(&fi, &space, 0);
    assert!(code_of(r#"{"type":"intervene","step":0,"action":2}"#, &ei).is_ok());
    assert_eq!(
        code_of(r#"{"type":"intervene","step":0,"action":3}"#, &ei),
        Err(ErrorCode::OutOfRange)
    );
    assert_eq!(
        code_of(r#"{"type":"intervene","step":0,"action":[1.0]}"#, &ei),
        Err(ErrorCode::BadField)
    );
    assert_eq!(
        code_of(r#"{"type":"feedback","step":0,"h":[1]}"#, &ei),
        Err(ErrorCode::NotAllowed)
    );
    let fd = FeedbackSpace::DiscreteAction { n: 3 };
    let ed = expect(&fd, &space, 0);
    assert!(code_of(r#"{"type":"feedback","step":0,"h":[2]}"#, &ed).is_ok());
    assert_eq!(
        code_of(r#"{"type":"feedback","step":0,"h":[1.5]}"#, &ed),
        Err(ErrorCode::OutOfRange)
    );
    assert_eq!(
        code_of(r#"{"type":"feedback","step":0,"h":[1,1]}"#, &ed),
        Err(ErrorCode::WrongLength)
    );
    let er = Expect {
        clock: Clock::Realtime { hz: 50.0 },
        ..expect(&f, &s, 0)
    };
    assert_eq!(
        code_of(r#"{"type":"step","step":0}"#, &er),
        Err(ErrorCode::NotAllowed)
    );
    let none = Expect {
        step: None,
        ..expect(&f, &s, 0)
    };
    assert_eq!(
        code_of(r#"{"type":"feedback","step":0,"h":[1,1]}"#, &none),
        Err(ErrorCode::WrongStep)
    );
}

#[test]
fn error_messages_name_the_problem() {
    let f = action_feedback();
    let s = Space::uniform_box(2, -1.0, 1.0);
    let e = expect(&f, &s, 5);
    let message = |line: &str| decode(3, line, &e).unwrap_err().message;
    assert!(message(r#"{"type":"jump"}"#).contains("\"jump\""));
    assert!(message(r#"{"type":"feedback","step":5,"h":[1]}"#).contains("joint0, joint1"));
    assert!(message(r#"{"type":"feedback","step":5,"h":[0,-3]}"#).contains("h[joint1] = -3"));
    assert!(
        message(r#"{"type":"feedback","step":4,"h":[1,1]}"#)
            .contains("step 4 is not the current step 5")
    );
    assert!(message(r#"{"type":"feedback","stp":5,"h":[1,1]}"#).contains("stp"));
    assert_eq!(decode(3, "{", &e).unwrap_err().line, Some(3));
}

#[test]
fn oversize_and_invalid_utf8_lines_through_the_inbox() {
    let f = action_feedback();
    let s = Space::uniform_box(2, -1.0, 1.0);
    let e = expect(&f, &s, 0);
    let mut input = Vec::new();
    input.extend_from_slice(b"{\"type\":\"status\"}\n");
    input.extend_from_slice(b"{\"type\":\"feedback\",\"step\":0,\"h\":[1,1]");
    input.extend(std::iter::repeat_n(b' ', MAX_LINE_BYTES));
    input.extend_from_slice(b"}\n");
    input.extend_from_slice(b"{\"type\":\"status\",\"x\":\"\xff\"}\n");
    // Exactly at the limit is accepted.
    let mut exact = b"{\"type\":\"status\"".to_vec();
    exact.resize(MAX_LINE_BYTES - 1, b' ');
    exact.extend_from_slice(b"}\n");
    input.extend_from_slice(&exact);
    let mut inbox = Inbox::new(input.as_slice());
    let mut got = Vec::new();
    while let Some(r) = inbox.next(&e).unwrap() {
        got.push(r.map_err(|e| (e.code, e.line)));
    }
    assert_eq!(
        got,
        vec![
            Ok(TeacherMessage::Status {}),
            Err((ErrorCode::LineTooLong, Some(2))),
            Err((ErrorCode::InvalidUtf8, Some(3))),
            Ok(TeacherMessage::Status {}),
        ]
    );
}
