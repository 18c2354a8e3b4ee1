//! The simulator commands: what a client may ask of a simulator beyond a real robot, as
//! MobileSim's `EmulatePioneer::handleCommand` answers them, and the packets they start.
//!
//! | command | here |
//! |---|---|
//! | SIM_SET_POSE (224) | moves the true pose; odometry unchanged |
//! | SIM_RESET (225) | true pose back to the start, robot stopped, odometry (0, 0, 0) |
//! | 35–38 and SIM_LRF_* (230–233) | the in-band laser (0x60 / 0x61 after each SIP); laser 0 only |
//! | SIM_STAT (237) | 0 stop, 1 (or no argument) one SIMSTAT now, 2 one before every SIP |
//! | SIM_MESSAGE (238) | written to the port's log (`--verbose`) |
//! | SIM_CTRL (236) | ignored and counted, see below |
//! | SIM_EXIT (239) | ignored and counted, see below |
//!
//! SIM_CTRL's operations act on the simulator as a whole: loading another map (1, 2, 3) would
//! change the world under every robot's client, and the map is the operator's choice
//! (`dsh sim --map`); there are no log files to rotate or log into (4, 5); SIMINFO (6) and ghost
//! mode (7) are not used by the ARIA programs we serve. SIM_EXIT would let one client stop the
//! port that other robots' clients share; the operator stops it (Ctrl-C). SIM_MODEL_CONFIG (226)
//! describes a robot model MobileSim's commercial build creates on the fly; it stays an unknown
//! command.
use dsh_proto::p2os::{Command, LaserFormat, LaserPacket, LaserReading, LrfVia, Packet, SimStat};
use dsh_sim::{Pose, World};

use super::Session;
use crate::stats::Counters;

impl Session {
    /// Handles one of the simulator commands listed above.
    pub(super) fn on_sim_command(
        &mut self,
        command: Command,
        world: &mut World,
        stats: &Counters,
        out: &mut Vec<Packet>,
    ) {
        let rad = |v: i32| f64::from(v).to_radians();
        match command {
            Command::SimSetPose { x_mm, y_mm, th_deg } => {
                let pose = Pose::new(
                    f64::from(x_mm) / 1000.0,
                    f64::from(y_mm) / 1000.0,
                    rad(th_deg),
                );
                world.teleport(self.robot, pose).unwrap_or(());
            }
            Command::SimReset => {
                self.turn.cancel();
                world.reset_robot(self.robot).unwrap_or(());
            }
            Command::LrfEnable { mode, via } => {
                self.laser.mode = mode;
                self.laser_via(via);
            }
            Command::LrfFovStart { deg, .. } => self.laser.start_deg = f64::from(deg),
            Command::LrfFovEnd { deg, .. } => self.laser.end_deg = f64::from(deg),
            Command::LrfRes { centideg, .. } => {
                self.laser.increment_deg = f64::from(centideg) / 100.0
            }
            Command::SimStat(mode) => match mode {
                Some(0) => self.simstat_every_sip = false,
                // ARIA's ArCommands.h documents SIM_STAT without an argument as "reply with a
                // SIMSTAT"; MobileSim reads a missing argument as 0. The header is what client
                // authors read, so no argument sends one.
                None | Some(1) => {
                    if let Some(simstat) = self.simstat(world) {
                        out.push(simstat);
                        Counters::bump(&stats.simstats_sent);
                    }
                }
                Some(2) => self.simstat_every_sip = true,
                Some(_) => Counters::bump(&stats.bad_arguments),
            },
            Command::SimMessage(text) => {
                // MobileSim shows it in its log; it stops at a NUL as a C string does.
                let end = text.iter().position(|&b| b == 0).unwrap_or(text.len());
                let text = String::from_utf8_lossy(&text[..end]);
                dsh_base::log::info!(
                    "dsh-pioneer",
                    "robot {}: message from the client: {text}",
                    self.robot.0
                );
            }
            Command::SimCtrl { .. } | Command::SimExit(_) => {
                Counters::bump(&stats.ignored_sim_commands)
            }
            _ => {}
        }
    }

    /// Only laser 0 exists; a request for another index is ignored.
    fn laser_via(&mut self, via: LrfVia) {
        if let LrfVia::Sim { index: Some(i) } = via
            && i != 0
        {
            self.laser.mode = 0;
        }
    }

    /// The SIMSTAT for this robot now: its true pose, and the world's step as the simulated,
    /// the intended and the last interval (the clock thread paces steps in real time and does
    /// not report how long each took). No GPS (no map here is georeferenced) and no
    /// odometry-error data (dsh-sim keeps its error factors to itself), as MobileSim sends over
    /// a plain map; flag bit 2 stays clear because ARIA's `ArSimUtil` would read the odometry
    /// error from the GPS fields without bit 1.
    pub(super) fn simstat(&self, world: &World) -> Option<Packet> {
        let pose = world.robot(self.robot).ok()?.pose();
        let int4 = |v: f64| v.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32;
        let interval_ms = (world.dt() * 1000.0).round().clamp(0.0, 65535.0) as u16;
        let stat = SimStat::pose_only(
            int4(pose.x * 1000.0),
            int4(pose.y * 1000.0),
            int4(pose.theta.to_degrees()),
            interval_ms,
        );
        Some(stat.to_packet())
    }

    /// The laser scan a client asked for, as the packets that follow a SIP; returns how many.
    pub(super) fn laser_packets(&mut self, world: &World, out: &mut Vec<Packet>) -> u64 {
        if !matches!(self.laser.mode, 1 | 2) {
            return 0;
        }
        let (config, first, count) = self.laser.plan();
        let Ok(robot) = world.robot(self.robot) else {
            return 0;
        };
        let Ok(scan) = world.laser_scan(self.robot, &config) else {
            return 0;
        };
        let pose = robot.pose();
        let moved = self.last_scan_pose != Some(pose);
        self.last_scan_pose = Some(pose);
        let format = if self.laser.mode == 2 {
            LaserFormat::Extended {
                laser_index: 0,
                moved,
            }
        } else {
            let odometry = robot.odometry();
            let clamp = |v: f64| v.round().clamp(-32768.0, 32767.0) as i16;
            LaserFormat::Old {
                x: clamp(odometry.x * 1000.0),
                y: clamp(odometry.y * 1000.0),
                th: clamp(odometry.theta.to_degrees()),
            }
        };
        let readings: Vec<LaserReading> = scan
            .ranges
            .iter()
            .skip(first)
            .take(count)
            .map(|r| LaserReading {
                range_mm: (r * 1000.0).round().clamp(0.0, 65535.0) as u16,
                reflectance: 0,
            })
            .collect();
        let packets = LaserPacket::split_scan(format, &readings);
        let n = packets.len() as u64;
        out.extend(packets.iter().map(LaserPacket::to_packet));
        n
    }
}
