//! Damaged logs: `recover`, `inspect` and the scan skip a damaged chunk, name it, and keep
//! everything intact before and after it (the final agent attachment too); no mutation of a log
//! (flipped bytes, cuts, huge lengths, spliced garbage) makes them panic or hang.

mod common;

use std::{
    io::Cursor,
    sync::mpsc::{self, RecvTimeoutError},
    time::{Duration, Instant},
};

use common::{Gen, Msg, messages, msg};
use iil_teach::{
    contract::LogError,
    log::{AGENT_ATTACHMENT, Damage, inspect_reader, recover_to, scan},
    run_config::RunConfig,
    session::Session,
};
use mcap::{Summary, records::ChunkIndex};

/// The log of a real CartPole run (D-COACH taught by the oracle) of `episodes` training
/// episodes, each followed by two evaluation episodes, and two test episodes.
fn cartpole_log(episodes: u32) -> Vec<u8> {
    let toml = format!("episodes = {episodes}\neval_episodes = 2\ntest_episodes = 2\nseed = 5\n");
    let run = RunConfig::from_toml(&toml).unwrap().resolve().unwrap();
    let path = run.log_path.clone();
    Session::scripted(run, Vec::new(), &path)
        .unwrap()
        .run()
        .unwrap()
        .1
}

/// A finished log's summary, its messages, and the messages of each of its chunks.
fn read_back(bytes: &[u8]) -> (Summary, Vec<Msg>, Vec<Vec<Msg>>) {
    let summary = Summary::read(bytes).unwrap().unwrap();
    let chunks: Vec<Vec<Msg>> = summary
        .chunk_indexes
        .iter()
        .map(|index| {
            let chunk = summary.stream_chunk(bytes, index).unwrap();
            chunk.map(|m| msg(m.unwrap())).collect()
        })
        .collect();
    let full = messages(bytes);
    assert_eq!(
        chunks.concat(),
        full,
        "the chunks hold the messages in file order"
    );
    (summary, full, chunks)
}

/// The names of a finished file's attachments.
fn attachment_names(bytes: &[u8]) -> Vec<String> {
    let summary = Summary::read(bytes).unwrap().unwrap();
    summary
        .attachment_indexes
        .iter()
        .map(|a| a.name.clone())
        .collect()
}

/// Overwrites the length field of the record at `at`.
fn set_length(bytes: &mut [u8], at: u64, length: u64) {
    let at = at as usize + 1;
    bytes[at..at + 8].copy_from_slice(&length.to_le_bytes());
}

/// The length field of the record at `at`.
fn length_of(bytes: &[u8], at: u64) -> u64 {
    let at = at as usize + 1;
    u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())
}

