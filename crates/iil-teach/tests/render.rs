//! Videos of logged episodes: `iil_teach::replay` replays the short logs of `iil-teach run` of
//! every env with a shipped config exactly; a tampered log is refused at the step where it
//! parts from the env, as are a resumed session's log and one without its config; `iil-teach
//! render` writes GIF and WebP files that decode to the episode's frames, and MP4 through
//! ffmpeg where it is installed; the correction's arrow shows exactly on the steps with
//! feedback.

mod support;

use std::borrow::Cow;
use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use iil_envs::{Action, Image, Options};
use iil_teach::contract::StepIndex;
use iil_teach::log::{CONFIG_METADATA, Item, RawImage, scan, write_options};
use iil_teach::protocol::Clock;
use iil_teach::records::{AppliedFeedback, EvaluationSummary, Phase, Transition};
use iil_teach::replay::{CORRECTION, Choice, Replay, ReplayError, frames};
use mcap::write::NoSeek;
use support::{Client, TWO_EPISODES, dir, iil_teach, resolve, serve, text, topic, transitions};

/// The short runs: a shipped config (or an env) per env id with a config, each algorithm's
/// feedback kind among them (TIPS' state corrections and pre-training, HG-DAgger's
/// interventions, D-COACH's corrections of discrete and box actions, image observations), and
/// a test phase with env options of its own.
const RUNS: [(&str, &[&str]); 8] = [
    ("cartpole", &["--config", "cartpole_dcoach"]),
    ("cartpole_hgdagger", &["--config", "cartpole_hgdagger"]),
    (
        "cartpole_test_options",
        &[
            "--config",
            "cartpole_tips",
            "--test-env-options",
            r#"{"initial_state": [0.0, 0.0, 0.1, 0.0]}"#,
        ],
    ),
    ("lander", &["--config", "lander_hgdagger"]),
    ("lander_continuous", &["--config", "lander_cont_dcoach"]),
    ("reacher", &["--env", "Reacher-v5"]),
    ("reacher_fixed_goal", &["--config", "reacher_dcoach_naive"]),
    ("kuka", &["--config", "kuka_dcoach"]),
];

/// The log of each of [`RUNS`] (2 training episodes, 1 evaluation each, 1 test), written once.
fn logs() -> &'static Vec<(&'static str, PathBuf)> {
    static LOGS: OnceLock<Vec<(&'static str, PathBuf)>> = OnceLock::new();
    LOGS.get_or_init(|| {
        let out = dir("render-logs");
        RUNS.iter()
            .map(|(name, flags)| {
                let to = out.join(name);
                let mut args = vec!["run", "--name", name, "--out", to.to_str().unwrap()];
                args.extend(TWO_EPISODES);
                args.extend(flags.iter().copied());
                let o = iil_teach(&args);
                assert!(o.status.success(), "{name}: {}", text(&o.stderr));
                (*name, to.join(format!("{name}.mcap")))
            })
            .collect()
    })
}

fn log(name: &str) -> &'static Path {
    &logs().iter().find(|(n, _)| *n == name).unwrap().1
}

#[test]
fn every_env_replays_exactly_with_a_frame_per_state() {
    for (name, path) in logs() {
        // The last test episode: every episode of the log is replayed and checked.
        for choice in [Choice::Episode(Phase::Train, 0), Choice::Last(Phase::Test)] {
            let replay = Replay::open(path, choice, None).unwrap();
            let mut got = Vec::new();
            let mut steps = 0;
            replay
                .run(
                    |f: Image| {
                        got.push((f.width, f.height));
                        Ok::<_, ReplayError>(())
                    },
                    |s| steps = s,
                )
                .unwrap_or_else(|e| panic!("{name} {choice:?}: {e}"));
            let episode = replay.episode();
            assert_eq!(got.len() as u64, episode.length + 1, "{name} {choice:?}");
            assert_eq!(steps, replay.steps(), "{name} {choice:?}");
            let env = iil_envs::make(replay.env_id(), &Options::new()).unwrap();
            assert!(got.iter().all(|&s| s == env.frame_size()), "{name}");
        }
    }
    // TIPS pre-trains: its episodes replay too.
    let pretrain = Replay::open(
        log("cartpole_test_options"),
        Choice::Last(Phase::Pretrain),
        None,
    )
    .unwrap();
    assert!(pretrain.episode().length > 0);
}

