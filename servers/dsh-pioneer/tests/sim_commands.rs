//! The simulator commands over loopback TCP, as ARIA's `ArSimUtil` uses them: SIM_STAT and its
//! SIMSTAT packet (0x62) decoded to the true pose, SIM_SET_POSE seen through SIMSTAT, and the
//! commands the port ignores on purpose (SIM_EXIT, SIM_CTRL) leaving the session alive.
mod common;

use std::time::{Duration, Instant};

use common::{Recv, opened, start_port_in_room};
use dsh_proto::p2os::{Command, GPS_NONE, ServerPacket};
use dsh_sim::RobotId;

#[test]
fn sim_stat_reports_the_true_pose_not_the_odometry() {
    let port = start_port_in_room("p3dx");
    let world = port.world();
    let mut c = opened(port.addresses()[0]);
    c.send(&Command::SimSetPose {
        x_mm: 1200,
        y_mm: -700,
        th_deg: 135,
    });
    c.send(&Command::SimStat(Some(1)));
    let stat = c.next_simstat().expect("a SIMSTAT for SIM_STAT 1");
    assert_eq!(
        (stat.x_mm, stat.y_mm, stat.z_mm, stat.th_deg),
        (1200, -700, 0, 135)
    );
    assert_eq!(stat.flags, 0, "no GPS, no odometry-error data");
    assert_eq!(stat.gps_dop, GPS_NONE);
    assert_eq!(
        (stat.sim_interval_ms, stat.real_interval_ms),
        (10, 10),
        "the world's 10 ms step"
    );
    // The odometry did not follow the teleport: SIMSTAT is the only way to the true pose.
    let odometry = world.lock().unwrap().robot(RobotId(0)).unwrap().odometry();
    assert!(odometry.x.abs() < 0.01 && odometry.y.abs() < 0.01);

    // After driving, SIMSTAT still matches the world's true pose.
    c.send(&Command::Vel(200));
    c.send(&Command::RVel(20));
    let until = Instant::now() + Duration::from_millis(800);
    while Instant::now() < until {
        c.next_sip();
    }
    c.send(&Command::Stop);
    let still = common::eventually(Duration::from_secs(5), || {
        let s = c.next_sip();
        s.left_vel == 0 && s.right_vel == 0
    });
    assert!(still, "the robot did not stop");
    // No argument: ArCommands.h's "reply with a SIMSTAT".
    c.send(&Command::SimStat(None));
    let stat = c
        .next_simstat()
        .expect("a SIMSTAT for SIM_STAT without argument");
    let pose = world.lock().unwrap().robot(RobotId(0)).unwrap().pose();
    assert!(
        (f64::from(stat.x_mm) - pose.x * 1000.0).abs() <= 1.0,
        "{stat:?} {pose:?}"
    );
    assert!(
        (f64::from(stat.y_mm) - pose.y * 1000.0).abs() <= 1.0,
        "{stat:?} {pose:?}"
    );
    assert!((f64::from(stat.th_deg) - pose.theta.to_degrees()).abs() <= 0.5);
    assert!(stat.x_mm != 1200 || stat.y_mm != -700, "the robot drove");
    assert_eq!(port.stats(0).unwrap().simstats_sent, 2);
}

#[test]
fn sim_stat_2_puts_a_simstat_before_every_sip_until_sim_stat_0() {
    let port = start_port_in_room("p2dx");
    let mut c = opened(port.addresses()[0]);
    // What ArSimUtil sends on connect.
    c.send(&Command::SimStat(Some(2)));
    let mut kinds = Vec::new();
    while kinds.iter().filter(|&&k| k == 's').count() < 6 {
        match c.recv(Duration::from_secs(2)) {
            Recv::Packet(ServerPacket::Sip(_)) => kinds.push('s'),
            Recv::Packet(ServerPacket::SimStat(_)) => kinds.push('t'),
            Recv::Packet(_) => {}
            other => panic!("{other:?}"),
        }
    }
    // Skip the SIP that may have been on its way before the request.
    let from = kinds.iter().position(|&k| k == 't').expect("a SIMSTAT");
    let pattern: String = kinds[from..].iter().collect();
    assert!(pattern.starts_with("tsts"), "{pattern}");
    assert_eq!(
        pattern.matches("ts").count(),
        pattern.matches('s').count(),
        "{pattern}"
    );
    // What ArSimUtil sends when destroyed.
    c.send(&Command::SimStat(Some(0)));
    c.next_sip();
    c.next_sip();
    let after = port.stats(0).unwrap().simstats_sent;
    for _ in 0..5 {
        match c.recv(Duration::from_secs(2)) {
            Recv::Packet(ServerPacket::SimStat(s)) => panic!("SIMSTAT after SIM_STAT 0: {s:?}"),
            Recv::Packet(_) => {}
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(port.stats(0).unwrap().simstats_sent, after);
}

#[test]
fn sim_message_exit_and_ctrl_leave_the_session_and_the_world_alone() {
    let port = start_port_in_room("p3dx");
    let world = port.world();
    let segments = world.lock().unwrap().segment_count();
    let mut c = opened(port.addresses()[0]);
    c.send(&Command::SimMessage(b"hello from the client".to_vec()));
    c.send(&Command::SimExit(Some(0)));
    // SIM_CTRL_LOAD_MAP with a file name: the map stays the operator's choice.
    let mut load = vec![9, 0];
    load.extend_from_slice(b"other.map");
    c.send(&Command::SimCtrl { op: 1, data: load });
    c.send(&Command::SimStat(Some(7)));
    for _ in 0..3 {
        c.next_sip();
    }
    assert!(port.is_running());
    assert_eq!(world.lock().unwrap().segment_count(), segments);
    let stats = port.stats(0).unwrap();
    assert_eq!(stats.ignored_sim_commands, 2, "{stats:?}");
    assert_eq!(stats.unknown_commands, 0, "{stats:?}");
    assert_eq!(
        stats.bad_arguments, 1,
        "SIM_STAT 7 is not a mode: {stats:?}"
    );
    assert_eq!(stats.simstats_sent, 0);
}
