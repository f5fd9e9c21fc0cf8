//! The paths a person or a foreign client takes through the daemon: a correction per
//! component (`null` beside `0`), the `restart` key answering a lockstep step, a key held
//! across episode boundaries, keys after an episode's end credited into it.

mod support;

use std::time::Duration;

use iil_teach::protocol::{Clock, DaemonMessage};
use iil_teach::records::{AppliedFeedback, Phase};
use support::{Client, dir, resolve, serve, transitions};

/// The next message, failing on an error reply and on a daemon that waits for more than 10 s.
fn next(c: &mut Client) -> DaemonMessage {
    match c.recv_within(Duration::from_secs(10)) {
        Some(DaemonMessage::Error(e)) => panic!("error reply: {e}"),
        Some(m) => m,
        None => panic!("the daemon sent nothing for 10 s (or closed)"),
    }
}

#[test]
fn null_beside_zero_keeps_the_agents_action_in_that_dimension() {
    let out = dir("null-beside-zero");
    let socket = out.join("n.sock");
    let run = resolve(
        "env = \"LunarLanderContinuous-v3\"\nepisodes = 1\neval_episodes = 1\n\
         test_episodes = 0\n",
        &out,
    );
    let path = run.log_path.clone();
    let daemon = serve(run, &socket, Clock::Lockstep, None);
    let mut c = Client::connect(&socket);
    let o = loop {
        if let DaemonMessage::Observation(o) = next(&mut c) {
            break o;
        }
    };
    c.send(br#"{"type":"feedback","step":0,"h":[0,null]}"#);
    let executed = loop {
        if let DaemonMessage::Executed(e) = next(&mut c) {
            break e;
        }
    };
    let proposed = match &o.proposed {
        iil_envs::Action::Continuous(a) => a.clone(),
        other => panic!("{other:?}"),
    };
    assert_ne!(proposed[1], 0.0);
    // a0 set to 0, a1 the agent's.
    assert_eq!(
        executed.action,
        iil_envs::Action::Continuous(vec![0.0, proposed[1]])
    );
    c.send(br#"{"type":"shutdown"}"#);
    while c.recv().is_some() {}
    daemon.join().unwrap().unwrap();
    let (steps, _) = transitions(&path);
    let first = &steps[0];
    assert_eq!(first.label, Some(vec![0.0, proposed[1]]));
    match &first.feedback {
        Some(AppliedFeedback::ActionCorrection { h, .. }) => assert_eq!(h, &[Some(0.0), None]),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_restart_key_answers_a_lockstep_step() {
    let out = dir("restart-key");
    let socket = out.join("r.sock");
    let run = resolve("episodes = 1\neval_episodes = 1\ntest_episodes = 0\n", &out);
    let daemon = serve(run, &socket, Clock::Lockstep, None);
    let mut c = Client::connect(&socket);
    while !matches!(next(&mut c), DaemonMessage::Observation(_)) {}
    c.send(br#"{"type":"key","key":"restart","event":"press"}"#);
    let end = loop {
        if let DaemonMessage::EpisodeEnd(e) = next(&mut c) {
            break e;
        }
    };
    assert_eq!((end.phase, end.length), (Phase::Train, 1));
    c.send(br#"{"type":"shutdown"}"#);
    while c.recv().is_some() {}
    daemon.join().unwrap().unwrap();
}

/// A CartPole D-COACH session of two training episodes whose teacher holds `right` from
/// before the first step to the end and (lockstep) answers every tick with `step`: (each
/// training episode's length and feedback count, the steps of the feedback events after each
/// end).
fn right_held_over(credit_delay: usize, clock: Clock) -> (Vec<(u64, u64)>, Vec<Vec<u64>>) {
    let lockstep = clock == Clock::Lockstep;
    let out = dir(&format!("held-d{credit_delay}-{lockstep}"));
    let socket = out.join("h.sock");
    let run = resolve(
        &format!(
            "episodes = 2\neval_episodes = 1\ntest_episodes = 0\ncredit_delay = {credit_delay}\n"
        ),
        &out,
    );
    let path = run.log_path.clone();
    let daemon = serve(run, &socket, clock, None);
    let mut c = Client::connect(&socket);
    c.send(br#"{"type":"key","key":"right","event":"press"}"#);
    let mut training = Vec::new();
    while let Some(m) = c.recv() {
        match m {
            DaemonMessage::Observation(o) if lockstep => {
                c.send(format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes())
            }
            DaemonMessage::Late(l) if lockstep => {
                c.send(format!(r#"{{"type":"step","step":{}}}"#, l.step).as_bytes())
            }
            DaemonMessage::EpisodeEnd(e) if e.phase == Phase::Train => {
                training.push((e.length, e.feedback_count))
            }
            DaemonMessage::Error(e) => panic!("error reply: {e}"),
            _ => {}
        }
    }
    daemon.join().unwrap().unwrap();
    // Keys and the corrections they made arrive on one time axis: since the session started.
    let arrivals = arrivals(&path);
    assert!(
        arrivals.iter().all(|&ns| ns < 60_000_000_000),
        "{arrivals:?}"
    );
    let late = support::feedback_steps(&path)
        .into_iter()
        .zip(&training)
        .map(|(steps, &(length, _))| steps.into_iter().filter(|&s| s >= length).collect())
        .collect();
    (training, late)
}

/// The `arrival_ns` of every `/iil/feedback` event of the log at `path`.
fn arrivals(path: &std::path::Path) -> Vec<u64> {
    let events = support::topic::<iil_teach::records::FeedbackEvent>(path, "/iil/feedback");
    events.into_iter().map(|(_, e)| e.arrival_ns).collect()
}

#[test]
fn a_key_held_across_episodes_counts_at_every_taught_step() {
    let (training, late) = right_held_over(0, Clock::Lockstep);
    assert_eq!(training.len(), 2);
    for (length, feedback) in training {
        assert_eq!(
            feedback, length,
            "a held key must give feedback at every step"
        );
    }
    assert!(late.iter().all(Vec::is_empty), "{late:?}");
}

#[test]
fn keys_at_the_ticks_after_an_end_are_credited_into_the_episode() {
    for clock in [Clock::Lockstep, Clock::Realtime { hz: 200.0 }] {
        let (training, late) = right_held_over(3, clock);
        assert_eq!(training.len(), 2);
        for (&(length, _), late) in training.iter().zip(&late) {
            assert_eq!(late, &[length, length + 1, length + 2], "{clock:?}");
        }
    }
}

#[test]
fn a_pause_during_the_late_ticks_holds_the_session_after_the_tick() {
    let out = dir("late-pause");
    let socket = out.join("p.sock");
    let run = resolve(
        "episodes = 1\neval_episodes = 1\ntest_episodes = 0\ncredit_delay = 3\n",
        &out,
    );
    let daemon = serve(run, &socket, Clock::Lockstep, None);
    let mut c = Client::connect(&socket);
    let first = loop {
        match next(&mut c) {
            DaemonMessage::Observation(o) => {
                c.send(format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes())
            }
            DaemonMessage::Late(l) => break l,
            _ => {}
        }
    };
    c.send(br#"{"type":"pause"}"#);
    c.send(format!(r#"{{"type":"step","step":{}}}"#, first.step).as_bytes());
    assert!(
        c.recv_within(Duration::from_millis(300)).is_none(),
        "the session went on while paused"
    );
    c.send(br#"{"type":"resume"}"#);
    let DaemonMessage::Late(second) = next(&mut c) else {
        panic!("expected the second late tick")
    };
    assert_eq!((second.tick, second.step), (2, first.step + 1));
    c.send(br#"{"type":"shutdown"}"#);
    while c.recv().is_some() {}
    daemon.join().unwrap().unwrap();
}