/// A copy of the log at `from` in `to`, each message's data passed through `edit` (`None`
/// drops the message), the `iil.config` record kept if `config`.
fn rewrite(
    from: &Path,
    to: &Path,
    config: bool,
    mut edit: impl FnMut(&str, &[u8]) -> Option<Vec<u8>>,
) {
    let out = BufWriter::new(File::create(to).unwrap());
    let mut writer = write_options().create(NoSeek::new(out)).unwrap();
    scan(BufReader::new(File::open(from).unwrap()), |item| {
        match item {
            Item::Message(mut m) => {
                if let Some(data) = edit(&m.channel.topic, &m.data) {
                    m.data = Cow::Owned(data);
                    writer.write(&m)?;
                }
            }
            Item::Metadata(m) if config || m.name != CONFIG_METADATA => {
                writer.write_metadata(&m)?
            }
            Item::Attachment(a) => writer.attach(&a)?,
            _ => {}
        }
        Ok(())
    })
    .unwrap();
    writer.finish().unwrap();
}

/// `f` with the executed action of the transition at `at` changed to the other CartPole push.
fn tamper_action(data: &[u8], at: StepIndex) -> Vec<u8> {
    let mut t: Transition = serde_json::from_slice(data).unwrap();
    if (t.phase, t.episode, t.step) == (at.phase, at.episode, at.step) {
        let Action::Discrete(k) = t.executed else {
            panic!("CartPole's actions are discrete")
        };
        t.executed = Action::Discrete(1 - k);
    }
    serde_json::to_vec(&t).unwrap()
}

fn not_replayable(result: Result<Vec<Image>, ReplayError>) -> (Option<StepIndex>, String) {
    match result {
        Err(ReplayError::NotReplayable { at, reason }) => (at, reason),
        Err(e) => panic!("another error: {e}"),
        Ok(f) => panic!("{} frames of a log that cannot be replayed", f.len()),
    }
}

#[test]
fn a_tampered_log_is_refused_at_the_step_it_parts_from_the_env() {
    let out = dir("render-tampered");
    let tampered = out.join("tampered.mcap");
    let changed = StepIndex {
        phase: Phase::Train,
        episode: 1,
        step: 5,
    };
    rewrite(log("cartpole"), &tampered, true, |topic, data| {
        Some(match topic {
            "/iil/transition" => tamper_action(data, changed),
            _ => data.to_vec(),
        })
    });
    // Train episode 0 is before the change: it replays. Episode 1 does not, from the step
    // after the changed action (whose observation the other push changed).
    assert_eq!(
        frames(&tampered, Choice::Episode(Phase::Train, 0), None)
            .unwrap()
            .len(),
        frames(log("cartpole"), Choice::Episode(Phase::Train, 0), None)
            .unwrap()
            .len()
    );
    let (at, reason) = not_replayable(frames(&tampered, Choice::Last(Phase::Test), None));
    let next = StepIndex { step: 6, ..changed };
    assert_eq!(at, Some(next), "{reason}");
    assert!(reason.contains("observation"), "{reason}");
    // The command says so, with its own exit status, and writes no video.
    let video = out.join("tampered.gif");
    let o = iil_teach(&[
        "render",
        tampered.to_str().unwrap(),
        "--phase",
        "test",
        "-o",
        video.to_str().unwrap(),
    ]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("cannot be replayed exactly") && stderr.contains("train episode 1, step 6"),
        "{stderr}"
    );
    assert!(!video.exists());

    // An image observation is checked on /iil/camera: one changed pixel of the KUKA camera's
    // fifth image (the observation of training episode 0's step 4) is refused there.
    let camera = out.join("camera.mcap");
    let mut images = 0;
    rewrite(log("kuka"), &camera, true, |topic, data| {
        let mut data = data.to_vec();
        if topic == "/iil/camera" {
            images += 1;
            if images == 5 {
                let mut image: RawImage = serde_json::from_slice(&data).unwrap();
                let c = if image.data.starts_with('A') {
                    "B"
                } else {
                    "A"
                };
                image.data.replace_range(0..1, c);
                data = serde_json::to_vec(&image).unwrap();
            }
        }
        Some(data)
    });
    let (at, reason) = not_replayable(frames(&camera, Choice::Last(Phase::Train), None));
    let step4 = StepIndex {
        phase: Phase::Train,
        episode: 0,
        step: 4,
    };
    assert_eq!(at, Some(step4), "{reason}");
    assert!(reason.contains("camera image"), "{reason}");

    // Without its config there is no env to replay.
    let bare = out.join("bare.mcap");
    rewrite(log("cartpole"), &bare, false, |_, data| Some(data.to_vec()));
    let (at, reason) = not_replayable(frames(&bare, Choice::Last(Phase::Train), None));
    assert!(at.is_none() && reason.contains("iil.config"), "{reason}");
}

