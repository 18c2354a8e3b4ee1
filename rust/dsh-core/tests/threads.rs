//! The runtime under real threads and the wall clock: the one-ACTIVE-per-level invariant
//! under stress, clean shutdown, no thread leaks.

mod common;

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use common::*;
use dsh_base::lock_ignoring_poison;
use dsh_core::*;

fn wall_rt(ex: Executor) -> Runtime {
    Runtime::with_executor(ClockKind::Wall, ex, 0, Arc::new(NoHost))
}

/// These tests count the process's threads and load the CPU: one at a time.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
    lock_ignoring_poison(&SERIAL)
}

/// A shared xorshift stream, so every thread draws fresh coin flips.
fn coin(state: &AtomicU64) -> bool {
    let mut x = state.load(Ordering::Relaxed);
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    state.store(x, Ordering::Relaxed);
    x & 1 == 1
}

fn never_two_active_motor_schemas_in_one_level_under_real_threads(ex: Executor) {
    let _serial = serial();
    const LEVELS: usize = 4;
    const CHILDREN: usize = 8;
    let rt = wall_rt(ex);
    let rng = Arc::new(AtomicU64::new(0x9E3779B97F4A7C15));
    let violations = Arc::new(AtomicUsize::new(0));
    let mut in_body = Vec::new();
    for l in 0..LEVELS {
        let busy = Arc::new(AtomicUsize::new(0));
        in_body.push(busy.clone());
        for c in 0..CHILDREN {
            let busy = busy.clone();
            let v = violations.clone();
            add(
                &rt,
                &format!("c{l}_{c}"),
                Kind::Motor,
                Duration::from_micros(300),
                FnSchema::body(move |_| {
                    // Bodies of one level never overlap, not even across a hand-over.
                    if busy.fetch_add(1, Ordering::SeqCst) != 0 {
                        v.fetch_add(1, Ordering::SeqCst);
                    }
                    std::thread::yield_now();
                    busy.fetch_sub(1, Ordering::SeqCst);
                    Ok(())
                }),
            );
        }
        let rng_body = rng.clone();
        let rng_arb = rng.clone();
        let parent = FnSchema::body(move |cx| {
            for c in 0..CHILDREN {
                let r = rng_body.clone();
                let region: Arc<dyn Region> = Arc::new(move |_: &Context| Ok(coin(&r)));
                cx.wake(
                    &format!("c{l}_{c}"),
                    WakeOptions {
                        region: Some(region),
                        default: Some(c == 0),
                        ..Default::default()
                    },
                )?;
            }
            Ok(())
        })
        .with_arb(move |_, conflict| {
            Ok(match (coin(&rng_arb), conflict.candidates.last()) {
                (true, Some(c)) => Decision::Winner(c.clone()),
                (false, _) if coin(&rng_arb) => Decision::NoWinner,
                _ => Decision::Default,
            })
        });
        add(
            &rt,
            &format!("p{l}"),
            Kind::Motor,
            Duration::from_millis(1),
            parent,
        );
        rt.start(&format!("p{l}"), vec![]).unwrap();
    }
    rt.run(Some(Duration::from_millis(1500)), &mut || false)
        .unwrap();
    rt.stop();
    assert_eq!(
        violations.load(Ordering::SeqCst),
        0,
        "two bodies of one level overlapped"
    );

    // Replay every state transition in trace order and check the invariant after each one.
    let trace = rt.trace_since(0);
    assert_eq!(
        rt.trace_dropped().0,
        0,
        "no decision was dropped from memory"
    );
    let mut active: HashMap<String, Option<String>> = HashMap::new();
    let (mut transitions, mut decisions) = (0, 0);
    for e in &trace {
        match &e.kind {
            EventKind::State {
                schema, from, to, ..
            } if schema.starts_with('c') => {
                let level = schema.split('_').next().unwrap().to_string();
                let slot = active.entry(level).or_default();
                if *to == State::Active {
                    assert!(
                        slot.is_none(),
                        "seq {}: {schema} became ACTIVE while {slot:?} was",
                        e.seq
                    );
                    *slot = Some(schema.to_string());
                } else if *from == State::Active {
                    assert_eq!(slot.as_deref(), Some(&**schema));
                    *slot = None;
                }
                transitions += 1;
            }
            EventKind::Arbitration(_) => decisions += 1,
            _ => {}
        }
    }
    assert!(
        transitions > 500,
        "only {transitions} transitions: the stress did not stress"
    );
    assert!(decisions > 200, "only {decisions} arbitrations");
}

/// The runtime's threads alive in this process (they are all named `dsh:...`; the test
/// harness's own threads come and go with the other tests).
fn thread_count() -> usize {
    std::fs::read_dir("/proc/self/task")
        .map(|d| {
            d.filter_map(|t| t.ok())
                .filter_map(|t| std::fs::read_to_string(t.path().join("comm")).ok())
                .filter(|name| name.starts_with("dsh:"))
                .count()
        })
        .unwrap_or(0)
}

