//! The session state machine driven with a synthetic clock: no sockets, no sleeping.
use super::*;
use dsh_proto::p2os::Sip;
use dsh_sim::{RobotModel, WorldConfig};

fn world() -> World {
    let mut w = World::office(WorldConfig::default());
    w.add_robot_at_home(RobotModel::p3dx()).expect("robot");
    w
}

fn session(now: Instant) -> Session {
    Session::new(RobotId(0), "p3dx", &PortConfig::default(), now)
}

fn send(s: &mut Session, w: &mut World, now: Instant, c: Command) -> (Flow, Vec<ServerPacket>) {
    let mut out = Vec::new();
    let flow = s.on_packet(&c.to_packet(), w, now, &Counters::default(), &mut out);
    (
        flow,
        out.iter()
            .map(|p| ServerPacket::from_packet(p).expect("decodes"))
            .collect(),
    )
}

fn connected(w: &mut World, now: Instant) -> Session {
    let mut s = session(now);
    for c in [Command::Sync0, Command::Sync1, Command::Sync2] {
        send(&mut s, w, now, c);
    }
    send(&mut s, w, now, Command::Open(Some(1)));
    s
}

fn sips(s: &mut Session, w: &mut World, now: Instant) -> Vec<Sip> {
    let mut out = Vec::new();
    s.on_tick(w, now, &Counters::default(), &mut out);
    out.iter()
        .filter_map(|p| match ServerPacket::from_packet(p) {
            Ok(ServerPacket::Sip(sip)) => Some(sip),
            _ => None,
        })
        .collect()
}

#[test]
fn sync_follows_the_clients_number_and_counts_jumps() {
    let (mut w, t) = (world(), Instant::now());
    let mut s = session(t);
    let stats = Counters::default();
    let mut out = Vec::new();
    // SYNC1 first: MobileSim echoes what it got and counts the jump.
    s.on_packet(&Command::Sync1.to_packet(), &mut w, t, &stats, &mut out);
    assert_eq!(
        ServerPacket::from_packet(&out[0]),
        Ok(ServerPacket::SyncEcho(1))
    );
    assert_eq!(stats.snapshot().out_of_sequence_syncs, 1);
    let (_, replies) = send(&mut s, &mut w, t, Command::Sync2);
    let ServerPacket::SyncReply(reply) = &replies[0] else {
        panic!("{replies:?}")
    };
    assert_eq!(
        (reply.name.as_str(), reply.subclass.as_str()),
        ("MobileSim", "p3dx")
    );
}

#[test]
fn nothing_is_sent_before_sync_or_before_open() {
    let (mut w, t) = (world(), Instant::now());
    let mut s = session(t);
    assert!(s.handshake_expired(t + HANDSHAKE_TIMEOUT * 2));
    assert!(send(&mut s, &mut w, t, Command::Vel(300)).1.is_empty());
    assert!(sips(&mut s, &mut w, t + Duration::from_secs(1)).is_empty());
    for c in [Command::Sync0, Command::Sync1, Command::Sync2] {
        send(&mut s, &mut w, t, c);
    }
    assert!(
        sips(&mut s, &mut w, t + Duration::from_secs(1)).is_empty(),
        "SIP before OPEN"
    );
    assert!(!s.handshake_expired(t + HANDSHAKE_TIMEOUT * 2));
}

#[test]
fn one_sip_per_cycle_without_bursts() {
    let (mut w, t) = (world(), Instant::now());
    let mut s = connected(&mut w, t);
    assert_eq!(sips(&mut s, &mut w, t).len(), 1);
    assert!(sips(&mut s, &mut w, t + Duration::from_millis(50)).is_empty());
    assert_eq!(
        sips(&mut s, &mut w, t + Duration::from_millis(100)).len(),
        1
    );
    // After a long stall, one SIP, not a burst of the missed ones.
    assert_eq!(sips(&mut s, &mut w, t + Duration::from_secs(5)).len(), 1);
    assert!(sips(&mut s, &mut w, t + Duration::from_millis(5050)).is_empty());
}

#[test]
fn the_watchdog_holds_the_set_points_and_the_next_packet_restores_them() {
    let (mut w, t) = (world(), Instant::now());
    let mut s = connected(&mut w, t);
    send(&mut s, &mut w, t, Command::Vel(300));
    send(&mut s, &mut w, t, Command::RVel(10));
    let held = w.robot(RobotId(0)).expect("robot").commands();
    sips(&mut s, &mut w, t + Duration::from_millis(1900));
    assert_eq!(
        w.robot(RobotId(0)).expect("robot").commands(),
        held,
        "stopped too early"
    );
    sips(&mut s, &mut w, t + Duration::from_millis(2100));
    let stopped = w.robot(RobotId(0)).expect("robot").commands();
    assert_eq!(
        stopped,
        (TransCommand::Velocity(0.0), RotCommand::Velocity(0.0))
    );
    send(
        &mut s,
        &mut w,
        t + Duration::from_millis(2500),
        Command::Pulse,
    );
    assert_eq!(w.robot(RobotId(0)).expect("robot").commands(), held);
}

