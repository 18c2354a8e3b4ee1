//! The commands of pioneer-protocol.md section 7 over loopback TCP, each checked in the SIPs or
//! in the shared world: MOVE, HEAD, DHEAD, VEL2, STOP, SETO, SONAR, SIM_SET_POSE, SIM_RESET, the
//! in-band laser, stall and bumper bits, and one port per robot.
mod common;

use std::f64::consts::FRAC_PI_2;
use std::time::Duration;

use common::{Client, Odometer, eventually, opened, start_port, start_port_in_room};
use dsh_proto::p2os::{
    Command, FLAG_SONAR, LaserFormat, LrfVia, STALL_LEFT, STALL_RIGHT, ServerPacket,
};
use dsh_sim::{Pose, RobotId};

/// The odometer after SIPs until `done` holds or `timeout` passes.
fn drive_until(
    c: &mut Client,
    dist_conv: f64,
    timeout: Duration,
    mut done: impl FnMut(&Odometer, &dsh_proto::p2os::Sip) -> bool,
) -> bool {
    let mut odo = Odometer::new(dist_conv);
    eventually(timeout, || {
        let sip = c.next_sip();
        odo.update(&sip);
        done(&odo, &sip)
    })
}

#[test]
fn move_drives_a_distance_then_stops() {
    let port = start_port_in_room("p3dx");
    let mut c = opened(port.addresses()[0]);
    c.send(&Command::Move(400));
    let arrived = drive_until(&mut c, 0.485, Duration::from_secs(10), |o, s| {
        (o.x_mm - 400.0).abs() < 30.0 && s.left_vel == 0 && s.right_vel == 0
    });
    assert!(arrived, "MOVE 400 did not end near 400 mm");
}

#[test]
fn head_and_dhead_turn_to_headings_of_the_odometry_frame() {
    let port = start_port_in_room("p3dx");
    let mut c = opened(port.addresses()[0]);
    c.send(&Command::Head(90));
    let turned = drive_until(&mut c, 0.485, Duration::from_secs(15), |o, s| {
        (o.th_rad - FRAC_PI_2).abs() < 0.03 && s.left_vel == -s.right_vel && s.right_vel == 0
    });
    assert!(turned, "HEAD 90 did not settle at 90°");
    c.send(&Command::DHead(-45));
    let turned = drive_until(&mut c, 0.485, Duration::from_secs(15), |o, s| {
        (o.th_rad - FRAC_PI_2 / 2.0).abs() < 0.03 && s.right_vel == 0
    });
    assert!(turned, "DHEAD -45 did not settle at 45°");
}

#[test]
fn vel2_drives_the_wheels_and_stop_halts_them() {
    let port = start_port_in_room("p3dx");
    let mut c = opened(port.addresses()[0]);
    // Left 100 mm/s, right 300 mm/s: forward and turning left.
    c.send(&Command::Vel2 { left: 5, right: 15 });
    let going = drive_until(&mut c, 0.485, Duration::from_secs(5), |_, s| {
        s.right_vel > s.left_vel && s.left_vel > 50 && s.tail.is_some_and(|t| t.rot_vel > 0)
    });
    assert!(going, "VEL2 did not drive both wheels, right faster");
    c.send(&Command::Stop);
    let stopped = drive_until(&mut c, 0.485, Duration::from_secs(5), |_, s| {
        s.left_vel == 0 && s.right_vel == 0
    });
    assert!(stopped, "STOP did not halt the robot");
}

#[test]
fn seto_resets_odometry_and_sim_set_pose_moves_the_true_pose_only() {
    let port = start_port_in_room("p3dx");
    let world = port.world();
    let mut c = opened(port.addresses()[0]);
    c.send(&Command::Move(200));
    let done = drive_until(&mut c, 0.485, Duration::from_secs(8), |o, s| {
        o.x_mm > 150.0 && s.left_vel == 0
    });
    assert!(done, "MOVE 200 did not finish");
    assert!(c.next_sip().x > 300);
    c.send(&Command::SetO);
    let reset = drive_until(&mut c, 0.485, Duration::from_secs(2), |_, s| {
        s.x == 0 && s.y == 0 && s.th == 0
    });
    assert!(reset, "SETO did not zero the position counters");

    let odometry_before = world.lock().unwrap().robot(RobotId(0)).unwrap().odometry();
    c.send(&Command::SimSetPose {
        x_mm: -1000,
        y_mm: 500,
        th_deg: 90,
    });
    let moved = eventually(Duration::from_secs(2), || {
        let pose = world.lock().unwrap().robot(RobotId(0)).unwrap().pose();
        (pose.x + 1.0).abs() < 0.01
            && (pose.y - 0.5).abs() < 0.01
            && (pose.theta - FRAC_PI_2).abs() < 0.01
    });
    assert!(moved, "SIM_SET_POSE did not teleport");
    let odometry_after = world.lock().unwrap().robot(RobotId(0)).unwrap().odometry();
    assert!(
        (odometry_after.x - odometry_before.x).abs() < 0.05,
        "odometry changed with the true pose"
    );

    c.send(&Command::SimReset);
    let home = eventually(Duration::from_secs(2), || {
        let w = world.lock().unwrap();
        let r = w.robot(RobotId(0)).unwrap();
        r.pose().x.abs() < 0.01 && r.pose().y.abs() < 0.01 && r.odometry().x.abs() < 0.01
    });
    assert!(
        home,
        "SIM_RESET did not restore the start pose and zero odometry"
    );
}

