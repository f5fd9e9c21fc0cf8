//! A raw protocol client and log readers for the daemon's tests.
#![allow(dead_code)]

pub mod shape;

use std::io::{BufRead, BufReader, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use iil_teach::algorithm::AlgorithmName;
use iil_teach::daemon::{self, DaemonError, ServeOptions, Transport};
use iil_teach::log::{Item, ScanEnd, scan};
use iil_teach::protocol::Clock;
use iil_teach::protocol::{DaemonMessage, ObservationMessage};
use iil_teach::records::{FeedbackEvent, FeedbackSignal, Phase, Transition};
use iil_teach::run_config::{ResolvedRun, RunConfig};
use iil_teach::session::RunSummary;
use iil_teach::teacher::TeacherKind;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::thread::JoinHandle;

/// A two-episode run of `algorithm` taught by `teacher` in `env` (TIPS with a short
/// pre-training), the config of the tests over every algorithm × teacher pair.
pub fn pair_toml(env: &str, algorithm: AlgorithmName, teacher: TeacherKind) -> String {
    let tips = match algorithm {
        AlgorithmName::Tips => {
            "config = { dynamics = { pretraining_steps = 120, pretraining_iterations = 5 } }"
        }
        _ => "",
    };
    format!(
        "env = \"{env}\"\nepisodes = 2\neval_episodes = 1\ntest_episodes = 1\n\
         [algorithm]\nname = \"{algorithm}\"\n{tips}\n[teacher]\nkind = \"{teacher}\"\n\
         person = {{ dead_zone = 0.01 }}\n"
    )
}

/// A fresh directory under the test's target dir.
pub fn dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("daemon")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Waits until `path` exists (the daemon bound its socket).
pub fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// One connection to a daemon.
pub struct Client {
    reader: BufReader<UnixStream>,
    writer: UnixStream,
}

impl Client {
    pub fn connect(path: &Path) -> Client {
        wait_for(path);
        let writer = UnixStream::connect(path).unwrap();
        Client {
            reader: BufReader::new(writer.try_clone().unwrap()),
            writer,
        }
    }

    /// Sends raw bytes as one line.
    pub fn send(&mut self, line: &[u8]) {
        let mut bytes = line.to_vec();
        bytes.push(b'\n');
        // A daemon that has gone away is seen by `recv`.
        let _ = self.writer.write_all(&bytes);
    }

    /// The next message, `None` at the end of the connection.
    pub fn recv(&mut self) -> Option<DaemonMessage> {
        let mut line = String::new();
        match self.reader.read_line(&mut line) {
            Ok(0) | Err(_) => None,
            Ok(_) => Some(serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {line}"))),
        }
    }

    /// Waits at most `timeout` for a message (`None`: nothing came).
    pub fn recv_within(&mut self, timeout: Duration) -> Option<DaemonMessage> {
        self.writer.set_read_timeout(Some(timeout)).unwrap();
        self.reader
            .get_ref()
            .set_read_timeout(Some(timeout))
            .unwrap();
        let got = self.recv();
        self.reader.get_ref().set_read_timeout(None).unwrap();
        got
    }

    /// The next observation, counting the `executed` messages on the way (`None`: the end).
    pub fn next_observation(&mut self, executed: &mut u64) -> Option<ObservationMessage> {
        loop {
            match self.recv()? {
                DaemonMessage::Observation(o) => return Some(o),
                DaemonMessage::Executed(_) => *executed += 1,
                DaemonMessage::Error(e) => panic!("unexpected error reply: {e}"),
                _ => {}
            }
        }
    }

    /// Steps the session (without feedback) to training episode `episode`'s first step,
    /// checkpoints it there and shuts it down, reading the daemon's messages to its end.
    pub fn checkpoint_at_train_episode(&mut self, episode: u64) {
        let mut executed = 0;
        loop {
            let o = self.next_observation(&mut executed).unwrap();
            if o.phase == Phase::Train && o.step == 0 && o.episode == episode {
                self.send(br#"{"type":"checkpoint"}"#);
                self.send(br#"{"type":"shutdown"}"#);
                break;
            }
            self.send(format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes());
        }
        while self.recv().is_some() {}
    }

    /// Answers every observation with `step` until the daemon closes; returns the number of
    /// `executed` messages.
    pub fn step_to_the_end(&mut self) -> u64 {
        let mut executed = 0;
        while let Some(o) = self.next_observation(&mut executed) {
            self.send(format!(r#"{{"type":"step","step":{}}}"#, o.step).as_bytes());
        }
        executed
    }
}

/// Every transition of a log, and how the scan ended.
pub fn transitions(path: &Path) -> (Vec<Transition>, ScanEnd) {
    let mut out = Vec::new();
    let file = std::fs::File::open(path).unwrap();
    let end = scan(BufReader::new(file), |item| {
        if let Item::Message(m) = item
            && m.channel.topic == "/iil/transition"
        {
            out.push(serde_json::from_slice(&m.data).unwrap());
        }
        Ok(())
    })
    .unwrap();
    (out, end)
}

/// The names of a log's attachments, in order.
pub fn attachments(path: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let file = std::fs::File::open(path).unwrap();
    scan(BufReader::new(file), |item| {
        if let Item::Attachment(a) = item {
            out.push(a.name.clone());
        }
        Ok(())
    })
    .unwrap();
    out
}

/// `toml` resolved with its log in `out`.
pub fn resolve(toml: &str, out: &Path) -> ResolvedRun {
    let mut config = RunConfig::from_toml(toml).unwrap();
    config.out_dir = out.to_path_buf();
    config.resolve().unwrap()
}

/// The daemon serving `run` on `socket` in a thread of its own.
pub fn serve(
    run: ResolvedRun,
    socket: &Path,
    clock: Clock,
    resume: Option<PathBuf>,
) -> JoinHandle<Result<RunSummary, DaemonError>> {
    let options = ServeOptions {
        transport: Transport::Socket(socket.to_path_buf()),
        clock,
        resume,
        watch: Vec::new(),
    };
    let stop = Arc::new(AtomicBool::new(false));
    std::thread::spawn(move || daemon::serve(run, &options, stop))
}

/// The steps named by a log's correction and intervention events, per training episode. An
/// event logged at global step g is for transition g (its step), or, at a tick after an
/// episode's end, for the episode of transition g − 1.
pub fn feedback_steps(path: &Path) -> Vec<Vec<u64>> {
    let (steps, _) = transitions(path);
    let mut out: Vec<Vec<u64>> = Vec::new();
    for (_, event) in topic::<FeedbackEvent>(path, "/iil/feedback") {
        let step = match event.signal {
            FeedbackSignal::Correction { step, .. } | FeedbackSignal::Intervention { step, .. } => {
                step
            }
            FeedbackSignal::Key { .. } => continue,
        };
        let g = event.global_step as usize;
        let at = match steps.get(g) {
            Some(t) if t.phase == Phase::Train && t.step == step => t,
            _ => &steps[g - 1],
        };
        let episode = at.episode as usize;
        if out.len() <= episode {
            out.resize(episode + 1, Vec::new());
        }
        out[episode].push(step);
    }
    out
}

/// Every message on `topic` of the log at `path` as (log time, record), in file order.
pub fn topic<T: serde::de::DeserializeOwned>(path: &Path, topic: &str) -> Vec<(u64, T)> {
    let mut out = Vec::new();
    let file = std::fs::File::open(path).unwrap();
    scan(BufReader::new(file), |item| {
        if let Item::Message(m) = item
            && m.channel.topic == topic
        {
            out.push((m.log_time, serde_json::from_slice(&m.data).unwrap()));
        }
        Ok(())
    })
    .unwrap();
    out
}

/// The `iil-teach` binary run with `args`, its output captured.
pub fn iil_teach(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_iil-teach"))
        .args(args)
        .output()
        .unwrap()
}

/// A command's output as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The flags of a short run: two training episodes, each with one evaluation episode, and
/// one test episode.
pub const TWO_EPISODES: [&str; 6] = [
    "--episodes",
    "2",
    "--eval-episodes",
    "1",
    "--test-episodes",
    "1",
];

/// The flags of a short served or in-process run: one episode of each phase.
pub const ONE_EPISODE_EACH: [&str; 6] = [
    "--episodes",
    "1",
    "--eval-episodes",
    "1",
    "--test-episodes",
    "1",
];
