//! Many clients at once over loopback, while one normal client watches the encoders (a SIP, and
//! so an encoder line, every 100 ms): 150 clients dribbling their name and lines a byte at a
//! time, 40 clients sending nothing but garbage, 1,200 connections at once (twice) with the
//! threads and memory of the process back where they were after each wave.
//!
//! The tests take one lock, so they run one after another: the server runs in this process,
//! whose threads and memory they measure. Each prints its figures (`--nocapture` shows them).
mod common;

use std::io::{ErrorKind, Write};
use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread;
use std::time::{Duration, Instant};

use common::{Raw, SIP, WAIT, encoder_tag, eventually, pioneer, server_for};
use dsh_base::lock_ignoring_poison;
use dsh_proto::jde::encode_name;
use dsh_robot_server::RobotServer;

static LOAD: Mutex<()> = Mutex::new(());

fn one_at_a_time() -> MutexGuard<'static, ()> {
    lock_ignoring_poison(&LOAD)
}

/// A number from /proc/self/status (`Threads`, `VmRSS` in kB).
fn proc_status(key: &str) -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    status
        .lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix(':'))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| panic!("no {key} in /proc/self/status"))
}

fn threads() -> u64 {
    proc_status("Threads")
}

fn rss_mib() -> f64 {
    proc_status("VmRSS") as f64 / 1024.0
}

/// What the watcher got over a window.
#[derive(Debug)]
struct Watched {
    lines: u64,
    /// Readings published in the window that the watcher did not get (gaps in the tags).
    missed: u64,
    /// SIPs the server had from the robot over the same window.
    sips: u64,
    seconds: f64,
    /// Longest wait between two encoder lines.
    max_gap: Duration,
}

impl Watched {
    fn per_second(&self) -> f64 {
        self.lines as f64 / self.seconds
    }
}

/// Reads the watcher's encoder lines for `window`, after what was already waiting.
fn watch(watcher: &mut Raw, server: &RobotServer, window: Duration) -> Watched {
    let mut last_tag = 0;
    while let Some(m) = watcher.next_of(10, Duration::from_millis(1)) {
        last_tag = encoder_tag(&m).expect("encoders");
    }
    let sips_before = server.link_stats().sips;
    let start = Instant::now();
    let deadline = start + window;
    let (mut lines, mut missed, mut last_at, mut max_gap) = (0, 0, start, Duration::ZERO);
    while let Some(m) = watcher.next_of(10, deadline.saturating_duration_since(Instant::now())) {
        let tag = encoder_tag(&m).expect("encoders");
        assert!(tag > last_tag, "tag {tag} after {last_tag}");
        if last_tag > 0 {
            missed += tag - last_tag - 1;
        }
        let now = Instant::now();
        max_gap = max_gap.max(now - last_at);
        (last_tag, last_at) = (tag, now);
        lines += 1;
    }
    Watched {
        lines,
        missed,
        sips: server.link_stats().sips - sips_before,
        seconds: start.elapsed().as_secs_f64(),
        max_gap,
    }
}

/// The watcher got every reading of the window, at the SIP rate of 10 a second (8 allowed for
/// a loaded machine), none more than 600 ms after the last.
fn assert_kept_up(w: &Watched) {
    assert_eq!(w.missed, 0, "{w:?}: readings missed");
    assert!(w.lines + 1 >= w.sips, "{w:?}: readings missed");
    assert!(w.per_second() >= 8.0, "{w:?}: under 8 encoder lines/s");
    assert!(w.max_gap < Duration::from_millis(600), "{w:?}");
}

fn watcher_for(server: &RobotServer) -> Raw {
    let mut watcher = Raw::named(server.address(), "watcher");
    watcher.line("11");
    assert!(watcher.next_of(10, WAIT).is_some(), "the watcher is served");
    watcher
}

