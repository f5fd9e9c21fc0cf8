//! The teaching loop's bookkeeping on CartPole, its log, and lockstep determinism.

use iil_core::{ActionSpace, Agent, DCoach};
use iil_teach::algorithm::AlgorithmConfig;
use iil_teach::log::AGENT_ATTACHMENT;
use iil_teach::log::{Item, Topic, inspect_reader, scan};
use iil_teach::records::{Phase, Transition};
use iil_teach::run_config::RunConfig;
use iil_teach::session::{RunSummary, Session};

/// A small run of `toml` (on top of the defaults); the summary and the log's bytes.
fn run(toml: &str) -> (RunSummary, Vec<u8>) {
    let config = RunConfig::from_toml(toml).unwrap().resolve().unwrap();
    let path = config.log_path.clone();
    let session = Session::scripted(config, Vec::new(), &path).unwrap();
    session.run().unwrap()
}

const SMALL: &str = "episodes = 3\neval_episodes = 2\ntest_episodes = 2\nseed = 4\n";

#[test]
fn phases_episodes_and_feedback_are_counted_and_logged() {
    let (summary, bytes) = run(SMALL);
    assert_eq!(summary.training.len(), 3);
    assert_eq!(
        summary
            .training
            .iter()
            .map(|r| r.episode)
            .collect::<Vec<_>>(),
        vec![1, 2, 3]
    );
    assert_eq!(summary.test_returns.len(), 2);
    assert_eq!(summary.threshold, 195.0);
    assert_eq!(summary.pretraining_steps, 0);
    let log = inspect_reader(bytes.as_slice()).unwrap();
    assert!(log.complete && log.unreadable == 0, "{log:?}");
    let stats = &log.runs[&summary.name];
    assert_eq!(stats.episodes[&Phase::Train], 3);
    assert_eq!(stats.episodes[&Phase::Eval], 6);
    assert_eq!(stats.episodes[&Phase::Test], 2);
    assert_eq!(log.channels["/iil/evaluation"], 3);
    // Every training step is logged, each feedback once as a transition and once as an event.
    let train_steps: u64 = summary.training.iter().map(|r| r.length).sum();
    assert_eq!(stats.steps[&Phase::Train], train_steps);
    let feedback: f64 = summary
        .training
        .iter()
        .map(|r| r.feedback_rate * r.length as f64)
        .sum();
    assert_eq!(
        stats.steps_with_feedback[&Phase::Train],
        feedback.round() as u64
    );
    assert_eq!(stats.feedback_events, feedback.round() as u64);
    assert!(feedback > 0.0);
    // Evaluation and test episodes have no teacher.
    assert_eq!(stats.steps_with_feedback.get(&Phase::Eval), None);
    let test_steps: f64 = summary.test_returns.iter().sum(); // CartPole: +1 per step
    assert_eq!(stats.steps[&Phase::Test], test_steps as u64);
    assert_eq!(log.metadata, vec!["iil.config".to_string()]);
    assert_eq!(log.attachments[0].0, AGENT_ATTACHMENT);
}

#[test]
fn tips_pretrains_on_exactly_its_random_transitions() {
    let (summary, bytes) = run(&format!(
        "{SMALL}[algorithm]\nname = \"tips\"\nconfig = {{ dynamics = {{ pretraining_steps = 150, pretraining_iterations = 20 }} }}\n"
    ));
    assert_eq!(summary.pretraining_steps, 150);
    let stats = inspect_reader(bytes.as_slice()).unwrap().runs[&summary.name].clone();
    assert_eq!(stats.steps[&Phase::Pretrain], 150);
    assert!(stats.steps_with_feedback[&Phase::Train] > 0);
}

#[test]
fn one_seed_gives_a_byte_identical_log() {
    for algorithm in ["d-coach", "tips"] {
        let toml =
            format!("{SMALL}[algorithm]\nname = \"{algorithm}\"\n[teacher]\npreset = \"person\"\n");
        let (a, first) = run(&toml);
        let (b, second) = run(&toml);
        assert_eq!(a, b);
        assert!(
            first == second,
            "{algorithm}: two runs with one seed differ"
        );
        let (_, other) = run(&toml.replace("seed = 4", "seed = 5"));
        assert!(first != other, "{algorithm}: the seed changes nothing");
    }
}