#[test]
fn a_damaged_chunk_at_a_tenth_of_a_cartpole_log_loses_only_its_messages() {
    let bytes = cartpole_log(12);
    let (summary, _, chunks) = read_back(&bytes);
    // The chunk under the byte at 10 % of the file.
    let tenth = bytes.len() as u64 / 10;
    let (k, chunk): (usize, &ChunkIndex) = summary
        .chunk_indexes
        .iter()
        .enumerate()
        .find(|(_, c)| c.chunk_start_offset + c.chunk_length > tenth)
        .unwrap();
    assert!(
        k > 0 && k + 10 < chunks.len() && !chunks[k].is_empty(),
        "{k}"
    );
    let kept: Vec<Msg> = [&chunks[..k], &chunks[k + 1..]].concat().concat();
    let start = chunk.chunk_start_offset;
    let end = start + chunk.chunk_length;
    let length = length_of(&bytes, start);
    type Damaging = Box<dyn Fn(&mut Vec<u8>)>;
    let damages: [(&str, Damaging); 4] = [
        (
            "a byte flipped at 10 %",
            Box::new(move |b| {
                // Inside the compressed records (the chunk's header ends well before).
                let at = (tenth.max(start + 80)).min(end - 1) as usize;
                b[at] ^= 0x10;
            }),
        ),
        (
            "a huge length",
            Box::new(move |b| set_length(b, start, 1 << 40)),
        ),
        (
            "a length 1000 too long",
            Box::new(move |b| set_length(b, start, length + 1000)),
        ),
        (
            "a length 100 too short",
            Box::new(move |b| set_length(b, start, length - 100)),
        ),
    ];
    for (what, damage) in damages {
        let mut damaged = bytes.clone();
        damage(&mut damaged);
        let (recovery, out) = recover_to(Cursor::new(&damaged), Vec::new()).unwrap();
        let got = messages(&out);
        assert_eq!(got.len(), kept.len(), "{what}: messages kept");
        assert!(got == kept, "{what}: not the messages of the other chunks");
        assert_eq!(recovery.messages, kept.len() as u64, "{what}");
        assert_eq!(
            attachment_names(&out),
            attachment_names(&bytes),
            "{what}: the attachments"
        );
        assert!(attachment_names(&out).contains(&AGENT_ATTACHMENT.to_string()));
        let expected = Damage {
            record: format!("chunk {k}"),
            start,
            end,
            reason: recovery.end.damaged[0].reason.clone(),
        };
        assert_eq!(recovery.end.damaged, [expected], "{what}");
        assert!(
            recovery.end.complete && recovery.end.stopped.is_none(),
            "{what}"
        );
        assert_eq!(recovery.end.chunks, chunks.len() as u64 - 1);

        let inspection = inspect_reader(damaged.as_slice()).unwrap();
        assert_eq!(inspection.damaged, recovery.end.damaged, "{what}");
        assert!(inspection.complete);
        let counted: u64 = inspection.channels.values().sum();
        assert_eq!(counted, kept.len() as u64, "{what}");
        let shown = inspection.to_string();
        assert!(
            shown.contains(&format!("damaged:      chunk {k} at bytes {start}..{end}")),
            "{what}: {shown}"
        );
    }
}

/// How many cases the mutation test runs, and how long they may take together.
const MUTATIONS: u64 = 600;
const MUTATION_BUDGET: Duration = Duration::from_secs(40);

/// One way of damaging a log.
#[derive(Debug)]
enum Mutation {
    /// The byte at an offset xored with a non-zero mask.
    Flip { at: usize, mask: u8 },
    /// The file cut to its first `keep` bytes.
    Cut { keep: usize },
    /// The length field of the record at `at` overwritten.
    Length { at: u64, length: u64 },
    /// Garbage inserted at an offset (starting like a chunk record now and then).
    Splice { at: usize, garbage: Vec<u8> },
}

impl Mutation {
    /// The `case`-th mutation of a file of `len` bytes whose records start at `starts`.
    fn new(g: &mut Gen, case: u64, len: usize, starts: &[u64]) -> Self {
        let below = |g: &mut Gen, n: usize| (g.next() % n as u64) as usize;
        match case % 4 {
            0 => Mutation::Flip {
                at: below(g, len),
                mask: 1 + below(g, 255) as u8,
            },
            1 => Mutation::Cut {
                keep: below(g, len),
            },
            2 => Mutation::Length {
                at: starts[below(g, starts.len())],
                length: match g.next() % 3 {
                    0 => u64::MAX - (g.next() % 1000),
                    1 => (1 << 28) + g.next() % (1 << 40),
                    _ => g.next() % (len as u64 * 2),
                },
            },
            _ => {
                let mut garbage: Vec<u8> =
                    (0..1 + below(g, 2000)).map(|_| g.next() as u8).collect();
                if g.next().is_multiple_of(2) && garbage.len() > 9 {
                    garbage[0] = 0x06;
                    garbage[1..9].copy_from_slice(&(g.next() % 4096).to_le_bytes());
                }
                Mutation::Splice {
                    at: below(g, len),
                    garbage,
                }
            }
        }
    }

    fn apply(&self, bytes: &[u8]) -> Vec<u8> {
        let mut out = bytes.to_vec();
        match self {
            Mutation::Flip { at, mask } => out[*at] ^= mask,
            Mutation::Cut { keep } => out.truncate(*keep),
            Mutation::Length { at, length } => set_length(&mut out, *at, *length),
            Mutation::Splice { at, garbage } => {
                out.splice(at..at, garbage.iter().copied());
            }
        }
        out
    }
}