#[test]
fn a_resumed_sessions_log_is_refused() {
    let out = dir("render-resumed");
    let socket = out.join("r.sock");
    let run = resolve("episodes = 3\neval_episodes = 1\ntest_episodes = 1\n", &out);
    let path = run.log_path.clone();
    // Checkpoint at training episode 1's first step and stop; then resume into a new log.
    let daemon = serve(run.clone(), &socket, Clock::Lockstep, None);
    Client::connect(&socket).checkpoint_at_train_episode(1);
    daemon.join().unwrap().unwrap();
    // The first log, stopped in training episode 1, is a run from its start: it replays.
    let stopped = Replay::open(&path, Choice::Last(Phase::Train), None).unwrap();
    assert_eq!(stopped.episode().episode, 1);
    let shown = frames(&path, Choice::Last(Phase::Train), None).unwrap();
    assert_eq!(shown.len() as u64, stopped.episode().length + 1);
    let daemon = serve(run, &socket, Clock::Lockstep, Some(path.clone()));
    Client::connect(&socket).step_to_the_end();
    let resumed = daemon.join().unwrap().unwrap().log_path;
    let (at, reason) = not_replayable(frames(&resumed, Choice::Last(Phase::Train), None));
    assert_eq!(
        at.map(|a| (a.phase, a.episode, a.step)),
        Some((Phase::Train, 2, 0))
    );
    assert!(reason.contains("resumed session"), "{reason}");
}

