//! The batched evaluation and test episodes (`session/batch.rs`) against the serial ones they
//! replace: the same log, byte for byte, on every env, and the same events when observers ask
//! things in the middle of a batch.

use std::sync::{Arc, Mutex};

use iil_envs::ObsRows;
use iil_teach::contract::{Observer, Requests, RunError, SessionEvent};
use iil_teach::log::RunLog;
use iil_teach::records::Phase;
use iil_teach::run_config::{ResolvedRun, RunConfig};
use iil_teach::session::Session;

/// A short run of `env` whose evaluations have several episodes, and for the cart-poles a test
/// phase of more than one batch (64: `session/batch.rs`), with D-COACH and its preset; or the
/// error of an env without one.
fn short_run(env: &str) -> Result<ResolvedRun, String> {
    let tests = if env.starts_with("CartPole") { 70 } else { 2 };
    let toml = format!(
        "env = {env:?}\nepisodes = 3\neval_episodes = 5\ntest_episodes = {tests}\nseed = 2\n"
    );
    let config = RunConfig::from_toml(&toml).unwrap();
    config.resolve().map_err(|e| e.to_string())
}

/// What an observer saw: each event's name (with whether a step came with a scene) and each
/// evaluation's returns.
#[derive(Default, Debug, PartialEq)]
struct Seen {
    events: Vec<String>,
    evaluations: Vec<Vec<f64>>,
}

/// Keeps what it sees and asks, at given steps of `phase` (the index of the Step event among
/// the phase's), to end the episode, to checkpoint, to stop, or starts drawing scenes.
struct Asker {
    seen: Arc<Mutex<Seen>>,
    phase: Phase,
    steps: usize,
    end_at: Vec<usize>,
    checkpoint_at: Vec<usize>,
    scenes_from: Option<usize>,
    stop_at: Option<usize>,
}

impl Asker {
    fn quiet(seen: Arc<Mutex<Seen>>) -> Self {
        Asker {
            seen,
            phase: Phase::Eval,
            steps: 0,
            end_at: Vec::new(),
            checkpoint_at: Vec::new(),
            scenes_from: None,
            stop_at: None,
        }
    }
}

impl Observer for Asker {
    fn notify(&mut self, now_ns: u64, event: &SessionEvent<'_>) -> Result<Requests, RunError> {
        let mut seen = self.seen.lock().unwrap();
        let mut asked = Requests::default();
        match event {
            SessionEvent::Step { at, scene, .. } => {
                seen.events.push(format!(
                    "{now_ns} step {:?} {} {} scene {:?}",
                    at.phase, at.episode, at.step, scene
                ));
                if at.phase == self.phase {
                    let k = self.steps;
                    self.steps += 1;
                    asked.end_episode = self.end_at.contains(&k);
                    asked.checkpoint = self.checkpoint_at.contains(&k);
                    asked.stop = self.stop_at == Some(k);
                }
            }
            SessionEvent::Evaluation(e) => seen.evaluations.push(e.returns.clone()),
            other => seen.events.push(format!("{now_ns} {other:?}")),
        }
        Ok(asked)
    }

    fn wants_scene(&self, phase: Phase) -> bool {
        phase == self.phase && self.scenes_from.is_some_and(|k| self.steps > k)
    }
}

/// The log of `run` and what `asker` saw, batched or serially.
fn logged(
    run: &ResolvedRun,
    serial: bool,
    asker: impl FnOnce(Arc<Mutex<Seen>>) -> Asker,
) -> (Vec<u8>, Seen) {
    let seen = Arc::new(Mutex::new(Seen::default()));
    let path = run.log_path.clone();
    let mut session: Session<RunLog<Vec<u8>>> =
        Session::scripted(run.clone(), Vec::new(), &path).unwrap();
    if serial {
        session.evaluate_serially();
    }
    session.observe(Box::new(asker(seen.clone())));
    let (_, bytes) = session.run().unwrap();
    let seen = std::mem::take(&mut *seen.lock().unwrap());
    (bytes, seen)
}

