//! Every algorithm with every teacher it learns from, on every vector env: one short run each
//! through the one loop (release-friendly budgets; TIPS' pre-training shortened).

mod support;

use iil_teach::algorithm::AlgorithmName;
use iil_teach::log::inspect_reader;
use iil_teach::records::Phase;
use iil_teach::run_config::RunConfig;
use iil_teach::session::Session;

const ENVS: [&str; 3] = ["CartPole-v0", "Reacher-v5", "ReacherFixedGoal-v5"];

#[test]
fn every_algorithm_and_teacher_runs_on_every_env() {
    for env in ENVS {
        for &algorithm in AlgorithmName::ALL {
            for teacher in algorithm.teachers() {
                if teacher == iil_teach::teacher::TeacherKind::NaiveKeyboard && env == "CartPole-v0"
                {
                    continue; // the naive keyboard needs a goal and a fingertip
                }
                let toml = support::pair_toml(env, algorithm, teacher);
                let what = format!("{env}, {algorithm}, {teacher}");
                let run = RunConfig::from_toml(&toml)
                    .unwrap()
                    .resolve()
                    .unwrap_or_else(|e| panic!("{what}: {e}"));
                let path = run.log_path.clone();
                let session = Session::scripted(run, Vec::new(), &path)
                    .unwrap_or_else(|e| panic!("{what}: {e}"));
                let (summary, bytes) = session.run().unwrap_or_else(|e| panic!("{what}: {e}"));
                assert_eq!(summary.training.len(), 2, "{what}");
                let stats = inspect_reader(bytes.as_slice()).unwrap().runs[&summary.name].clone();
                assert!(
                    stats
                        .steps_with_feedback
                        .get(&Phase::Train)
                        .copied()
                        .unwrap_or(0)
                        > 0,
                    "{what}: no feedback in the training episodes"
                );
                assert_eq!(stats.episodes[&Phase::Test], 1, "{what}");
            }
        }
    }
}

#[test]
fn image_observations_go_to_the_camera_channel() {
    let toml = "env = \"KukaReach-v0\"\nepisodes = 1\neval_episodes = 1\ntest_episodes = 0\n";
    let run = RunConfig::from_toml(toml).unwrap().resolve().unwrap();
    let path = run.log_path.clone();
    let (summary, bytes) = Session::scripted(run, Vec::new(), &path)
        .unwrap()
        .run()
        .unwrap();
    let log = inspect_reader(bytes.as_slice()).unwrap();
    let steps = log.channels["/iil/transition"];
    // One image per reset and one per step; the transitions carry no observation vector.
    assert_eq!(
        log.channels["/iil/camera"],
        steps + log.channels["/iil/episode"]
    );
    assert!(summary.training[0].feedback_rate > 0.0);
}
