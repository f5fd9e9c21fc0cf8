//! End to end: `iil-teach tui` in a tmux session, connected to a real `iil-teach serve
//! --socket` daemon, typed at with `tmux send-keys`: started with Enter, it produces the key
//! events the daemon logs on `/iil/feedback` and the keyboard feedback on `/iil/transition`
//! (realtime clock); started by its countdown, it shows the run's summary at the end until a
//! key is pressed (lockstep). Skipped, with the reason printed, where tmux is not installed.

use std::{
    fs::File,
    path::{Path, PathBuf},
    process::{Child, Command, Stdio},
    thread,
    time::{Duration, Instant},
};

use iil_envs::Key;
use iil_teach::{
    keys::{KeyEvent, KeyInput},
    log::{Item, scan},
    records::{FeedbackEvent, FeedbackSignal, FeedbackSource, Transition},
};

const BIN: &str = env!("CARGO_BIN_EXE_iil-teach");

fn tmux_available() -> bool {
    Command::new("tmux")
        .arg("-V")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// A tmux server of its own (`-L`), killed when dropped.
struct Tmux {
    server: String,
}

impl Tmux {
    fn run(&self, args: &[&str]) -> String {
        let out = Command::new("tmux")
            .arg("-L")
            .arg(&self.server)
            .args(args)
            .output()
            .expect("running tmux");
        assert!(
            out.status.success(),
            "tmux {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn screen(&self) -> String {
        self.run(&["capture-pane", "-p", "-t", "tui"])
    }

    /// Waits until the screen contains `text`.
    fn wait_for(&self, text: &str, timeout: Duration) -> String {
        let start = Instant::now();
        loop {
            let screen = self.screen();
            if screen.contains(text) {
                return screen;
            }
            assert!(
                start.elapsed() < timeout,
                "{text:?} never appeared; the screen:\n{screen}"
            );
            thread::sleep(Duration::from_millis(20));
        }
    }
}

/// The step of the screen's title if it shows a training episode.
fn train_step(screen: &str) -> Option<u64> {
    let (_, rest) = screen.split_once("· train episode ")?;
    let (_, rest) = rest.split_once(" · step ")?;
    rest.split_whitespace().next()?.parse().ok()
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["-L", &self.server, "kill-server"])
            .stderr(Stdio::null())
            .status();
    }
}

/// Kills the daemon if the test fails before it exits.
struct Daemon(Child);

impl Drop for Daemon {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn wait_exit(daemon: &mut Daemon, timeout: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = daemon.0.try_wait().expect("waiting for the daemon") {
            return status;
        }
        assert!(
            start.elapsed() < timeout,
            "the daemon did not exit after shutdown"
        );
        thread::sleep(Duration::from_millis(50));
    }
}

fn wait_path(path: &Path, timeout: Duration) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed() < timeout,
            "{} never appeared",
            path.display()
        );
        thread::sleep(Duration::from_millis(50));
    }
}

/// The keyboard events of `/iil/feedback` and the transitions of `/iil/transition`.
fn read_log(path: &Path) -> (Vec<(KeyInput, KeyEvent)>, Vec<Transition>) {
    let mut keys = Vec::new();
    let mut transitions = Vec::new();
    let file = File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let end = scan(file, |item| {
        if let Item::Message(m) = item {
            match m.channel.topic.as_str() {
                "/iil/feedback" => {
                    let event: FeedbackEvent = serde_json::from_slice(&m.data).unwrap();
                    if let (FeedbackSource::Keyboard, FeedbackSignal::Key { key, event }) =
                        (event.source, event.signal)
                    {
                        keys.push((key, event));
                    }
                }
                "/iil/transition" => transitions.push(serde_json::from_slice(&m.data).unwrap()),
                _ => {}
            }
        }
        Ok(())
    })
    .unwrap();
    assert!(end.complete, "the log was not closed cleanly: {end:?}");
    (keys, transitions)
}

/// A daemon (realtime clock, CartPole-v0 and the run options `serve`, logging to
/// `tui-tmux.mcap` in a fresh directory) and `iil-teach tui --connect` with `client` in a
/// 100 × 30 tmux pane; `None`, said, where tmux is not installed.
struct Taught {
    dir: PathBuf,
    daemon: Daemon,
    tmux: Tmux,
}

fn teach(name: &str, serve: &[&str], client: &str) -> Option<Taught> {
    if !tmux_available() {
        println!("skipped: tmux is not installed (apt-get install tmux)");
        return None;
    }
    let dir =
        PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let socket = dir.join("daemon.sock");
    let daemon = Command::new(BIN)
        .args(["serve", "--socket"])
        .arg(&socket)
        .args(serve)
        .args(["--test-episodes", "0"])
        .arg("--out")
        .arg(&dir)
        .args(["--name", "tui-tmux"])
        .stdout(Stdio::null())
        .stderr(File::create(dir.join("serve.err")).unwrap())
        .spawn()
        .expect("starting the daemon");
    let daemon = Daemon(daemon);
    wait_path(&socket, Duration::from_secs(20));
    let tmux = Tmux {
        server: format!("iil-{name}-{}", std::process::id()),
    };
    // The shell keeps the pane open after the client exits, to read its last words.
    let command = format!(
        "{BIN} tui --connect {} --releases timeout {client}; sleep 60",
        socket.display()
    );
    tmux.run(&[
        "new-session",
        "-d",
        "-s",
        "tui",
        "-x",
        "100",
        "-y",
        "30",
        &command,
    ]);
    Some(Taught { dir, daemon, tmux })
}

