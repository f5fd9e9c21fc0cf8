//! The loop without its log: a session keeping a plain record of the events it tells, and an
//! observer that asks things of it.

use std::sync::{Arc, Mutex};

use iil_teach::contract::{Observer, Record, Requests, RunError, SessionEvent};
use iil_teach::records::Phase;
use iil_teach::run_config::{ResolvedRun, RunConfig};
use iil_teach::session::{PERSON_SEED_MIX, Session};

/// The name of each event, in order.
#[derive(Default)]
struct Names(Vec<String>);

fn name(event: &SessionEvent<'_>) -> String {
    match event {
        SessionEvent::Step { at, .. } => format!("step {:?} {} {}", at.phase, at.episode, at.step),
        SessionEvent::Feedback(e) => format!("feedback at global step {}", e.global_step),
        SessionEvent::Transition(t) => format!("transition {:?} {} {}", t.phase, t.episode, t.step),
        SessionEvent::Executed { at, .. } => format!("executed {:?} {}", at.phase, at.step),
        SessionEvent::EpisodeEnd { summary, .. } => {
            format!(
                "end {:?} {} after {}",
                summary.phase, summary.episode, summary.length
            )
        }
        SessionEvent::Evaluation(e) => format!("evaluation after {}", e.after_episode),
        SessionEvent::Trained(r) => format!("trained {}", r.episode),
        SessionEvent::Finished { .. } => "finished".into(),
        other => format!("{other:?}"),
    }
}

impl Observer for Names {
    fn notify(&mut self, _now_ns: u64, event: &SessionEvent<'_>) -> Result<Requests, RunError> {
        self.0.push(name(event));
        Ok(Requests::default())
    }
}

impl Record for Names {
    type Output = Vec<String>;

    fn close(self) -> Result<Vec<String>, RunError> {
        Ok(self.0)
    }
}

/// Ends every taught episode after its `after`-th step and keeps what it saw.
struct EndsEpisodes {
    after: u64,
    seen: Arc<Mutex<Vec<String>>>,
}

impl Observer for EndsEpisodes {
    fn notify(&mut self, _now_ns: u64, event: &SessionEvent<'_>) -> Result<Requests, RunError> {
        self.seen.lock().unwrap().push(name(event));
        let end = matches!(event, SessionEvent::Executed { at, .. }
            if at.phase == Phase::Train && at.step + 1 == self.after);
        Ok(Requests {
            end_episode: end,
            ..Requests::default()
        })
    }
}

fn cartpole() -> ResolvedRun {
    let toml = "episodes = 2\neval_episodes = 1\ntest_episodes = 1\nseed = 3\n";
    RunConfig::from_toml(toml).unwrap().resolve().unwrap()
}

/// A session of `run` keeping the names of its events instead of a log.
fn session(run: ResolvedRun) -> Session<Names> {
    let env = iil_envs::make(&run.env, &run.env_options).unwrap();
    let agent = run.algorithm.build(env.as_ref(), run.seed).unwrap();
    let teacher = run
        .teacher
        .build(run.teacher_kind, env.as_ref(), run.seed ^ PERSON_SEED_MIX)
        .unwrap();
    Session::new(run, env, agent, teacher, Names::default())
}

#[test]
fn a_session_tells_its_record_every_step_in_order() {
    let (summary, events) = session(cartpole()).run().unwrap();
    let first = summary.training[0].length;
    // The first taught episode: per step its view, its feedback if any, its record, its
    // execution; then its end, the evaluation, the training record.
    assert_eq!(events[0], "step Train 0 0");
    // One record and one execution per step of every episode.
    let count = |prefix: &str| events.iter().filter(|e| e.starts_with(prefix)).count();
    let lengths: usize = events
        .iter()
        .filter_map(|e| {
            e.strip_prefix("end ")?
                .rsplit_once(" after ")?
                .1
                .parse::<usize>()
                .ok()
        })
        .sum::<usize>();
    assert_eq!(count("transition"), lengths);
    assert_eq!(count("executed"), lengths);
    assert_eq!(count("end "), 2 + 2 + 1); // two taught, two evaluation, one test episode
    let end = events
        .iter()
        .position(|e| e == &format!("end Train 0 after {first}"))
        .unwrap();
    assert_eq!(events[end - 2], format!("transition Train 0 {}", first - 1));
    assert_eq!(events[end - 1], format!("executed Train {}", first - 1));
    assert_eq!(events[end + 1], "step Eval 0 0");
    let trained = events.iter().position(|e| e == "trained 1").unwrap();
    assert_eq!(events[trained - 1], "evaluation after 0");
    assert_eq!(events.last().unwrap(), "finished");
    let feedback = events.iter().filter(|e| e.starts_with("feedback")).count();
    assert!(feedback > 0);
    // Each step's feedback comes between its view and its record.
    let i = events
        .iter()
        .position(|e| e.starts_with("feedback"))
        .unwrap();
    assert!(events[i - 1].starts_with("step Train"));
    assert!(events[i + 1].starts_with("transition Train"));
}

#[test]
fn an_observer_asking_to_end_episodes_ends_them_and_sees_what_the_record_sees() {
    let seen = Arc::new(Mutex::new(Vec::new()));
    let mut session = session(cartpole());
    session.observe(Box::new(EndsEpisodes {
        after: 4,
        seen: seen.clone(),
    }));
    let (summary, events) = session.run().unwrap();
    assert!(
        summary.training.iter().all(|r| r.length == 4),
        "{summary:?}"
    );
    assert_eq!(*seen.lock().unwrap(), events);
}