/// True if `part` is `whole` with some items left out.
fn is_subsequence(part: &[Msg], whole: &[Msg]) -> bool {
    let mut whole = whole.iter();
    part.iter().all(|m| whole.any(|w| w == m))
}

/// Recover, inspect and scan `mutated`; they must agree, and what `recover` keeps must be
/// messages of the original, in order. Returns the messages kept.
fn check_mutated(mutated: &[u8], full: &[Msg], what: &str) -> Option<usize> {
    let (recovery, out) = match recover_to(Cursor::new(mutated), Vec::new()) {
        Ok(recovered) => recovered,
        // Damage in the magic or the header: not an MCAP file.
        Err(LogError::NotMcap(_)) => {
            assert!(inspect_reader(mutated).is_err(), "{what}");
            return None;
        }
        Err(e) => panic!("{what}: {e}"),
    };
    let got = messages(&out);
    assert_eq!(got.len() as u64, recovery.messages, "{what}");
    assert!(
        is_subsequence(&got, full),
        "{what}: kept a message not in the log"
    );
    let inspection = inspect_reader(mutated).unwrap();
    assert_eq!(inspection.damaged, recovery.end.damaged, "{what}");
    assert_eq!(inspection.channels.values().sum::<u64>(), recovery.messages);
    let mut scanned = 0;
    let end = scan(mutated, |_| {
        scanned += 1;
        Ok(())
    })
    .unwrap();
    assert_eq!(end, recovery.end, "{what}");
    assert!(scanned as u64 >= recovery.messages, "{what}");
    Some(got.len())
}

#[test]
fn no_mutated_log_makes_recover_inspect_or_scan_panic_or_hang() {
    let bytes = cartpole_log(3);
    let (summary, full, chunks) = read_back(&bytes);
    let largest_chunk = chunks.iter().map(Vec::len).max().unwrap();
    // The channels are defined in the first chunk: damage there loses the messages after it.
    let first_chunk = &summary.chunk_indexes[0];
    let channels_end = (first_chunk.chunk_start_offset + first_chunk.chunk_length) as usize;
    // Record starts: chunks, their message indexes, attachments, metadata.
    let mut starts: Vec<u64> = summary
        .chunk_indexes
        .iter()
        .flat_map(|c| [c.chunk_start_offset, c.chunk_start_offset + c.chunk_length])
        .collect();
    starts.extend(summary.attachment_indexes.iter().map(|a| a.offset));
    starts.extend(summary.metadata_indexes.iter().map(|m| m.offset));

    let size = bytes.len();
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let mut g = Gen(14);
        for case in 0..MUTATIONS {
            let mutation = Mutation::new(&mut g, case, bytes.len(), &starts);
            let what = format!("case {case}: {mutation:?}");
            tx.send(what.clone()).unwrap();
            let kept = check_mutated(&mutation.apply(&bytes), &full, &what);
            if let (Mutation::Flip { at, .. }, Some(kept)) = (&mutation, kept)
                && *at >= channels_end
            {
                // One flipped byte damages one record: at most one chunk's messages are lost.
                assert!(kept + largest_chunk >= full.len(), "{what}: kept {kept}");
            }
        }
    });
    let started = Instant::now();
    let mut last = String::new();
    loop {
        let left = MUTATION_BUDGET.saturating_sub(started.elapsed());
        match rx.recv_timeout(left) {
            Ok(what) => last = what,
            Err(RecvTimeoutError::Disconnected) => break,
            Err(RecvTimeoutError::Timeout) => {
                panic!("{MUTATIONS} mutations took over {MUTATION_BUDGET:?}; at {last}")
            }
        }
    }
    if let Err(panic) = worker.join() {
        std::panic::resume_unwind(panic);
    }
    eprintln!(
        "{MUTATIONS} mutated logs of {size} bytes in {:?}",
        started.elapsed()
    );
}
