//! One client session as a state machine, free of I/O: packets and clock ticks in, reply packets
//! out, the robot commanded through the shared world. Follows pioneer-protocol.md section 4
//! (SYNC handshake, OPEN, SIP stream, CLOSE) and section 7 (command semantics); the simulator
//! commands (SIM_*, the in-band laser, SIMSTAT) are in `sim_commands`, the HEAD/DHEAD turn law
//! in `crate::heading`.
use std::time::{Duration, Instant};

use dsh_proto::p2os::{Command, ConfigPac, Packet, Phase, ServerPacket, SyncReply};
use dsh_sim::{MotionLimits, Pose, RobotId, RotCommand, SonarCursor, TransCommand, World};

use crate::config::PortConfig;
use crate::heading::Turn;
use crate::stats::Counters;
use crate::units::{LaserRequest, SipFlags, build_sip, vel2_to_si};

mod sim_commands;

/// Whether the connection goes on after a packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Flow {
    Continue,
    Close,
}

/// The session of one client with one robot.
pub(crate) struct Session {
    robot: RobotId,
    identity: SyncReply,
    sip_cycle: Duration,
    watchdog: Option<Duration>,
    started: Instant,
    phase: Phase,
    /// The SYNC number expected next (MobileSim follows the client's number; this only counts).
    next_sync: u8,
    open: bool,
    motors: bool,
    sonar: bool,
    laser: LaserRequest,
    last_scan_pose: Option<Pose>,
    /// SIM_STAT 2: a SIMSTAT before every SIP.
    simstat_every_sip: bool,
    cursor: SonarCursor,
    next_sip: Instant,
    last_packet: Instant,
    /// The HEAD/DHEAD turn under way.
    turn: Turn,
    /// Set-points saved when the watchdog stopped the robot, restored by the next packet.
    held: Option<Held>,
}

/// What the watchdog took away from the robot.
struct Held {
    trans: TransCommand,
    rot: RotCommand,
    turn: Turn,
}

/// How long a client may take to finish the SYNC handshake (MobileSim gives up after 10 s).
pub(crate) const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(10);

impl Session {
    pub(crate) fn new(robot: RobotId, subclass: &str, config: &PortConfig, now: Instant) -> Self {
        Self {
            robot,
            identity: SyncReply {
                name: config.name.clone(),
                class: config.class.clone(),
                subclass: subclass.to_owned(),
            },
            sip_cycle: config.sip_cycle,
            watchdog: config.watchdog,
            started: now,
            phase: Phase::Sync,
            next_sync: 0,
            open: false,
            // MobileSim's robots start enabled; clients send ENABLE anyway.
            motors: true,
            // "ARIA assumes sonar are on at start."
            sonar: true,
            laser: LaserRequest::default(),
            last_scan_pose: None,
            simstat_every_sip: false,
            cursor: SonarCursor::default(),
            next_sip: now,
            last_packet: now,
            turn: Turn::idle(now),
            held: None,
        }
    }

    /// True once the handshake has run past its time limit without finishing.
    pub(crate) fn handshake_expired(&self, now: Instant) -> bool {
        self.phase == Phase::Sync && now.duration_since(self.started) > HANDSHAKE_TIMEOUT
    }

    /// When [`Session::on_tick`] next has work: a heading update, a SIP or the watchdog.
    pub(crate) fn next_deadline(&self) -> Option<Instant> {
        let steer = self.turn.deadline();
        if !self.open {
            return steer;
        }
        let watchdog = match (self.watchdog, &self.held) {
            (Some(limit), None) => Some(self.last_packet + limit),
            _ => None,
        };
        let soonest = [watchdog, steer]
            .into_iter()
            .flatten()
            .fold(self.next_sip, Instant::min);
        Some(soonest)
    }

    /// Handles one checked packet; replies go to `out`.
    pub(crate) fn on_packet(
        &mut self,
        packet: &Packet,
        world: &mut World,
        now: Instant,
        stats: &Counters,
        out: &mut Vec<Packet>,
    ) -> Flow {
        self.last_packet = now;
        // Any packet, even one with a useless argument, is traffic: it ends a watchdog stop.
        if let Some(held) = self.held.take() {
            self.restore(world, held, now);
        }
        let command = match Command::from_packet(packet, self.phase) {
            Ok(command) => command,
            Err(_) => {
                Counters::bump(&stats.bad_arguments);
                return Flow::Continue;
            }
        };
        if self.phase == Phase::Sync {
            self.on_sync(&command, world, stats, out);
            return Flow::Continue;
        }
        self.on_command(command, world, now, stats, out)
    }