#[test]
fn gif_and_webp_videos_decode_to_the_episodes_frames() {
    let out = dir("render-videos");
    for name in ["cartpole", "kuka"] {
        let expected = frames(log(name), Choice::Last(Phase::Train), None).unwrap();
        let (w, h) = (expected[0].width, expected[0].height);
        for format in ["gif", "webp"] {
            let video = out.join(format!("{name}.{format}"));
            let o = iil_teach(&[
                "render",
                log(name).to_str().unwrap(),
                "-o",
                video.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", text(&o.stderr));
            let stdout = text(&o.stdout);
            assert!(
                stdout.contains(&format!("{} frames", expected.len())),
                "{stdout}"
            );
            let decoded = match format {
                "gif" => gif_frames(&video),
                _ => webp_frames(&video),
            };
            assert_eq!(decoded.len(), expected.len(), "{name}.{format}");
            assert!(decoded.iter().all(|f| (f.width, f.height) == (w, h)));
            if format == "webp" {
                // Lossless: every pixel of every frame.
                assert!(decoded.iter().zip(&expected).all(|(d, e)| d.rgb == e.rgb));
            }
        }
        // A video is not written over without --force.
        let video = out.join(format!("{name}.gif"));
        let o = iil_teach(&[
            "render",
            log(name).to_str().unwrap(),
            "-o",
            video.to_str().unwrap(),
        ]);
        assert!(!o.status.success() && text(&o.stderr).contains("--force"));
    }
    // --solved: the training episode whose evaluation first reached the threshold.
    let evaluations: Vec<(u64, EvaluationSummary)> = topic(log("cartpole"), "/iil/evaluation");
    let solved = evaluations
        .iter()
        .find(|(_, e)| e.solved)
        .unwrap()
        .1
        .after_episode;
    let video = out.join("solved.gif");
    let o = iil_teach(&[
        "render",
        log("cartpole").to_str().unwrap(),
        "--solved",
        "-o",
        video.to_str().unwrap(),
    ]);
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains(&format!("train episode {solved} of CartPole-v0")),
        "{stdout}"
    );
    let o = iil_teach(&[
        "render",
        log("cartpole").to_str().unwrap(),
        "--episode",
        "7",
        "-o",
        "x.gif",
    ]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("no finished train episode 7 (2 train episodes"),
        "{stderr}"
    );
    let o = iil_teach(&["render", log("cartpole").to_str().unwrap(), "-o", "x.avi"]);
    assert!(text(&o.stderr).contains(".mp4, .gif or .webp"));
}

/// A decoded frame of `channels` bytes a pixel (RGB or RGBA) as an RGB image.
fn rgb(width: usize, height: usize, pixels: &[u8], channels: usize) -> Image {
    let rgb = pixels
        .chunks_exact(channels)
        .flat_map(|p| [p[0], p[1], p[2]]);
    Image {
        width,
        height,
        rgb: rgb.collect(),
    }
}

fn gif_frames(path: &Path) -> Vec<Image> {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(File::open(path).unwrap()).unwrap();
    let mut frames = Vec::new();
    while let Some(f) = decoder.read_next_frame().unwrap() {
        frames.push(rgb(f.width as usize, f.height as usize, &f.buffer, 4));
    }
    frames
}

fn webp_frames(path: &Path) -> Vec<Image> {
    let mut decoder =
        image_webp::WebPDecoder::new(BufReader::new(File::open(path).unwrap())).unwrap();
    assert!(decoder.is_animated());
    let (w, h) = decoder.dimensions();
    let channels = if decoder.has_alpha() { 4 } else { 3 };
    (0..decoder.num_frames())
        .map(|_| {
            let mut buf = vec![0; w as usize * h as usize * channels];
            decoder.read_frame(&mut buf).unwrap();
            rgb(w as usize, h as usize, &buf, channels)
        })
        .collect()
}

/// The teacher's feedback at `t` moves the action: a discrete correction or intervention
/// that pushes (not the lander's "do nothing"), a box correction with a non-zero component.
fn pushes(t: &Transition) -> bool {
    match &t.feedback {
        Some(AppliedFeedback::ActionCorrection { h, .. }) => match t.proposed {
            Action::Discrete(_) => true,
            Action::Continuous(_) => h.iter().any(|v| v.is_some_and(|v| v != 0.0)),
        },
        Some(AppliedFeedback::Intervention { action, .. }) => *action != Action::Discrete(0),
        Some(AppliedFeedback::StateCorrection { .. }) | None => false,
    }
}

#[test]
fn the_correction_arrow_shows_on_the_steps_with_feedback_only() {
    let is_correction = |p: &[u8]| p == [CORRECTION.0, CORRECTION.1, CORRECTION.2];
    // Envs whose bodies stay in view (the landers start at the top edge of their picture, half
    // out of it, as Gymnasium draws them): corrections of a discrete and of a box action, and
    // interventions.
    for name in ["cartpole", "cartpole_hgdagger", "reacher"] {
        let path = log(name);
        let episode: Vec<Transition> = transitions(path)
            .0
            .into_iter()
            .filter(|t| t.phase == Phase::Train && t.episode == 0)
            .collect();
        let shown = frames(path, Choice::Episode(Phase::Train, 0), None).unwrap();
        let magenta = |step: usize| {
            shown[step]
                .rgb
                .chunks_exact(3)
                .filter(|p| is_correction(p))
                .count()
        };
        let with: Vec<usize> = (0..episode.len())
            .filter(|&s| pushes(&episode[s]))
            .collect();
        let without: Vec<usize> = (0..episode.len())
            .filter(|&s| episode[s].feedback.is_none())
            .collect();
        assert!(
            !with.is_empty() && !without.is_empty(),
            "{name}: {} {}",
            with.len(),
            without.len()
        );
        for s in with {
            assert!(magenta(s) > 50, "{name} step {s}: {} pixels", magenta(s));
        }
        for s in without {
            assert_eq!(magenta(s), 0, "{name} step {s}");
        }
        // The last frame, after the last step, has no step to correct.
        assert_eq!(magenta(episode.len()), 0, "{name}");
    }
}

/// The program `name` on PATH.
fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

#[test]
fn mp4_goes_through_ffmpeg_when_it_is_installed() {
    let out = dir("render-mp4");
    let video = out.join("cartpole.mp4");
    let render = || {
        iil_teach(&[
            "render",
            log("cartpole").to_str().unwrap(),
            "-o",
            video.to_str().unwrap(),
            "--size",
            "300x201",
        ])
    };
    let Some(ffprobe) = on_path("ffprobe").filter(|_| on_path("ffmpeg").is_some()) else {
        eprintln!(
            "skipped: ffmpeg is not on PATH (Debian: apt-get install ffmpeg); the message without it:"
        );
        let o = render();
        let stderr = text(&o.stderr);
        eprintln!("{stderr}");
        assert!(!o.status.success() && stderr.contains("ffmpeg") && stderr.contains(".gif"));
        return;
    };
    let o = render();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let expected = Replay::open(log("cartpole"), Choice::Last(Phase::Train), None)
        .unwrap()
        .episode()
        .length
        + 1;
    let probe = Command::new(ffprobe)
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height",
            "-of",
            "csv=p=0",
        ])
        .arg(&video)
        .output()
        .unwrap();
    // An odd height is padded to an even one for yuv420p.
    assert_eq!(text(&probe.stdout).trim(), format!("300,202,{expected}"));
}