#[test]
fn every_env_logs_the_same_run_batched_and_serially() {
    for id in iil_envs::ids() {
        // Which envs batch: the cart-poles.
        let env = iil_envs::make(id, &iil_envs::Options::new()).unwrap();
        let mut obs = vec![0.0; 5 * env.spec().observation_space.flat_dim()];
        let batches = env
            .next_episodes(5, None, ObsRows::Vector(&mut obs))
            .is_some();
        assert_eq!(batches, id.starts_with("CartPole"), "{id}");
        let run = match short_run(id) {
            Ok(run) => run,
            // No algorithm has a preset for it: a run of it needs a whole config.
            Err(e) if id == "KukaReachContinuous-v0" => {
                assert!(e.contains("no D-COACH preset"), "{id}: {e}");
                continue;
            }
            Err(e) => panic!("{id}: {e}"),
        };
        let (batched, seen_batched) = logged(&run, false, Asker::quiet);
        let (serial, seen_serial) = logged(&run, true, Asker::quiet);
        assert!(batched == serial, "{id}: the logs differ");
        assert_eq!(seen_batched, seen_serial, "{id}");
        assert_eq!(seen_serial.evaluations.len(), 3, "{id}");
        // The batches' episodes ended at different steps.
        if batches {
            let varied = |r: &Vec<f64>| r.iter().any(|x| *x != r[0]);
            assert!(
                seen_serial.evaluations.iter().any(varied),
                "{id}: {:?}",
                seen_serial.evaluations
            );
        }
    }
}

#[test]
fn requests_in_a_batched_evaluation_are_acted_on_as_in_the_serial_one() {
    for id in ["CartPole-v0", "CartPole-v1"] {
        let run = short_run(id).unwrap();
        let ask = |seen| Asker {
            end_at: vec![3, 40],
            checkpoint_at: vec![7],
            scenes_from: Some(60),
            stop_at: Some(75),
            ..Asker::quiet(seen)
        };
        let seen = same_batched_and_serially(&run, ask);
        // Stopped in the first evaluation.
        assert_eq!(seen.evaluations.len(), 1, "{id}");
    }
}

#[test]
fn requests_in_the_batched_test_phase_are_acted_on_as_in_the_serial_one() {
    for id in ["CartPole-v0", "CartPole-v1"] {
        let run = short_run(id).unwrap();
        // Scenes from the 46th test step on (the rest of that batch then runs serially), and
        // a stop after.
        let ask = |seen| Asker {
            phase: Phase::Test,
            end_at: vec![2, 30],
            checkpoint_at: vec![5],
            scenes_from: Some(45),
            stop_at: Some(70),
            ..Asker::quiet(seen)
        };
        let seen = same_batched_and_serially(&run, ask);
        assert_eq!(seen.evaluations.len(), 3, "{id}");
        let ends = seen
            .events
            .iter()
            .filter(|e| e.contains("EpisodeEnd"))
            .count();
        assert_eq!(
            ends,
            3 * 6 + 70,
            "{id}: every test episode ran, the stopped ones a step"
        );
    }
}

/// What `asker` saw of `run`, batched and serially the same, as the logs; asserts that it
/// asked something in the middle of a batch that drew scenes and checkpointed.
fn same_batched_and_serially(run: &ResolvedRun, asker: impl Fn(Arc<Mutex<Seen>>) -> Asker) -> Seen {
    let id = &run.env;
    let (batched, seen_batched) = logged(run, false, &asker);
    let (serial, seen_serial) = logged(run, true, &asker);
    assert!(batched == serial, "{id}: the logs differ");
    assert_eq!(seen_batched, seen_serial, "{id}");
    let events = &seen_serial.events;
    assert!(events.iter().any(|e| e.contains("scene Some")), "{id}");
    assert!(events.iter().any(|e| e.contains("Checkpointed")), "{id}");
    seen_serial
}
