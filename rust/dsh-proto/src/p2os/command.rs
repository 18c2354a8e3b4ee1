//! Typed client commands: decoded from packets (given the connection phase) and encodable, so
//! one crate serves both the server and test or legacy-style clients.
use super::args::Arg;
use super::frame::Packet;
use super::wire::{DecodeError, Put, Reader};

/// Command numbers (client to server).
pub mod num {
    pub const SYNC0_PULSE: u8 = 0;
    pub const SYNC1_OPEN: u8 = 1;
    pub const SYNC2_CLOSE: u8 = 2;
    pub const ENABLE: u8 = 4;
    pub const SETA: u8 = 5;
    pub const SETV: u8 = 6;
    pub const SETO: u8 = 7;
    pub const MOVE: u8 = 8;
    pub const ROTATE: u8 = 9;
    pub const SETRV: u8 = 10;
    pub const VEL: u8 = 11;
    pub const HEAD: u8 = 12;
    pub const DHEAD: u8 = 13;
    pub const CONFIG: u8 = 18;
    pub const RVEL: u8 = 21;
    pub const SETRA: u8 = 23;
    pub const SONAR: u8 = 28;
    pub const STOP: u8 = 29;
    pub const VEL2: u8 = 32;
    pub const OLD_LRF_ENABLE: u8 = 35;
    pub const OLD_LRF_CFG_START: u8 = 36;
    pub const OLD_LRF_CFG_END: u8 = 37;
    pub const OLD_LRF_CFG_INC: u8 = 38;
    pub const ESTOP: u8 = 55;
    pub const SIM_SET_POSE: u8 = 224;
    pub const SIM_RESET: u8 = 225;
    pub const SIM_LRF_ENABLE: u8 = 230;
    pub const SIM_LRF_SET_FOV_START: u8 = 231;
    pub const SIM_LRF_SET_FOV_END: u8 = 232;
    pub const SIM_LRF_SET_RES: u8 = 233;
    pub const SIM_CTRL: u8 = 236;
    pub const SIM_STAT: u8 = 237;
    pub const SIM_MESSAGE: u8 = 238;
    pub const SIM_EXIT: u8 = 239;
}

/// Commands 0, 1 and 2 mean SYNC0/1/2 before the handshake and PULSE/OPEN/CLOSE after it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// No handshake completed yet: 0, 1, 2 are SYNC0, SYNC1, SYNC2.
    Sync,
    /// After the SYNC2 reply: 0, 1, 2 are PULSE, OPEN, CLOSE.
    Connected,
}

/// Which numbering a laser command arrived with: SRISim's old 35–38 (what AriaCoda sends) or
/// MobileSim's 230–233 with an optional laser index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LrfVia {
    /// Commands 35–38.
    Old,
    /// Commands 230–233; `index` selects one of several lasers when present.
    Sim { index: Option<u8> },
}

/// A client command. Units are the protocol's: mm, mm/s, degrees, deg/s.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Command {
    Sync0,
    Sync1,
    Sync2,
    /// Keep-alive.
    Pulse,
    /// Start the servers and the SIP stream; ARIA sends 1, Player no argument.
    Open(Option<i32>),
    /// End the session.
    Close(Option<i32>),
    Enable(bool),
    /// Translational acceleration (+) or deceleration (−), mm/s².
    SetA(i32),
    /// Maximum translational velocity, mm/s.
    SetV(i32),
    /// Reset odometry to (0, 0, 0).
    SetO,
    /// Translate a distance, mm.
    Move(i32),
    /// Rotate at deg/s (same as RVEL).
    Rotate(i32),
    /// Maximum rotational velocity, deg/s.
    SetRv(i32),
    /// Translational velocity, mm/s.
    Vel(i32),
    /// Absolute heading, degrees.
    Head(i32),
    /// Heading change relative to the current heading, degrees.
    DHead(i32),
    /// Request a CONFIGpac.
    Config(Option<i32>),
    /// Rotational velocity, deg/s, counter-clockwise positive.
    RVel(i32),
    /// Rotational acceleration (+) or deceleration (−), deg/s².
    SetRa(i32),
    /// Sonar on (non-zero; ARCOS: bit mask of arrays) or off (0).
    Sonar(i32),
    /// Stop translation and rotation with normal deceleration.
    Stop,
    /// Wheel velocities in Vel2Divisor units (mm/s ÷ 20 on Pioneers).
    Vel2 {
        left: i8,
        right: i8,
    },
    /// Stop with maximum deceleration.
    EStop,
    /// Move the true pose (odometry unchanged): mm, mm, degrees.
    SimSetPose {
        x_mm: i32,
        y_mm: i32,
        th_deg: i32,
    },
    /// True pose back to the start, odometry to zero.
    SimReset,
    /// Laser stream: 0 off, 1 old packets (0x60), 2 extended packets (0x61).
    LrfEnable {
        mode: i32,
        via: LrfVia,
    },
    /// Laser field-of-view start, degrees.
    LrfFovStart {
        deg: i32,
        via: LrfVia,
    },
    /// Laser field-of-view end, degrees.
    LrfFovEnd {
        deg: i32,
        via: LrfVia,
    },
    /// Laser increment in hundredths of a degree (MobileSim divides both forms by 100).
    LrfRes {
        centideg: i32,
        via: LrfVia,
    },
    /// A simulator meta-command: the operation code (1 load map, 2 load map as master, 3 clear
    /// master, 4 rotate logs, 5 log state, 6 request SIMINFO, 7 ghost mode) and its raw data.
    SimCtrl {
        op: i32,
        data: Vec<u8>,
    },
    /// SIMSTAT (0x62) requests: 0 stop, 1 send one, 2 send one before every SIP. ARIA's header
    /// documents it without an argument ("reply with a SIMSTAT"); ARIA itself sends 2 and 0.
    SimStat(Option<i32>),
    /// A message for the simulator's log (a string argument, raw bytes).
    SimMessage(Vec<u8>),
    /// Asks the simulator to exit with this code.
    SimExit(Option<i32>),
    /// Any other command, kept raw. A known number here re-decodes as that command.
    Unknown {
        command: u8,
        payload: Vec<u8>,
    },
}

