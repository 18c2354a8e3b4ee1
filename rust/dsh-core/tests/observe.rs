//! Observers look at the runtime at their own times: exactly at them under the virtual clock,
//! on the lane (started for them if need be) under the wall clock, until they are done.

mod common;

use std::sync::{Arc, Mutex};
use std::time::Duration;

use common::*;
use dsh_core::*;

/// Looks every `period` until `last`, keeping the times it looked at.
struct Every {
    period: Duration,
    last: Time,
    seen: Mutex<Vec<Time>>,
}

impl Observer for Every {
    fn observe(&self, now: Time) -> Option<Time> {
        self.seen.lock().unwrap().push(now);
        (now < self.last).then(|| now + self.period)
    }
}

fn every(period: Duration, last: Duration) -> Arc<Every> {
    Arc::new(Every {
        period,
        last: Time::ZERO + last,
        seen: Mutex::new(Vec::new()),
    })
}

#[test]
fn under_the_virtual_clock_observers_look_at_their_due_times_until_done() {
    let rt = virtual_rt(Executor::Lanes);
    add(&rt, "p", Kind::Perceptual, ms(10), FnSchema::default());
    rt.start("p", vec![]).unwrap();
    let o = every(ms(100), ms(450));
    rt.watch().observe(o.clone(), Time::ZERO).unwrap();
    run_for(&rt, 1.0);
    let seen: Vec<u64> = o
        .seen
        .lock()
        .unwrap()
        .iter()
        .map(|t| t.0 / 1_000_000)
        .collect();
    // At 0, 100 ... 500 ms: the one at 500 is past `last`, so it was the last look.
    assert_eq!(seen, [0, 100, 200, 300, 400, 500]);
    rt.stop();
}

#[test]
fn under_the_wall_clock_the_lane_runs_observers_even_with_no_schema() {
    let rt = Runtime::new(ClockKind::Wall, 0, Arc::new(NoHost));
    let o = every(ms(50), ms(10_000));
    rt.watch().observe(o.clone(), rt.now()).unwrap();
    std::thread::sleep(ms(500));
    let n = o.seen.lock().unwrap().len();
    // About ten looks in half a second (each may come up to half its interval early).
    assert!((8..=14).contains(&n), "{n} looks");
    rt.stop();
    let after = o.seen.lock().unwrap().len();
    std::thread::sleep(ms(150));
    assert_eq!(o.seen.lock().unwrap().len(), after, "no look after stop");
}