fn start_stop_cycles_leak_no_threads_and_stop_does_not_wait_for_long_periods(ex: Executor) {
    let _serial = serial();
    let before = thread_count();
    for cycle in 0..30 {
        let rt = wall_rt(ex);
        for i in 0..10 {
            // Long periods: stop must interrupt the wait, not sit it out.
            let kind = if i % 2 == 0 {
                Kind::Perceptual
            } else {
                Kind::Motor
            };
            add(
                &rt,
                &format!("s{i}"),
                kind,
                Duration::from_secs(30),
                FnSchema::default(),
            );
        }
        for i in 0..5 {
            rt.start(&format!("s{i}"), vec![]).unwrap();
        }
        rt.run(Some(Duration::from_millis(5)), &mut || false)
            .unwrap();
        // (A new thread names itself as it starts, which on a loaded machine can come after
        // the 5 ms run: waited for, a while, since the claim is that it runs, not how soon.)
        let deadline = Instant::now() + Duration::from_secs(2);
        while thread_count() <= before && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(1));
        }
        assert!(
            thread_count() > before,
            "the runtime runs threads of its own"
        );
        let t0 = Instant::now();
        rt.stop();
        // A hang detector, not a speed claim: a stuck thread would block here for 30 s.
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "cycle {cycle}: stop waited for a period"
        );
        assert!(rt.is_stopped());
        assert!(matches!(rt.start("s1", vec![]), Err(Error::Stopped)));
    }
    // A joined thread may still be listed in /proc for a moment after `join` returns (the
    // kernel clears its tid before it reaps it), longer on a loaded machine: a leaked one stays.
    let deadline = Instant::now() + Duration::from_secs(2);
    while thread_count() != before && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(
        thread_count(),
        before,
        "schema threads outlived their runtime"
    );
}

fn slept_schemas_do_not_iterate(ex: Executor) {
    let _serial = serial();
    let rt = wall_rt(ex);
    let n = Arc::new(AtomicUsize::new(0));
    let n2 = n.clone();
    add(
        &rt,
        "p",
        Kind::Perceptual,
        Duration::from_millis(1),
        FnSchema::body(move |_| {
            n2.fetch_add(1, Ordering::SeqCst);
            Ok(())
        }),
    );
    rt.run(Some(Duration::from_millis(50)), &mut || false)
        .unwrap();
    assert_eq!(n.load(Ordering::SeqCst), 0);
    rt.start("p", vec![]).unwrap();
    rt.run(Some(Duration::from_millis(100)), &mut || false)
        .unwrap();
    assert!(n.load(Ordering::SeqCst) > 5);
    rt.release("p").unwrap();
    rt.run(Some(Duration::from_millis(20)), &mut || false)
        .unwrap();
    let after = n.load(Ordering::SeqCst);
    rt.run(Some(Duration::from_millis(100)), &mut || false)
        .unwrap();
    assert_eq!(n.load(Ordering::SeqCst), after, "a SLEPT schema iterated");
}

/// Every schema's turns run on the one lane; none gets a thread of its own.
#[test]
fn lanes_take_the_turns_of_many_schemas_on_one_thread() {
    let _serial = serial();
    let rt = wall_rt(Executor::Lanes);
    let seen = Arc::new(std::sync::Mutex::new(std::collections::HashSet::new()));
    for i in 0..20 {
        let seen = seen.clone();
        add(
            &rt,
            &format!("p{i}"),
            Kind::Perceptual,
            ms(5),
            FnSchema::body(move |_| {
                seen.lock().unwrap().insert(std::thread::current().id());
                Ok(())
            }),
        );
        rt.start(&format!("p{i}"), vec![]).unwrap();
    }
    rt.run(Some(ms(100)), &mut || false).unwrap();
    assert_eq!(thread_count(), 1, "one lane thread");
    rt.stop();
    assert_eq!(seen.lock().unwrap().len(), 1);
    assert_ne!(
        seen.lock().unwrap().iter().next(),
        Some(&std::thread::current().id())
    );
}