    fn on_sync(
        &mut self,
        command: &Command,
        world: &mut World,
        stats: &Counters,
        out: &mut Vec<Packet>,
    ) {
        let number = match command {
            Command::Sync0 => 0,
            Command::Sync1 => 1,
            Command::Sync2 => 2,
            // Before the handshake only SYNCs are answered: nothing unsolicited in WAIT (4.1).
            _ => return,
        };
        if number != self.next_sync {
            Counters::bump(&stats.out_of_sequence_syncs);
        }
        if number < 2 {
            out.push(ServerPacket::SyncEcho(number).to_packet());
            self.next_sync = number + 1;
            return;
        }
        out.push(ServerPacket::SyncReply(self.identity.clone()).to_packet());
        self.phase = Phase::Connected;
        Counters::bump(&stats.handshakes);
        // A new session: odometry from zero, the model's own limits, no motion left over.
        if let Ok(robot) = world.robot_mut(self.robot) {
            robot.reset_odometry();
            robot.stop();
            let limits = robot.model().limits;
            robot.set_limits(limits).ok();
        }
    }

    fn on_command(
        &mut self,
        command: Command,
        world: &mut World,
        now: Instant,
        stats: &Counters,
        out: &mut Vec<Packet>,
    ) -> Flow {
        let Ok(robot) = world.robot_mut(self.robot) else {
            return Flow::Close;
        };
        let diff_conv = robot.model().conversion.diff;
        let mm = |v: i32| f64::from(v) / 1000.0;
        let rad = |v: i32| f64::from(v).to_radians();
        // Motion set-points are ignored while the motors are disabled, as on ARCOS.
        let drive = self.motors;
        // Every value reaching dsh-sim here is finite (it came from a 16- or 32-bit integer), so
        // its "not finite" errors cannot occur; they are ignored rather than ending the session.
        match command {
            Command::Sync0 | Command::Sync1 | Command::Sync2 | Command::Pulse => {}
            Command::Open(_) => {
                if !self.open {
                    self.open = true;
                    self.next_sip = now;
                    // Only readings taken from now on are fresh for this client.
                    robot.fresh_sonar(&mut self.cursor);
                }
            }
            Command::Close(_) => {
                robot.stop();
                self.turn.cancel();
                self.motors = false;
                self.open = false;
                return Flow::Close;
            }
            Command::Enable(on) => {
                self.motors = on;
                if !on {
                    robot.stop();
                    self.turn.cancel();
                }
            }
            Command::SetV(v) => update_limits(robot, |l, m| {
                l.max_trans_vel = positive(mm(v)).min(m.max_trans_vel)
            }),
            Command::SetRv(v) => update_limits(robot, |l, m| {
                l.max_rot_vel = positive(rad(v)).min(m.max_rot_vel)
            }),
            Command::SetA(a) => update_limits(robot, |l, _| match a.signum() {
                1 => l.trans_accel = mm(a),
                -1 => l.trans_decel = -mm(a),
                _ => {}
            }),
            Command::SetRa(a) => update_limits(robot, |l, _| match a.signum() {
                1 => l.rot_accel = rad(a),
                -1 => l.rot_decel = -rad(a),
                _ => {}
            }),
            Command::SetO => robot.reset_odometry(),
            Command::Vel(v) if drive => robot.set_trans_velocity(mm(v)).unwrap_or(()),
            // A new rotation set-point replaces a heading goal (ARCOS: one set-point per axis).
            Command::RVel(w) | Command::Rotate(w) if drive => {
                self.turn.cancel();
                robot.set_rot_velocity(rad(w)).unwrap_or(())
            }
            Command::Vel2 { left, right } if drive => {
                let (v, w) = vel2_to_si(left, right, diff_conv);
                self.turn.cancel();
                robot.set_velocity(v, w).unwrap_or(());
            }
            Command::Head(deg) if drive => self.turn.start(robot, rad(deg), now),
            Command::DHead(deg) if drive => {
                let target = robot.odometry().theta + rad(deg);
                self.turn.start(robot, target, now);
            }
            Command::Move(d) if drive => robot.move_by(mm(d)).unwrap_or(()),
            Command::Vel(_)
            | Command::RVel(_)
            | Command::Rotate(_)
            | Command::Vel2 { .. }
            | Command::Head(_)
            | Command::DHead(_)
            | Command::Move(_) => {}
            // dsh-sim has no emergency deceleration: ESTOP slows down like STOP.
            Command::Stop | Command::EStop => {
                self.turn.cancel();
                robot.stop();
            }
            Command::Sonar(on) => self.sonar = on != 0,
            Command::Config(_) => out.push(self.config_packet(world)),
            sim @ (Command::SimSetPose { .. }
            | Command::SimReset
            | Command::LrfEnable { .. }
            | Command::LrfFovStart { .. }
            | Command::LrfFovEnd { .. }
            | Command::LrfRes { .. }
            | Command::SimCtrl { .. }
            | Command::SimStat(_)
            | Command::SimMessage(_)
            | Command::SimExit(_)) => self.on_sim_command(sim, world, stats, out),
            Command::Unknown { .. } => Counters::bump(&stats.unknown_commands),
        }
        Flow::Continue
    }