impl Command {
    /// Decodes a client packet. Unknown numbers give [`Command::Unknown`]; a known command with
    /// an unusable argument is an error (the server drops and counts it).
    pub fn from_packet(packet: &Packet, phase: Phase) -> Result<Command, DecodeError> {
        use num::*;
        let payload = packet.payload.as_slice();
        let arg = || Arg::parse(payload);
        let int = || match arg()? {
            Arg::Int(v) => Ok(v),
            _ => Err(DecodeError::ExpectedInt(packet.kind)),
        };
        let opt_int = || Ok::<_, DecodeError>(arg()?.int());
        let string = || match arg()? {
            Arg::Str(s) => Ok(s),
            _ => Err(DecodeError::ExpectedStr(packet.kind)),
        };
        let sim = || -> Result<LrfVia, DecodeError> {
            // The optional index byte follows the three bytes of the integer argument.
            Ok(LrfVia::Sim {
                index: payload.get(3).copied(),
            })
        };
        Ok(match (packet.kind, phase) {
            (SYNC0_PULSE, Phase::Sync) => Command::Sync0,
            (SYNC1_OPEN, Phase::Sync) => Command::Sync1,
            (SYNC2_CLOSE, Phase::Sync) => Command::Sync2,
            (SYNC0_PULSE, Phase::Connected) => Command::Pulse,
            (SYNC1_OPEN, Phase::Connected) => Command::Open(opt_int()?),
            (SYNC2_CLOSE, Phase::Connected) => Command::Close(opt_int()?),
            (ENABLE, _) => Command::Enable(int()? != 0),
            (SETA, _) => Command::SetA(int()?),
            (SETV, _) => Command::SetV(int()?),
            (SETO, _) => Command::SetO,
            (MOVE, _) => Command::Move(int()?),
            (ROTATE, _) => Command::Rotate(int()?),
            (SETRV, _) => Command::SetRv(int()?),
            (VEL, _) => Command::Vel(int()?),
            (HEAD, _) => Command::Head(int()?),
            (DHEAD, _) => Command::DHead(int()?),
            (CONFIG, _) => Command::Config(opt_int()?),
            (RVEL, _) => Command::RVel(int()?),
            (SETRA, _) => Command::SetRa(int()?),
            (SONAR, _) => Command::Sonar(int()?),
            (STOP, _) => Command::Stop,
            (VEL2, _) => {
                // ARIA packs (left << 8) + right into one signed 16-bit value, sent as sign +
                // magnitude: rebuild the 16 bits, then split them.
                let [left, right] = (int()? as i16).to_be_bytes();
                Command::Vel2 {
                    left: left as i8,
                    right: right as i8,
                }
            }
            (ESTOP, _) => Command::EStop,
            (SIM_SET_POSE, _) => {
                let mut r = Reader::new(payload);
                r.u8("argument type")?;
                Command::SimSetPose {
                    x_mm: r.i32("x")?,
                    y_mm: r.i32("y")?,
                    th_deg: r.i32("theta")?,
                }
            }
            (SIM_RESET, _) => Command::SimReset,
            (OLD_LRF_ENABLE, _) => Command::LrfEnable {
                mode: int()?,
                via: LrfVia::Old,
            },
            (OLD_LRF_CFG_START, _) => Command::LrfFovStart {
                deg: int()?,
                via: LrfVia::Old,
            },
            (OLD_LRF_CFG_END, _) => Command::LrfFovEnd {
                deg: int()?,
                via: LrfVia::Old,
            },
            (OLD_LRF_CFG_INC, _) => Command::LrfRes {
                centideg: int()?,
                via: LrfVia::Old,
            },
            (SIM_LRF_ENABLE, _) => Command::LrfEnable {
                mode: int()?,
                via: sim()?,
            },
            (SIM_LRF_SET_FOV_START, _) => Command::LrfFovStart {
                deg: int()?,
                via: sim()?,
            },
            (SIM_LRF_SET_FOV_END, _) => Command::LrfFovEnd {
                deg: int()?,
                via: sim()?,
            },
            (SIM_LRF_SET_RES, _) => Command::LrfRes {
                centideg: int()?,
                via: sim()?,
            },
            (SIM_CTRL, _) => Command::SimCtrl {
                op: int()?,
                // The operation's data follows the three bytes of the integer argument.
                data: payload.get(3..).unwrap_or_default().to_vec(),
            },
            (SIM_STAT, _) => Command::SimStat(opt_int()?),
            (SIM_MESSAGE, _) => Command::SimMessage(string()?),
            (SIM_EXIT, _) => Command::SimExit(opt_int()?),
            (command, _) => Command::Unknown {
                command,
                payload: payload.to_vec(),
            },
        })
    }

