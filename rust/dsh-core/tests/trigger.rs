//! Turns made due by events: a trigger fired from another thread, and a follower of a
//! publisher; both between the schemas' periodic turns, never for a slept schema.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use common::*;
use dsh_core::*;

fn counter() -> (Arc<AtomicUsize>, FnSchema) {
    let n = Arc::new(AtomicUsize::new(0));
    let m = n.clone();
    let schema = FnSchema::body(move |cx| {
        m.fetch_add(1, Ordering::SeqCst);
        cx.publish(vec![(
            "n".into(),
            Value::Float(m.load(Ordering::SeqCst) as f64),
        )]);
        Ok(())
    });
    (n, schema)
}

fn a_follower_takes_a_turn_after_each_of_its_publishers(ex: Executor) {
    let rt = virtual_rt(ex);
    let (published, publisher) = counter();
    let (followed, follower) = counter();
    add(&rt, "laser", Kind::Perceptual, ms(100), publisher);
    let (alone, lone) = counter();
    add(&rt, "react", Kind::Motor, Duration::from_secs(10), follower);
    add(&rt, "idle", Kind::Motor, Duration::from_secs(10), lone);
    rt.follow("react", "laser").unwrap();
    for name in ["laser", "react", "idle"] {
        rt.start(name, vec![]).unwrap();
    }
    run_for(&rt, 5.0);
    let (p, f, a) = (
        published.load(Ordering::SeqCst),
        followed.load(Ordering::SeqCst),
        alone.load(Ordering::SeqCst),
    );
    assert!(p >= 50, "{p}");
    // One turn after each publication (and its own first one); the same period alone: one.
    assert!(f >= p && f <= p + 1, "follower {f} for {p} publications");
    assert_eq!(
        a, 1,
        "without following, a 10 s period gives one turn in 5 s"
    );
    // Slept, it follows nobody.
    rt.release("react").unwrap();
    run_for(&rt, 1.0);
    let slept = followed.load(Ordering::SeqCst);
    run_for(&rt, 2.0);
    assert_eq!(
        followed.load(Ordering::SeqCst),
        slept,
        "a slept follower took turns"
    );
    assert!(rt.follow("react", "react").is_err() && rt.follow("react", "nosuch").is_err());
}

fn a_trigger_fired_from_another_thread_brings_the_turn_forward(ex: Executor) {
    let rt = Runtime::with_executor(ClockKind::Wall, ex, 0, Arc::new(NoHost));
    let (turns, schema) = counter();
    add(
        &rt,
        "laser",
        Kind::Perceptual,
        Duration::from_secs(10),
        schema,
    );
    let trigger = rt.trigger("laser").unwrap();
    assert!(!trigger.fire(), "a slept schema is not triggered");
    rt.start("laser", vec![]).unwrap();
    let fired = std::thread::spawn(move || {
        let mut fired = 0;
        for _ in 0..20 {
            std::thread::sleep(ms(5));
            fired += usize::from(trigger.fire());
        }
        fired
    });
    let start = Instant::now();
    rt.run(Some(ms(200)), &mut || false).unwrap();
    let fired = fired.join().unwrap();
    let n = turns.load(Ordering::SeqCst);
    assert!(fired >= 15, "{fired}");
    // Its first turn, then about one per trigger; a 10 s period alone gives one.
    assert!(n > fired / 2, "{n} turns for {fired} triggers");
    assert!(start.elapsed() < Duration::from_secs(5));
    assert!(rt.trigger("nosuch").is_err());
}

under_both_executors!(
    a_follower_takes_a_turn_after_each_of_its_publishers,
    a_trigger_fired_from_another_thread_brings_the_turn_forward
);