    fn restore(&mut self, world: &mut World, held: Held, now: Instant) {
        let Ok(robot) = world.robot_mut(self.robot) else {
            return;
        };
        match held.trans {
            TransCommand::Velocity(v) => robot.set_trans_velocity(v),
            TransCommand::Distance(d) => robot.move_by(d),
        }
        .unwrap_or(());
        match held.rot {
            RotCommand::Velocity(w) => robot.set_rot_velocity(w),
            RotCommand::Heading(h) => robot.set_heading(h),
        }
        .unwrap_or(());
        self.turn.resume(held.turn, now);
    }

    /// The CONFIGpac: MobileSim's values with this robot's model, name and current limits.
    fn config_packet(&self, world: &World) -> Packet {
        let mut config = ConfigPac::mobilesim();
        config.robot_type = self.identity.class.clone();
        config.robot_subtype = self.identity.subclass.clone();
        config.name = self.identity.name.clone();
        config.sip_cycle_ms = u8::try_from(self.sip_cycle.as_millis()).unwrap_or(u8::MAX);
        config.watchdog_ms = self
            .watchdog
            .map_or(0, |w| u16::try_from(w.as_millis()).unwrap_or(u16::MAX));
        config.front_bumps = 5;
        config.rear_bumps = 5;
        if let Ok(robot) = world.robot(self.robot) {
            let l = robot.limits();
            let units = |v: f64| v.round().clamp(0.0, 65535.0) as u16;
            config.trans_vel_max = units(l.max_trans_vel * 1000.0);
            config.trans_accel = units(l.trans_accel * 1000.0);
            config.trans_decel = units(l.trans_decel * 1000.0);
            config.rot_vel_max = units(l.max_rot_vel.to_degrees());
            config.rot_accel = units(l.rot_accel.to_degrees());
            config.rot_decel = units(l.rot_decel.to_degrees());
        }
        config.to_packet()
    }

    /// Time-driven work: the heading law, the watchdog, then the SIP (with the SIMSTAT before it
    /// and the laser scan after it, when asked for).
    pub(crate) fn on_tick(
        &mut self,
        world: &mut World,
        now: Instant,
        stats: &Counters,
        out: &mut Vec<Packet>,
    ) {
        if self.turn.deadline().is_some()
            && let Ok(robot) = world.robot_mut(self.robot)
        {
            self.turn.update(robot, now);
        }
        if !self.open {
            return;
        }
        if let Some(limit) = self.watchdog
            && self.held.is_none()
            && now.duration_since(self.last_packet) > limit
            && let Ok(robot) = world.robot_mut(self.robot)
        {
            let (trans, rot) = robot.commands();
            self.held = Some(Held {
                trans,
                rot,
                turn: self.turn.suspend(now),
            });
            robot.stop();
            Counters::bump(&stats.watchdog_stops);
        }
        if now < self.next_sip {
            return;
        }
        // Keep the 100 ms rhythm, but do not burst to catch up after a stall.
        self.next_sip += self.sip_cycle;
        if self.next_sip <= now {
            self.next_sip = now + self.sip_cycle;
        }
        if self.simstat_every_sip
            && let Some(simstat) = self.simstat(world)
        {
            out.push(simstat);
            Counters::bump(&stats.simstats_sent);
        }
        let Ok(robot) = world.robot(self.robot) else {
            return;
        };
        let fresh = robot.fresh_sonar(&mut self.cursor);
        let flags = SipFlags {
            motors: self.motors,
            sonar: self.sonar,
        };
        out.push(build_sip(robot, flags, &fresh).to_packet());
        Counters::bump(&stats.sips_sent);
        let sent = self.laser_packets(world, out);
        Counters::add(&stats.laser_packets_sent, sent);
    }

    /// The client has gone: leave the robot stopped.
    pub(crate) fn end(&mut self, world: &mut World) {
        if let Ok(robot) = world.robot_mut(self.robot) {
            robot.stop();
        }
        self.turn.cancel();
        self.open = false;
    }
}

/// A limit must stay positive for dsh-sim; 0 or less becomes a tiny positive value.
fn positive(v: f64) -> f64 {
    v.max(1e-3)
}

/// Applies `f` to the robot's limits, with the model's own limits as the ceiling.
fn update_limits(robot: &mut dsh_sim::Robot, f: impl FnOnce(&mut MotionLimits, &MotionLimits)) {
    let ceiling = robot.model().limits;
    let mut limits = robot.limits();
    f(&mut limits, &ceiling);
    robot.set_limits(limits).unwrap_or(());
}

#[cfg(test)]
mod tests;