#[test]
fn the_config_and_the_final_agent_are_in_the_log() {
    let (summary, bytes) = run(SMALL);
    let reader = mcap::read::LinearReader::new(&bytes).unwrap();
    let mut config = None;
    let mut agent = None;
    for record in reader {
        match record.unwrap() {
            mcap::records::Record::Metadata(m) => config = Some(m.metadata["config"].clone()),
            mcap::records::Record::Attachment { header, data, .. } => {
                assert_eq!(header.name, AGENT_ATTACHMENT);
                agent = Some(data.into_owned());
            }
            _ => {}
        }
    }
    let config: serde_json::Value = serde_json::from_str(&config.unwrap()).unwrap();
    assert_eq!(config["env"], "CartPole-v0");
    assert_eq!(config["algorithm"]["name"], "d-coach");
    assert_eq!(config["algorithm"]["config"]["learner"]["batch_size"], 8);
    assert_eq!(config["teacher_kind"], "action_corrector");
    assert_eq!(config["name"], summary.name);
    // The attachment loads back into a fresh agent of the same config.
    let resolved = RunConfig::from_toml(SMALL).unwrap().resolve().unwrap();
    let env = iil_envs::make("CartPole-v0", &Default::default()).unwrap();
    let mut fresh = resolved.algorithm.build(env.as_ref(), 99).unwrap();
    fresh.load(&agent.unwrap()).unwrap();
}

#[test]
fn a_non_finite_loss_restores_the_last_good_weights_and_the_run_goes_on() {
    // A learning rate this large overflows the weights within a few updates.
    let (summary, bytes) = run(&format!(
        "{SMALL}[algorithm.config.learner.optimizer]\nlr = 1e30\n"
    ));
    let trouble: usize = summary.training.iter().map(|r| r.numerical_trouble).sum();
    assert!(trouble > 0, "{:?}", summary.training);
    assert_eq!(summary.training.len(), 3);
    assert!(summary.training.iter().all(|r| r.eval_mean.is_finite()));
    assert!(inspect_reader(bytes.as_slice()).unwrap().complete);
}

#[test]
fn a_credit_delay_changes_what_is_learned_and_keeps_the_bookkeeping() {
    let (plain, plain_log) = run(SMALL);
    let (late, late_log) = run(&format!("credit_delay = 5\n{SMALL}"));
    assert_eq!(plain.training.len(), late.training.len());
    assert!(plain_log != late_log, "the credit delay changed nothing");
    let stats = inspect_reader(late_log.as_slice()).unwrap().runs[&late.name].clone();
    let feedback: f64 = late
        .training
        .iter()
        .map(|r| r.feedback_rate * r.length as f64)
        .sum();
    assert_eq!(stats.feedback_events, feedback.round() as u64);
}

/// With `balance_groups`, every pair D-COACH learns on KukaReach carries the target position of
/// its episode (the loop's group), and the checkpoint keeps the groups.
#[test]
fn kuka_pairs_carry_their_episodes_target_as_group() {
    let toml = "env = \"KukaReach-v0\"\nepisodes = 6\neval_episodes = 1\ntest_episodes = 0\n\
                seed = 3\n[algorithm.config.learner]\nbalance_groups = true\n";
    let config = RunConfig::from_toml(toml).unwrap().resolve().unwrap();
    let AlgorithmConfig::DCoach(dcoach) = config.algorithm.clone() else {
        panic!("{:?}", config.algorithm)
    };
    let (_, log) = run(toml);
    let (mut targets, mut state) = (Vec::new(), None);
    scan(log.as_slice(), |item| {
        match item {
            Item::Message(m) if m.channel.topic == Topic::Transition.name() => {
                let t: Transition = serde_json::from_slice(&m.data).unwrap();
                if t.phase == Phase::Train && t.feedback.is_some() {
                    targets.push(t.info["target"] as u16);
                }
            }
            Item::Attachment(a) => state = Some(a.data.into_owned()),
            _ => {}
        }
        Ok(())
    })
    .unwrap();
    let mut agent = DCoach::new(64 * 64 * 3, ActionSpace::Discrete { n: 6 }, dcoach, 0).unwrap();
    agent.load(&state.unwrap()).unwrap();
    let demos = agent.learner().demos();
    let groups: Vec<u16> = (0..demos.len()).map(|i| demos.group(i)).collect();
    assert_eq!(groups, targets);
    let mut distinct = targets.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert!(
        distinct.len() > 1,
        "6 episodes reach more than one target: {distinct:?}"
    );
}