#[test]
fn sonar_off_empties_the_sips_and_sonar_on_refills_them() {
    let port = start_port("p2dx", 1, None);
    let mut c = opened(port.addresses()[0]);
    c.send(&Command::Sonar(0));
    let quiet = eventually(Duration::from_secs(2), || {
        let s = c.next_sip();
        s.sonar.is_empty() && s.flags & FLAG_SONAR == 0
    });
    assert!(quiet, "SONAR 0 left readings in the SIPs");
    for _ in 0..3 {
        assert!(c.next_sip().sonar.is_empty());
    }
    c.send(&Command::Sonar(1));
    assert!(eventually(Duration::from_secs(2), || !c
        .next_sip()
        .sonar
        .is_empty()));
}

#[test]
fn driving_into_a_wall_sets_stall_and_front_bumper_bits() {
    let port = start_port_in_room("p3dx");
    let mut c = opened(port.addresses()[0]);
    // The room's port has no watchdog, so one VEL holds until the wall.
    c.send(&Command::Vel(400));
    let blocked = drive_until(&mut c, 0.485, Duration::from_secs(15), |_, s| {
        s.stall_bumpers & (STALL_LEFT | STALL_RIGHT) == (STALL_LEFT | STALL_RIGHT)
            && s.stall_bumpers & 0xFE00 != 0
    });
    assert!(blocked, "no stall and front bumper bits against the wall");
    let world = port.world();
    let x = world.lock().unwrap().robot(RobotId(0)).unwrap().pose().x;
    assert!(x > 1.5 && x < 2.0, "robot stopped at x = {x}");
}

#[test]
fn aria_laser_requests_bring_laser_packets_after_each_sip() {
    let port = start_port_in_room("p3dx");
    let mut c = opened(port.addresses()[0]);
    // What AriaCoda sends as a simulator client: 36 (−90), 37 (90), 38 (100), 35 (2).
    c.send(&Command::LrfFovStart {
        deg: -90,
        via: LrfVia::Old,
    });
    c.send(&Command::LrfFovEnd {
        deg: 90,
        via: LrfVia::Old,
    });
    c.send(&Command::LrfRes {
        centideg: 100,
        via: LrfVia::Old,
    });
    c.send(&Command::LrfEnable {
        mode: 2,
        via: LrfVia::Old,
    });
    let mut scan = Vec::new();
    let got = eventually(Duration::from_secs(3), || {
        match c.recv(Duration::from_millis(500)) {
            common::Recv::Packet(ServerPacket::Sip(_)) => scan.clear(),
            common::Recv::Packet(ServerPacket::Laser(l)) => {
                assert_eq!(l.total, 181);
                assert!(matches!(
                    l.format,
                    LaserFormat::Extended { laser_index: 0, .. }
                ));
                assert_eq!(usize::from(l.first), scan.len());
                scan.extend(l.readings.iter().map(|r| r.range_mm));
            }
            _ => {}
        }
        scan.len() == 181
    });
    assert!(got, "no full scan");
    // Robot at the centre of a 4 m room facing +x, laser 18 mm ahead of the centre:
    // reading 90 looks ahead at the wall 2 m away, readings 0 and 180 at the side walls.
    assert!(
        (scan[90] as f64 - 1982.0).abs() < 20.0,
        "ahead: {}",
        scan[90]
    );
    assert!((scan[0] as f64 - 2000.0).abs() < 20.0, "right: {}", scan[0]);
    assert!(
        (scan[180] as f64 - 2000.0).abs() < 20.0,
        "left: {}",
        scan[180]
    );
    assert!(port.stats(0).expect("stats").laser_packets_sent >= 6);
    // Turning the laser off stops the packets.
    c.send(&Command::LrfEnable {
        mode: 0,
        via: LrfVia::Sim { index: None },
    });
    std::thread::sleep(Duration::from_millis(250));
    let sent = port.stats(0).expect("stats").laser_packets_sent;
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(port.stats(0).expect("stats").laser_packets_sent, sent);
}

#[test]
fn each_robot_has_its_own_port() {
    let port = start_port("p2dx", 2, None);
    assert_eq!(port.addresses().len(), 2);
    assert_ne!(port.addresses()[0].port(), port.addresses()[1].port());
    let world = port.world();
    let start: Vec<Pose> = (0..2)
        .map(|n| world.lock().unwrap().robot(RobotId(n)).unwrap().pose())
        .collect();
    let mut second = opened(port.addresses()[1]);
    let mut first = opened(port.addresses()[0]);
    second.send(&Command::Vel(300));
    let moved = eventually(Duration::from_secs(5), || {
        second.next_sip();
        first.next_sip();
        let p = world.lock().unwrap().robot(RobotId(1)).unwrap().pose();
        (p.x - start[1].x).hypot(p.y - start[1].y) > 0.1
    });
    assert!(moved, "robot 1 did not move");
    let p0 = world.lock().unwrap().robot(RobotId(0)).unwrap().pose();
    assert!(
        (p0.x - start[0].x).hypot(p0.y - start[0].y) < 1e-9,
        "robot 0 moved too"
    );
}