/// Starts `f(round)` on its own thread every `period` until the returned flag is set.
fn every(
    period: Duration,
    mut f: impl FnMut(u64) + Send + 'static,
) -> (Arc<AtomicBool>, thread::JoinHandle<()>) {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let handle = thread::spawn(move || {
        let mut round = 0;
        while !flag.load(Ordering::Relaxed) {
            f(round);
            round += 1;
            thread::sleep(period);
        }
    });
    (stop, handle)
}

#[test]
fn a_watcher_keeps_its_encoder_rate_among_150_dribbling_clients() {
    let _one = one_at_a_time();
    let port = pioneer("p2dx", SIP);
    let server = server_for(&port, Duration::from_secs(1), 64);
    let mut watcher = watcher_for(&server);
    // Each dribbler sends its name and then lines one byte every 20 ms: the name takes 0.4 s,
    // each line as long again; sonar subscribed and unsubscribed, comments, blank lines.
    const DRIBBLERS: usize = 150;
    let mut script = Vec::new();
    for _ in 0..10 {
        script.extend_from_slice(b"2\n# slowly\n3\n\n12\n");
    }
    let streams: Vec<(TcpStream, Vec<u8>)> = (0..DRIBBLERS)
        .map(|i| {
            let s = TcpStream::connect(server.address()).expect("dribbler connects");
            s.set_nodelay(true).expect("nodelay");
            let mut bytes = encode_name(&format!("dribbler{i}")).to_vec();
            bytes.extend_from_slice(&script);
            (s, bytes)
        })
        .collect();
    let streams = Arc::new(Mutex::new(streams));
    let driven = Arc::clone(&streams);
    let (stop, driver) = every(Duration::from_millis(20), move |round| {
        let mut streams = lock_ignoring_poison(&driven);
        for (s, bytes) in streams.iter_mut() {
            if let Some(b) = bytes.get(round as usize) {
                s.write_all(&[*b]).expect("dribble");
            }
        }
    });
    let w = watch(&mut watcher, &server, Duration::from_secs(3));
    stop.store(true, Ordering::Relaxed);
    driver.join().expect("driver");
    let s = server.stats();
    eprintln!(
        "{DRIBBLERS} dribblers: watcher {:.1} encoder lines/s ({} of {} SIPs, longest gap {} ms); \
         {} lines parsed, {} threads",
        w.per_second(),
        w.lines,
        w.sips,
        w.max_gap.as_millis(),
        s.lines,
        threads()
    );
    assert_kept_up(&w);
    assert_eq!(s.handshakes, 1 + DRIBBLERS as u64, "{s:?}");
    assert_eq!(s.active, 1 + DRIBBLERS as u64, "{s:?}");
    assert_eq!(s.name_failures + s.disconnects, 0, "{s:?}");
    // Every dribbler got past its name and is served when it asks.
    assert!(s.lines > 1 + 2 * DRIBBLERS as u64, "{s:?}");
    let mut streams = lock_ignoring_poison(&streams);
    let mut dribblers: Vec<Raw> = streams
        .drain(..)
        .map(|(s, _)| {
            let mut c = Raw::from_stream(s);
            // The end of the line it was dribbling, then the subscription.
            c.line("\n11");
            c
        })
        .collect();
    for c in &mut dribblers {
        assert!(c.next_of(10, WAIT).is_some(), "a dribbler is served");
        c.shutdown();
    }
    watcher.shutdown();
}

/// SplitMix64, for garbage that is the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// What the garbage should have made the server count.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
struct Expected {
    not_text: u64,
    bad_numbers: u64,
    unknown_codes: u64,
    overlong: u64,
    unsupported: u64,
}