/// A wall-clock run that does not poll on a timer still hears at once of a callback's
/// failure and of its waker, and of nothing else: no periodic wake.
fn a_run_without_a_poll_period_wakes_for_failures_and_its_waker(ex: Executor) {
    let _serial = serial();
    let rt = Arc::new(wall_rt(ex));
    add(
        &rt,
        "fails",
        Kind::Perceptual,
        ms(50),
        FnSchema::body(|_| Err(CallbackError::new("boom"))),
    );
    let (polled, polls) = std::sync::mpsc::channel();
    let runner = {
        let rt = rt.clone();
        std::thread::spawn(move || {
            let mut n = 0;
            rt.run_polling(None, None, &mut || {
                n += 1;
                polled.send((n, rt.take_errors().len())).unwrap();
                n == 3
            })
        })
    };
    let next = || polls.recv_timeout(Duration::from_secs(5)).expect("polled");
    assert_eq!(next(), (1, 0), "a run polls once as it starts");
    rt.start("fails", vec![]).unwrap();
    assert_eq!(next(), (2, 1), "the failure woke it");
    assert!(
        polls.recv_timeout(ms(300)).is_err(),
        "nothing else wakes it"
    );
    rt.run_waker().wake();
    assert_eq!(next(), (3, 0));
    runner.join().unwrap().unwrap();
    // And `stop` ends such a run.
    let (ended, end) = std::sync::mpsc::channel();
    let runner = {
        let rt = rt.clone();
        std::thread::spawn(move || {
            let result = rt.run_polling(None, None, &mut || false);
            ended.send(()).unwrap();
            result
        })
    };
    std::thread::sleep(ms(20));
    rt.stop();
    end.recv_timeout(Duration::from_secs(5))
        .expect("stop ended the run");
    runner.join().unwrap().unwrap();
}

/// Two 10 Hz schemas started 3 ms apart (a stepper attached before the behaviour starts)
/// share the lane's wake each period: the later one is taken with the earlier, a little
/// early, not 3 ms after it on a wake of its own.
#[test]
fn schemas_of_one_period_started_a_few_ms_apart_share_the_lanes_wakes() {
    let _serial = serial();
    let rt = wall_rt(Executor::Lanes);
    for name in ["first", "second"] {
        add(
            &rt,
            name,
            Kind::Perceptual,
            ms(100),
            FnSchema::body(|_| Ok(())),
        );
    }
    rt.start("first", vec![]).unwrap();
    std::thread::sleep(ms(3));
    rt.start("second", vec![]).unwrap();
    rt.run(Some(ms(550)), &mut || false).unwrap();
    let starts = |schema: &str| -> Vec<Time> {
        rt.trace_since(0)
            .into_iter()
            .filter(|e| matches!(&e.kind, EventKind::Iteration { schema: s } if &**s == schema))
            .map(|e| e.t)
            .collect()
    };
    let (first, second) = (starts("first"), starts("second"));
    rt.stop();
    assert!(
        first.len() >= 5 && second.len() >= 5,
        "{first:?} {second:?}"
    );
    for (a, b) in first.iter().zip(&second).skip(1) {
        assert!(b.since(*a) < ms(1), "{a:?} then {b:?}: a wake of its own");
    }
}

/// A region whose drop calls back into the runtime (as a Python finalizer may).
struct CallsBackOnDrop(Context, Arc<AtomicUsize>);

impl Region for CallsBackOnDrop {
    fn matches(&self, _cx: &Context) -> CallbackResult<bool> {
        Ok(true)
    }
}

impl Drop for CallsBackOnDrop {
    fn drop(&mut self) {
        let _ = self.0.state_of("leaf");
        self.1.fetch_add(1, Ordering::SeqCst);
    }
}

fn a_dropped_region_may_call_the_runtime(ex: Executor) {
    let _serial = serial();
    let rt = Runtime::with_executor(ClockKind::Virtual, ex, 0, Arc::new(NoHost));
    let drops = Arc::new(AtomicUsize::new(0));
    add(&rt, "leaf", Kind::Motor, ms(100), FnSchema::default());
    let d = drops.clone();
    add(
        &rt,
        "parent",
        Kind::Motor,
        ms(100),
        FnSchema::body(move |cx| {
            // A new region each iteration: the old one is dropped inside the runtime.
            let region = Arc::new(CallsBackOnDrop(cx.clone(), d.clone()));
            Ok(cx.wake("leaf", wake_opts(Some(region), false))?)
        }),
    );
    rt.start("parent", vec![]).unwrap();
    // A deadlock would hang here: run it on a thread and give up after a while.
    let (done, finished) = std::sync::mpsc::channel();
    let rt = Arc::new(rt);
    let runner = rt.clone();
    std::thread::spawn(move || {
        runner.run(Some(ms(1000)), &mut || false).unwrap();
        runner.stop();
        let _ = done.send(());
    });
    assert!(
        finished.recv_timeout(Duration::from_secs(20)).is_ok(),
        "a drop that called the runtime deadlocked it"
    );
    assert!(drops.load(Ordering::SeqCst) >= 9);
}

under_both_executors!(
    a_dropped_region_may_call_the_runtime,
    a_run_without_a_poll_period_wakes_for_failures_and_its_waker,
    never_two_active_motor_schemas_in_one_level_under_real_threads,
    start_stop_cycles_leak_no_threads_and_stop_does_not_wait_for_long_periods,
    slept_schemas_do_not_iterate
);
