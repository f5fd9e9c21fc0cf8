//! The MCAP log: what is written is what is read, byte-identical for identical input, chunks
//! closed by the policy, and `recover` / `inspect` on files cut anywhere.

mod common;

use std::{io::Cursor, path::Path, time::Duration};

use common::messages;
use iil_envs::Image;
use iil_teach::{
    contract::LogError,
    log::{
        CONFIG_METADATA, ChunkPolicy, Item, RawImage, RunLog, SAFETENSORS_MEDIA_TYPE, Topic,
        inspect_reader, recover_to, scan,
    },
    records::{Phase, Transition},
};

const EPISODES: u64 = 3;
const STEPS: u64 = 120;

fn written(seed: u64, policy: ChunkPolicy) -> (Vec<u8>, Vec<Transition>) {
    let mut log = RunLog::new(Vec::new(), Path::new("test.mcap"), &common::info(), policy).unwrap();
    let transitions = common::write_run(&mut log, seed, EPISODES, STEPS, |_, _| {}).unwrap();
    (log.finish().unwrap(), transitions)
}

#[test]
fn what_is_written_is_read_back_by_the_mcap_reader() {
    let (bytes, transitions) = written(7, ChunkPolicy::default());
    let all = messages(&bytes);
    let read: Vec<Transition> = all
        .iter()
        .filter(|(topic, _, _)| topic == Topic::Transition.name())
        .map(|(_, _, data)| serde_json::from_slice(data).unwrap())
        .collect();
    assert_eq!(read, transitions);
    let times: Vec<u64> = all
        .iter()
        .filter(|m| m.0 == "/iil/transition")
        .map(|m| m.1)
        .collect();
    assert_eq!(
        times,
        (0..EPISODES * STEPS)
            .map(|t| t * common::DT_NS)
            .collect::<Vec<_>>()
    );

    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let stats = summary.stats.unwrap();
    let by_topic = |topic: Topic| {
        let id = summary
            .channels
            .values()
            .find(|c| c.topic == topic.name())
            .unwrap()
            .id;
        stats.channel_message_counts.get(&id).copied().unwrap_or(0)
    };
    assert_eq!(by_topic(Topic::Transition), EPISODES * STEPS);
    assert_eq!(by_topic(Topic::Feedback), EPISODES * STEPS / 10);
    assert_eq!(by_topic(Topic::Episode), EPISODES);
    assert_eq!(by_topic(Topic::Evaluation), EPISODES);
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().unwrap();
        assert_eq!(
            (schema.encoding.as_str(), channel.message_encoding.as_str()),
            ("jsonschema", "json")
        );
    }

    let meta = &summary.metadata_indexes;
    assert_eq!(meta.len(), 1);
    let config = mcap::read::metadata(&bytes, &meta[0]).unwrap();
    assert_eq!(config.name, CONFIG_METADATA);
    assert_eq!(config.metadata["seed"], "0");
    assert_eq!(config.metadata["run"], "cartpole-dcoach-s0");
    let value: serde_json::Value = serde_json::from_str(&config.metadata["config"]).unwrap();
    assert_eq!(value["env"], "CartPole-v0");
    assert_eq!(config.metadata["crate_version"], env!("CARGO_PKG_VERSION"));

    let attachment = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    assert_eq!(attachment.name, "policy.safetensors");
    assert_eq!(attachment.media_type, SAFETENSORS_MEDIA_TYPE);
    assert_eq!(&*attachment.data, b"not really safetensors, just bytes");
}

#[test]
fn identical_input_gives_a_byte_identical_file() {
    let (a, _) = written(3, ChunkPolicy::default());
    let (b, _) = written(3, ChunkPolicy::default());
    assert_eq!(a, b);
    let (c, _) = written(4, ChunkPolicy::default());
    assert_ne!(a, c);
}

#[test]
fn chunks_close_at_episode_end_and_within_max_age() {
    let (bytes, _) = written(5, ChunkPolicy::new(Duration::from_secs(1)));
    let mut items = Vec::new();
    let end = scan(bytes.as_slice(), |item| {
        items.push(match item {
            Item::Message(m) => Some((m.channel.topic.clone(), m.log_time)),
            Item::ChunkEnd => None,
            _ => return Ok(()),
        });
        Ok(())
    })
    .unwrap();
    assert!(end.complete && end.stopped.is_none());
    // Every episode summary is the last message of its chunk (and so is every evaluation).
    for (i, item) in items.iter().enumerate() {
        if let Some((topic, _)) = item
            && (topic == "/iil/episode" || topic == "/iil/evaluation")
        {
            assert_eq!(
                items[i + 1],
                None,
                "item {i}: {topic} does not end its chunk"
            );
        }
    }
    // No chunk spans more than a second of log time.
    let chunks: Vec<Vec<u64>> = items
        .split(Option::is_none)
        .map(|c| c.iter().flatten().map(|(_, t)| *t).collect())
        .filter(|c: &Vec<u64>| !c.is_empty())
        .collect();
    // The first chunk holds only the schemas and channels.
    assert_eq!(chunks.len() as u64 + 1, end.chunks);
    // 120 steps of 20 ms = 2.4 s: each episode is cut into 3 chunks, plus the evaluation's.
    assert!(end.chunks >= EPISODES * 4, "{} chunks", end.chunks);
    for c in &chunks {
        assert!(
            c.last().unwrap() - c.first().unwrap() <= 1_000_000_000,
            "{c:?}"
        );
    }
}