#[test]
fn mcap_output_keeps_the_log_and_adds_the_frames_for_foxglove() {
    let out = dir("render-foxglove");
    let with_frames = out.join("lander.mcap");
    let log = log("lander_continuous");
    let expected = frames(log, Choice::Last(Phase::Train), None).unwrap();
    let o = iil_teach(&[
        "render",
        log.to_str().unwrap(),
        "--mcap",
        with_frames.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // Every message of the log is there, unchanged, beside the frames.
    let messages = |path: &Path| {
        let mut out = Vec::new();
        scan(BufReader::new(File::open(path).unwrap()), |item| {
            if let Item::Message(m) = item {
                out.push((m.channel.topic.clone(), m.log_time, m.data.to_vec()));
            }
            Ok(())
        })
        .unwrap();
        out
    };
    let (original, copied) = (messages(log), messages(&with_frames));
    let (pictures, rest): (Vec<_>, Vec<_>) = copied
        .into_iter()
        .partition(|(topic, _, _)| topic == "/iil/render");
    assert_eq!(rest, original);
    assert_eq!(
        pictures.len(),
        expected.len(),
        "a frame per state of the episode"
    );
    // The frames are at the episode's steps' times and decode to the replayed frames.
    let steps: Vec<u64> = transitions(log)
        .0
        .iter()
        .zip(topic::<serde_json::Value>(log, "/iil/transition"))
        .filter(|(t, _)| t.phase == Phase::Train && t.episode == 1)
        .map(|(_, (time, _))| time)
        .collect();
    assert_eq!(pictures[0].1, steps[0]);
    assert_eq!(pictures[steps.len() - 1].1, steps[steps.len() - 1]);
    let first: serde_json::Value = serde_json::from_slice(&pictures[0].2).unwrap();
    assert_eq!(first["format"], "png");
    let png = iil_teach::log::base64_decode(first["data"].as_str().unwrap()).unwrap();
    let mut reader = png::Decoder::new(std::io::Cursor::new(png))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(&buf[..info.buffer_size()], &expected[0].rgb[..]);
}