#[test]
fn tui_in_tmux_sends_keys_the_daemon_logs() {
    // Enough training episodes (each followed by one evaluation episode) to outlast the test.
    let serve = ["--hz", "50", "--episodes", "500", "--eval-episodes", "1"];
    let Some(Taught {
        dir,
        mut daemon,
        tmux,
    }) = teach("tui-tmux", &serve, "")
    else {
        return;
    };
    let screen = tmux.wait_for("CartPole-v0 · train episode", Duration::from_secs(20));
    assert!(
        screen
            .chars()
            .any(|c| ('\u{2801}'..='\u{28ff}').contains(&c)),
        "no drawing:\n{screen}"
    );
    assert!(screen.contains("← left  → right"), "{screen}");

    // The client starts each training episode itself: the daemon shows its first step and
    // waits. Enter starts it and ← is tapped at once (an untrained cart-pole falls in 8
    // steps or more, its evaluation episodes have no teacher); then → typed ten times at
    // once (key repeat): a tap, then a hold.
    let screen = tmux.wait_for(
        "training episode 0 is ready: Enter starts it",
        Duration::from_secs(20),
    );
    assert_eq!(train_step(&screen), Some(0), "{screen}");
    tmux.run(&["send-keys", "-t", "tui", "Enter", "Left"]);
    thread::sleep(Duration::from_millis(200));
    tmux.run(&["send-keys", "-t", "tui", "-N", "10", "Right"]);
    // The hold ends 120 ms (the repeat gap) after the last repeat.
    thread::sleep(Duration::from_millis(500));
    let screen = tmux.wait_for("held: -", Duration::from_secs(5));
    assert!(!screen.contains("has no meaning"), "{screen}");
    // `q`: the client releases its keys and asks the daemon to shut the session down.
    tmux.run(&["send-keys", "-t", "tui", "q"]);
    let status = wait_exit(&mut daemon, Duration::from_secs(30));
    let err = std::fs::read_to_string(dir.join("serve.err")).unwrap_or_default();
    assert!(status.success(), "daemon: {status}\n{err}");

    let (keys, transitions) = read_log(&dir.join("tui-tmux.mcap"));
    let left = KeyInput::Feedback(Key::Left);
    let right = KeyInput::Feedback(Key::Right);
    let (press, release) = (KeyEvent::Press, KeyEvent::Release);
    // The tap of ← and the first → are press + release; the repeat holds → until it stops.
    assert_eq!(
        keys,
        vec![
            (left, press),
            (left, release),
            (right, press),
            (right, release),
            (right, press),
            (right, release)
        ],
        "{err}"
    );
    let keyboard_steps = transitions
        .iter()
        .filter(|t| {
            t.feedback
                .as_ref()
                .is_some_and(|f| serde_json::to_value(f).unwrap()["source"] == "keyboard")
        })
        .count();
    // The tap of ← came in the training episode's first steps: its tick has keyboard feedback
    // (the keys after it may fall into an evaluation episode, which has no teacher).
    assert!(
        keyboard_steps >= 1,
        "{keyboard_steps} steps with keyboard feedback"
    );
    assert!(!transitions.is_empty());
    tmux.wait_for(
        "asked the daemon to shut the session down",
        Duration::from_secs(5),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn tui_in_tmux_counts_down_and_keeps_the_summary_until_a_key() {
    let serve = ["--episodes", "1", "--eval-episodes", "1"];
    let Some(Taught {
        dir,
        mut daemon,
        tmux,
    }) = teach("tui-tmux-end", &serve, "--countdown 0.5 --hz 200")
    else {
        return;
    };
    tmux.wait_for("starts it (or by itself in", Duration::from_secs(20));
    let screen = tmux.wait_for("Press any key to leave.", Duration::from_secs(30));
    assert!(screen.contains("training episodes    1"), "{screen}");
    let status = wait_exit(&mut daemon, Duration::from_secs(30));
    assert!(status.success(), "daemon: {status}");
    // The summary waits for the person, then stays in the terminal once the screen is gone.
    thread::sleep(Duration::from_millis(300));
    assert!(tmux.screen().contains("Press any key to leave."));
    tmux.run(&["send-keys", "-t", "tui", "x"]);
    let screen = tmux.wait_for("iil-teach tui: the run is over", Duration::from_secs(5));
    assert!(
        screen.contains("test mean            - over 0 episodes"),
        "{screen}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