#[test]
fn camera_images_are_foxglove_raw_images() {
    let mut log = RunLog::new(
        Vec::new(),
        Path::new("t.mcap"),
        &common::info(),
        ChunkPolicy::default(),
    )
    .unwrap();
    let image = Image {
        height: 2,
        width: 2,
        rgb: (0..12).collect(),
    };
    assert_eq!(log.camera(5, &image).unwrap(), 0);
    assert_eq!(log.camera(6, &image).unwrap(), 1);
    let bytes = log.finish().unwrap();
    let camera: Vec<_> = messages(&bytes)
        .into_iter()
        .filter(|m| m.0 == "/iil/camera")
        .collect();
    assert_eq!(camera.len(), 2);
    let raw: RawImage = serde_json::from_slice(&camera[1].2).unwrap();
    assert_eq!(raw, RawImage::rgb8(6, &image));
    assert_eq!(raw.data, "AAECAwQFBgcICQoL");
}

#[test]
fn recover_and_inspect_a_file_cut_at_any_offset() {
    let (bytes, _) = written(9, ChunkPolicy::default());
    let full = messages(&bytes);
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    // Where each chunk (with its message indexes) ends, and how many messages precede it.
    let mut chunk_ends: Vec<(usize, usize)> = Vec::new();
    let mut before = 0;
    for index in &summary.chunk_indexes {
        let in_chunk = summary.stream_chunk(&bytes, index).unwrap().count();
        before += in_chunk;
        let end = index.chunk_start_offset + index.chunk_length + index.message_index_length;
        chunk_ends.push((end as usize, before));
    }
    let mut previous = 0;
    // About 500 cuts spread over the file, and the bytes around every chunk's end.
    let mut offsets: Vec<usize> = (0..bytes.len()).step_by(bytes.len() / 500 + 1).collect();
    offsets.extend(
        chunk_ends
            .iter()
            .flat_map(|&(end, _)| [end - 1, end, end + 1]),
    );
    offsets.push(bytes.len());
    offsets.sort_unstable();
    offsets.dedup();
    for &cut in offsets.iter().filter(|&&c| c <= bytes.len()) {
        let (recovery, out) = match recover_to(Cursor::new(&bytes[..cut]), Vec::new()) {
            Ok(recovered) => recovered,
            // Cut inside the magic or the header record: not an MCAP file yet.
            Err(LogError::NotMcap(_)) if cut < 64 => {
                assert!(inspect_reader(&bytes[..cut]).is_err());
                continue;
            }
            Err(e) => panic!("cut at {cut}: {e}"),
        };
        let got = messages(&out);
        assert_eq!(got.len() as u64, recovery.messages);
        assert_eq!(&full[..got.len()], &got[..], "cut at {cut}: not a prefix");
        assert!(
            got.len() >= previous,
            "cut at {cut}: fewer messages than a shorter cut"
        );
        previous = got.len();
        let closed = chunk_ends
            .iter()
            .filter(|&&(end, _)| end <= cut)
            .map(|&(_, n)| n)
            .max();
        assert!(
            got.len() >= closed.unwrap_or(0),
            "cut at {cut}: lost a closed chunk"
        );
        let inspection = inspect_reader(&bytes[..cut]).unwrap();
        let transitions = inspection
            .channels
            .get("/iil/transition")
            .copied()
            .unwrap_or(0);
        let recovered = got.iter().filter(|m| m.0 == "/iil/transition").count() as u64;
        assert_eq!(transitions, recovered, "cut at {cut}");
        assert_eq!(inspection.unreadable, 0);
    }
    assert_eq!(previous, full.len());
    let (recovery, _) = recover_to(Cursor::new(&bytes), Vec::new()).unwrap();
    assert!(recovery.end.complete);
    assert_eq!((recovery.metadata, recovery.attachments), (1, 1));
}

#[test]
fn inspect_counts_runs_episodes_evaluations_and_feedback() {
    let (bytes, transitions) = written(11, ChunkPolicy::default());
    let inspection = inspect_reader(bytes.as_slice()).unwrap();
    assert!(inspection.complete);
    let run = &inspection.runs["cartpole-dcoach-s0"];
    assert_eq!(inspection.runs.len(), 1);
    assert_eq!(run.steps[&Phase::Train], EPISODES * STEPS);
    let with_feedback = transitions.iter().filter(|t| t.feedback.is_some()).count() as u64;
    assert_eq!(run.steps_with_feedback[&Phase::Train], with_feedback);
    assert_eq!(run.feedback_events, EPISODES * STEPS / 10);
    assert_eq!(run.episodes[&Phase::Train], EPISODES);
    assert_eq!(run.evaluations, EPISODES);
    let rate = run.train_feedback_rate.unwrap();
    assert!((rate - with_feedback as f64 / (EPISODES * STEPS) as f64).abs() < 1e-12);
    // Evaluation means 4, 24, 44: the last and the best are 44, never solved.
    assert_eq!(run.last_evaluation_mean, Some(44.0));
    assert_eq!(run.solved_at, None);
    assert_eq!(inspection.metadata, vec![CONFIG_METADATA.to_string()]);
    assert_eq!(inspection.attachments[0].0, "policy.safetensors");
    let text = inspection.to_string();
    assert!(
        text.contains("/iil/transition") && text.contains("train 360"),
        "{text}"
    );
}