/// One line of garbage of a kind the server counts, never one it would obey.
fn garbage(rng: &mut Rng, expected: &mut Expected) -> Vec<u8> {
    let letters =
        |rng: &mut Rng, n: u64| -> Vec<u8> { (0..n).map(|_| b'a' + rng.below(26) as u8).collect() };
    let mut line = match rng.below(6) {
        0 => {
            // Bytes that are never UTF-8 (continuation bytes without a start).
            expected.not_text += 1;
            let n = 1 + rng.below(200);
            (0..n).map(|_| 0x80 + rng.below(0x40) as u8).collect()
        }
        1 => {
            expected.bad_numbers += 1;
            let n = 1 + rng.below(60);
            letters(rng, n)
        }
        2 => {
            expected.unknown_codes += 1;
            format!("{} 1 2", 2000 + rng.below(8000)).into_bytes()
        }
        3 => {
            expected.bad_numbers += 1;
            let lines: [&[u8]; 4] = [b"22 fast 0.0", b"23 nan 0.0", b"22", b"10 x"];
            lines[rng.below(4) as usize].to_vec()
        }
        4 => {
            expected.overlong += 1;
            let n = 2049 + rng.below(2000);
            letters(rng, n)
        }
        _ => {
            expected.unsupported += 1;
            let lines: [&[u8]; 3] = [b"1017 0", b"1001", b"10 1 0.0 0.0 0.0 0"];
            lines[rng.below(3) as usize].to_vec()
        }
    };
    line.push(b'\n');
    line
}

#[test]
fn a_watcher_keeps_its_encoder_rate_while_40_clients_send_garbage() {
    let _one = one_at_a_time();
    let port = pioneer("p2dx", SIP);
    let server = server_for(&port, Duration::from_secs(1), 64);
    let mut watcher = watcher_for(&server);
    const SENDERS: usize = 40;
    let senders: Vec<TcpStream> = (0..SENDERS)
        .map(|i| {
            let mut s = TcpStream::connect(server.address()).expect("connects");
            s.write_all(&encode_name(&format!("garbage{i}")))
                .expect("name");
            s
        })
        .collect();
    let senders = Arc::new(Mutex::new(senders));
    let expected = Arc::new(Mutex::new((Expected::default(), 0u64)));
    let (driven, tally) = (Arc::clone(&senders), Arc::clone(&expected));
    let mut rng = Rng(0x6A4B);
    // A line to every sender every 5 ms: about 40 x 200 lines/s, 5 MB/s in all.
    let (stop, driver) = every(Duration::from_millis(5), move |_| {
        let mut senders = lock_ignoring_poison(&driven);
        let mut tally = lock_ignoring_poison(&tally);
        for s in senders.iter_mut() {
            let line = garbage(&mut rng, &mut tally.0);
            s.write_all(&line).expect("garbage goes out");
            tally.1 += line.len() as u64;
        }
    });
    let w = watch(&mut watcher, &server, Duration::from_secs(3));
    stop.store(true, Ordering::Relaxed);
    driver.join().expect("driver");
    let (expected, bytes) = *lock_ignoring_poison(&expected);
    // Every line the senders wrote was read and counted by its kind.
    let counted = |s: dsh_robot_server::ServerStats| Expected {
        not_text: s.not_text,
        bad_numbers: s.bad_numbers,
        unknown_codes: s.unknown_codes,
        overlong: s.overlong,
        unsupported: s.unsupported,
    };
    assert!(
        eventually(Duration::from_secs(10), || counted(server.stats())
            == expected),
        "counted {:?}, sent {expected:?}",
        counted(server.stats())
    );
    let s = server.stats();
    eprintln!(
        "{SENDERS} garbage senders ({:.1} MB, {expected:?}): watcher {:.1} encoder lines/s \
         ({} of {} SIPs, longest gap {} ms)",
        bytes as f64 / 1e6,
        w.per_second(),
        w.lines,
        w.sips,
        w.max_gap.as_millis(),
    );
    assert_kept_up(&w);
    assert_eq!(
        (s.handshakes, s.active, s.disconnects),
        (41, 41, 0),
        "{s:?}"
    );
    // None of it moved the robot, and every sender is still served when it asks.
    assert_eq!(common::robot_state(&port).1, (0.0, 0.0));
    let mut senders = lock_ignoring_poison(&senders);
    let mut clients: Vec<Raw> = senders.drain(..).map(Raw::from_stream).collect();
    for c in &mut clients {
        c.line("11");
    }
    for c in &mut clients {
        assert!(c.next_of(10, WAIT).is_some(), "a garbage sender is served");
        c.shutdown();
    }
    watcher.shutdown();
}