    /// The command as a packet, encoded the way ARIA encodes it.
    pub fn to_packet(&self) -> Packet {
        use num::*;
        let simple = |kind: u8, arg: Arg| {
            let mut payload = Vec::new();
            arg.encode(&mut payload);
            Packet::new(kind, payload)
        };
        let int = |kind: u8, v: i32| simple(kind, Arg::Int(v));
        let opt = |kind: u8, v: &Option<i32>| simple(kind, v.map_or(Arg::None, Arg::Int));
        let laser = |old: u8, new: u8, v: i32, via: &LrfVia| match via {
            LrfVia::Old => int(old, v),
            LrfVia::Sim { index } => {
                let mut p = int(new, v);
                p.payload.extend(index.iter());
                p
            }
        };
        match self {
            Command::Sync0 | Command::Pulse => simple(SYNC0_PULSE, Arg::None),
            Command::Sync1 => simple(SYNC1_OPEN, Arg::None),
            Command::Sync2 => simple(SYNC2_CLOSE, Arg::None),
            Command::Open(v) => opt(SYNC1_OPEN, v),
            Command::Close(v) => opt(SYNC2_CLOSE, v),
            Command::Enable(on) => int(ENABLE, i32::from(*on)),
            Command::SetA(v) => int(SETA, *v),
            Command::SetV(v) => int(SETV, *v),
            Command::SetO => simple(SETO, Arg::None),
            Command::Move(v) => int(MOVE, *v),
            Command::Rotate(v) => int(ROTATE, *v),
            Command::SetRv(v) => int(SETRV, *v),
            Command::Vel(v) => int(VEL, *v),
            Command::Head(v) => int(HEAD, *v),
            Command::DHead(v) => int(DHEAD, *v),
            Command::Config(v) => opt(CONFIG, v),
            Command::RVel(v) => int(RVEL, *v),
            Command::SetRa(v) => int(SETRA, *v),
            Command::Sonar(v) => int(SONAR, *v),
            Command::Stop => simple(STOP, Arg::None),
            Command::Vel2 { left, right } => {
                let packed = i16::from_be_bytes([*left as u8, *right as u8]);
                int(VEL2, i32::from(packed))
            }
            Command::EStop => simple(ESTOP, Arg::None),
            Command::SimSetPose { x_mm, y_mm, th_deg } => {
                // MobileSim ignores the type byte; send 0x3B as the reference's byte-exact example does.
                let mut payload = vec![0x3B];
                payload.put_i32(*x_mm);
                payload.put_i32(*y_mm);
                payload.put_i32(*th_deg);
                Packet::new(SIM_SET_POSE, payload)
            }
            Command::SimReset => simple(SIM_RESET, Arg::None),
            Command::LrfEnable { mode, via } => laser(OLD_LRF_ENABLE, SIM_LRF_ENABLE, *mode, via),
            Command::LrfFovStart { deg, via } => {
                laser(OLD_LRF_CFG_START, SIM_LRF_SET_FOV_START, *deg, via)
            }
            Command::LrfFovEnd { deg, via } => {
                laser(OLD_LRF_CFG_END, SIM_LRF_SET_FOV_END, *deg, via)
            }
            Command::LrfRes { centideg, via } => {
                laser(OLD_LRF_CFG_INC, SIM_LRF_SET_RES, *centideg, via)
            }
            Command::SimCtrl { op, data } => {
                let mut p = int(SIM_CTRL, *op);
                p.payload.extend_from_slice(data);
                p
            }
            Command::SimStat(v) => opt(SIM_STAT, v),
            Command::SimMessage(text) => simple(SIM_MESSAGE, Arg::Str(text.clone())),
            Command::SimExit(v) => opt(SIM_EXIT, v),
            Command::Unknown { command, payload } => Packet::new(*command, payload.clone()),
        }
    }

    /// The framed bytes of [`Command::to_packet`].
    pub fn to_bytes(&self) -> Vec<u8> {
        self.to_packet().to_bytes()
    }
}
