//! HEAD and DHEAD over loopback TCP, watched in the SIPs as an ARIA client sees them: the turn
//! eases into the heading as MobileSim's does (pioneer-protocol.md section 7: position
//! set-points driven at the SETRV speed and SETRA acceleration; MobileSim's law in
//! `src/heading.rs`): it ends at the heading without overshoot, its peak rate stays within the
//! SETRV rate, and it slows in proportion to the error near the end.
mod common;

use std::time::{Duration, Instant};

use common::{Client, Odometer, opened, start_port_in_room};
use dsh_proto::p2os::Command;

/// One SIP's view of the turn: elapsed s, odometry heading (deg), turn rate (deg/s).
struct Sample {
    t: f64,
    heading: f64,
    rate: f64,
}

/// SIPs from now until the turn has stopped at `target` (deg) or `timeout` passes.
fn watch_turn(c: &mut Client, target: f64, timeout: Duration) -> Vec<Sample> {
    let start = Instant::now();
    let mut odo = Odometer::new(0.485);
    let mut samples = Vec::new();
    while start.elapsed() < timeout {
        let sip = c.next_sip();
        odo.update(&sip);
        let rate = f64::from(sip.tail.expect("MobileSim-length SIP").rot_vel) / 10.0;
        let heading = odo.th_rad.to_degrees();
        samples.push(Sample {
            t: start.elapsed().as_secs_f64(),
            heading,
            rate,
        });
        // Keep the watchdog fed, as ARIA's 500 ms refresh does.
        if samples.len() % 5 == 0 {
            c.send(&Command::Pulse);
        }
        if rate == 0.0 && (heading - target).abs() < 0.5 && samples.len() > 3 {
            break;
        }
    }
    samples
}

fn profile(samples: &[Sample]) -> String {
    samples
        .iter()
        .map(|s| format!("{:.1}s {:.2}° {:.1}°/s", s.t, s.heading, s.rate))
        .collect::<Vec<_>>()
        .join("; ")
}

#[test]
fn head_eases_into_the_heading_within_the_setrv_rate() {
    let port = start_port_in_room("p3dx");
    let mut c = opened(port.addresses()[0]);
    // ARIA's values after a MobileSim CONFIGpac, with a slower SETRV to see the cruise.
    c.send(&Command::SetRv(60));
    c.send(&Command::SetRa(100));
    c.send(&Command::SetRa(-100));
    c.send(&Command::Head(90));
    let samples = watch_turn(&mut c, 90.0, Duration::from_secs(15));
    let last = samples.last().expect("SIPs");
    let all = profile(&samples);
    assert!(
        last.rate == 0.0 && (last.heading - 90.0).abs() < 0.3,
        "did not end at 90°: {all}"
    );
    // No overshoot beyond a SIP heading unit (0.088°) and the 0.017° goal window.
    let furthest = samples.iter().map(|s| s.heading).fold(f64::MIN, f64::max);
    assert!(furthest < 90.2, "overshot to {furthest}°: {all}");
    // Peak rate: up to the SETRV rate, and the turn does cruise near it.
    let peak = samples.iter().map(|s| s.rate.abs()).fold(0.0, f64::max);
    assert!(peak <= 60.5, "peak {peak}°/s above SETRV 60: {all}");
    assert!(peak >= 50.0, "peak {peak}°/s: never cruised: {all}");
    // Easing: inside 30° of the goal the rate is about the error per second (MobileSim's
    // proportional law; braking at 100°/s² would still turn at 77°/s with 30° to go, 44°/s
    // with 10°). The margin allows for a SIP that reports a rate set a moment earlier ...
    for s in samples.iter().filter(|s| 90.0 - s.heading < 30.0) {
        let error = 90.0 - s.heading;
        assert!(
            s.rate <= error * 1.25 + 1.5,
            "{:.1}°/s with {error:.2}° to go: {all}",
            s.rate
        );
    }
    // ... and never speeds up again once it has started slowing down.
    let slowing = samples
        .iter()
        .position(|s| 90.0 - s.heading < 45.0)
        .expect("got near");
    for pair in samples[slowing..].windows(2) {
        assert!(pair[1].rate <= pair[0].rate + 0.2, "sped up: {all}");
    }
    // It is MobileSim's gentle approach, not a full-rate turn that stops dead: the last 5°
    // take more than a second.
    let five_to_go = samples
        .iter()
        .find(|s| 90.0 - s.heading < 5.0)
        .expect("within 5°");
    assert!(last.t - five_to_go.t > 1.0, "{all}");
}

#[test]
fn dhead_turns_relative_to_the_heading_with_the_same_easing() {
    let port = start_port_in_room("p3dx");
    let mut c = opened(port.addresses()[0]);
    c.send(&Command::DHead(-30));
    let samples = watch_turn(&mut c, -30.0, Duration::from_secs(15));
    let last = samples.last().expect("SIPs");
    let all = profile(&samples);
    assert!(
        last.rate == 0.0 && (last.heading + 30.0).abs() < 0.3,
        "did not end at -30°: {all}"
    );
    let furthest = samples.iter().map(|s| s.heading).fold(f64::MAX, f64::min);
    assert!(furthest > -30.2, "overshot to {furthest}°: {all}");
    for s in &samples {
        let error = s.heading + 30.0;
        assert!(
            s.rate <= 0.0 && -s.rate <= error.abs() * 1.25 + 1.5,
            "{all}"
        );
    }
}

#[test]
fn a_rotation_command_replaces_the_heading_goal() {
    let port = start_port_in_room("p3dx");
    let mut c = opened(port.addresses()[0]);
    c.send(&Command::Head(170));
    for _ in 0..5 {
        c.next_sip();
    }
    c.send(&Command::RVel(-20));
    let turning_back = common::eventually(Duration::from_secs(5), || {
        let s = c.next_sip();
        s.tail.expect("tail").rot_vel == -200
    });
    assert!(turning_back, "RVEL did not take over from HEAD");
    // The old goal does not come back.
    for _ in 0..5 {
        assert_eq!(c.next_sip().tail.expect("tail").rot_vel, -200);
    }
}