/// Opens `n` connections, each sending its name and an encoder subscription (the server takes
/// 512 clients; it closes the others at once).
fn wave(server: &RobotServer, n: usize) -> Vec<TcpStream> {
    let first = server.stats().connections;
    let mut streams = Vec::with_capacity(n);
    for i in 0..n {
        let mut s = TcpStream::connect(server.address()).expect("connects");
        let mut hello = encode_name(&format!("wave{i}")).to_vec();
        hello.extend_from_slice(b"11\n");
        // A refused client may be closed before this.
        match s.write_all(&hello) {
            Ok(()) => {}
            Err(e) if matches!(e.kind(), ErrorKind::ConnectionReset | ErrorKind::BrokenPipe) => {}
            Err(e) => panic!("{e}"),
        }
        streams.push(s);
        // Let the accept loop keep up, a hundred at a time.
        if i % 100 == 99 {
            let want = first + i as u64 + 1;
            assert!(
                eventually(Duration::from_secs(10), || server.stats().connections
                    >= want),
                "{:?}",
                server.stats()
            );
        }
    }
    streams
}

#[test]
fn waves_of_1200_connections_leave_threads_and_memory_where_they_were() {
    let _one = one_at_a_time();
    let port = pioneer("p2dx", SIP);
    let server = server_for(&port, Duration::from_secs(1), 64);
    let mut watcher = watcher_for(&server);
    const WAVE: usize = 1200;
    const ADMITTED: u64 = 512; // the server's max_clients, the watcher among them
    let (threads_before, rss_before) = (threads(), rss_mib());
    let mut after = Vec::new();
    for n in 1..=2u64 {
        let t0 = Instant::now();
        let streams = wave(&server, WAVE);
        assert!(
            eventually(Duration::from_secs(10), || {
                let s = server.stats();
                s.connections == 1 + n * WAVE as u64 && s.active == ADMITTED
            }),
            "{:?}",
            server.stats()
        );
        let opened = t0.elapsed();
        let peak = threads();
        // Two threads per client (its session and its writer), none for those refused.
        assert!(
            peak <= threads_before + 2 * (ADMITTED - 1) + 2,
            "{peak} threads, {threads_before} before"
        );
        let w = watch(&mut watcher, &server, Duration::from_secs(1));
        assert!(
            w.missed == 0 && w.lines + 1 >= w.sips && w.lines >= 5,
            "{w:?}"
        );
        drop(streams);
        assert!(
            eventually(Duration::from_secs(10), || {
                let s = server.stats();
                s.active == 1 && s.disconnects == n * WAVE as u64 && threads() <= threads_before
            }),
            "{:?}, {} threads, {threads_before} before",
            server.stats(),
            threads()
        );
        after.push(rss_mib());
        eprintln!(
            "wave {n}: {WAVE} connections in {:.2} s, {} admitted, peak {peak} threads \
             ({threads_before} before, {} after), watcher {:.1} lines/s, RSS {:.1} MiB \
             ({rss_before:.1} before)",
            opened.as_secs_f64(),
            ADMITTED - 1,
            threads(),
            w.per_second(),
            after[after.len() - 1],
        );
    }
    // The second wave costs no more memory than the first left behind.
    assert!(
        after[1] <= after[0] + 8.0,
        "RSS {after:?} MiB, {rss_before:.1} before"
    );
    still_served(&mut watcher);
    watcher.shutdown();
}

fn still_served(watcher: &mut Raw) {
    for _ in 0..3 {
        assert!(
            watcher.next_of(10, WAIT).is_some(),
            "the watcher is still served"
        );
    }
}