#[test]
fn motion_is_ignored_while_the_motors_are_disabled() {
    let (mut w, t) = (world(), Instant::now());
    let mut s = connected(&mut w, t);
    send(&mut s, &mut w, t, Command::Enable(false));
    send(&mut s, &mut w, t, Command::Vel(300));
    assert_eq!(
        w.robot(RobotId(0)).expect("robot").commands().0,
        TransCommand::Velocity(0.0)
    );
    assert_eq!(sips(&mut s, &mut w, t)[0].flags & 1, 0);
    send(&mut s, &mut w, t, Command::Enable(true));
    send(&mut s, &mut w, t, Command::Vel(300));
    assert_eq!(
        w.robot(RobotId(0)).expect("robot").commands().0,
        TransCommand::Velocity(0.3)
    );
}

#[test]
fn limits_follow_setv_and_seta_within_the_models_ceiling() {
    let (mut w, t) = (world(), Instant::now());
    let mut s = connected(&mut w, t);
    send(&mut s, &mut w, t, Command::SetV(3000));
    send(&mut s, &mut w, t, Command::SetA(-200));
    send(&mut s, &mut w, t, Command::SetRv(45));
    let l = w.robot(RobotId(0)).expect("robot").limits();
    assert_eq!(l.max_trans_vel, 1.0, "capped at the p3dx model's 1 m/s");
    assert!((l.trans_decel - 0.2).abs() < 1e-12);
    assert!((l.max_rot_vel - 45f64.to_radians()).abs() < 1e-12);
    let (_, replies) = send(&mut s, &mut w, t, Command::Config(Some(1)));
    let ServerPacket::Config(config) = &replies[0] else {
        panic!("{replies:?}")
    };
    assert_eq!(
        (config.trans_vel_max, config.trans_decel, config.rot_vel_max),
        (1000, 200, 45)
    );
}

#[test]
fn close_stops_the_robot_and_ends_the_session() {
    let (mut w, t) = (world(), Instant::now());
    let mut s = connected(&mut w, t);
    send(&mut s, &mut w, t, Command::Vel(300));
    assert_eq!(
        send(&mut s, &mut w, t, Command::Close(Some(1))).0,
        Flow::Close
    );
    assert_eq!(
        w.robot(RobotId(0)).expect("robot").commands().0,
        TransCommand::Velocity(0.0)
    );
}

#[test]
fn the_watchdog_holds_a_heading_goal_and_the_next_packet_resumes_the_turn() {
    let (mut w, t) = (world(), Instant::now());
    let mut s = connected(&mut w, t);
    let rot = |w: &World| w.robot(RobotId(0)).expect("robot").commands().1;
    send(&mut s, &mut w, t, Command::Head(90));
    // The world does not step here, so the error stays 90°: MobileSim's law asks for 90°/s.
    let turning = rot(&w);
    assert_eq!(turning, RotCommand::Velocity(std::f64::consts::FRAC_PI_2));
    sips(&mut s, &mut w, t + Duration::from_millis(2100));
    assert_eq!(
        rot(&w),
        RotCommand::Velocity(0.0),
        "the watchdog stopped the turn"
    );
    sips(&mut s, &mut w, t + Duration::from_millis(2300));
    assert_eq!(rot(&w), RotCommand::Velocity(0.0), "no steering while held");
    send(
        &mut s,
        &mut w,
        t + Duration::from_millis(2500),
        Command::Pulse,
    );
    assert_eq!(rot(&w), turning);
    sips(&mut s, &mut w, t + Duration::from_millis(2600));
    assert_eq!(rot(&w), turning, "the goal steers again");
    send(
        &mut s,
        &mut w,
        t + Duration::from_millis(2600),
        Command::Stop,
    );
    sips(&mut s, &mut w, t + Duration::from_millis(2700));
    assert_eq!(rot(&w), RotCommand::Velocity(0.0), "STOP ended the goal");
}

#[test]
fn an_in_process_writer_takes_the_rotation_over_from_a_heading_goal() {
    let (mut w, t) = (world(), Instant::now());
    let mut s = connected(&mut w, t);
    send(&mut s, &mut w, t, Command::Head(-45));
    w.robot_mut(RobotId(0))
        .expect("robot")
        .set_rot_velocity(0.25)
        .expect("finite");
    sips(&mut s, &mut w, t + Duration::from_millis(100));
    assert_eq!(
        w.robot(RobotId(0)).expect("robot").commands().1,
        RotCommand::Velocity(0.25)
    );
    assert_eq!(
        s.next_deadline(),
        Some(t + Duration::from_millis(200)),
        "only the next SIP"
    );
}
