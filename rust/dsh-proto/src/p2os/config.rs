//! The CONFIGpac (type 0x20), the reply to CONFIG: its fields in ARIA's reading order.
//!
//! The field list is written once, in the macro call below; the struct, the encoder and the
//! decoder are generated from it, so the order cannot drift between them. A packet that ends
//! early decodes the missing fields as 0 or "", which is what ARIA does.
use super::frame::Packet;
use super::types::CONFIG;
use super::wire::{Put, Reader};

macro_rules! config_fields {
    ($( $(#[$doc:meta])* $name:ident : $kind:ident = $mobilesim:expr ),* $(,)?) => {
        /// A CONFIGpac. [`ConfigPac::mobilesim`] holds the values MobileSim sends.
        #[derive(Debug, Clone, PartialEq, Eq, Default)]
        pub struct ConfigPac {
            $( $(#[$doc])* pub $name: config_fields!(@ty $kind), )*
        }

        impl ConfigPac {
            /// The values MobileSim sends (serial `SIM`, watchdog 2000 ms, 100 ms SIP cycle).
            pub fn mobilesim() -> Self {
                Self { $( $name: config_fields!(@val $kind, $mobilesim), )* }
            }

            /// The packet, every field in order.
            pub fn to_packet(&self) -> Packet {
                let mut p = Vec::with_capacity(128);
                $( config_fields!(@put $kind, p, &self.$name); )*
                Packet::new(CONFIG, p)
            }

            /// Decodes a CONFIGpac payload, reading 0 or "" for fields missing at the end.
            pub fn from_payload(payload: &[u8]) -> Self {
                let mut r = Reader::new(payload);
                Self { $( $name: config_fields!(@get $kind, r), )* }
            }
        }
    };
    (@ty Str) => { String };
    (@ty U8) => { u8 };
    (@ty U16) => { u16 };
    (@ty I16) => { i16 };
    (@val Str, $v:expr) => { String::from($v) };
    (@val $kind:ident, $v:expr) => { $v };
    (@put Str, $p:ident, $v:expr) => { $p.put_cstr($v) };
    (@put U8, $p:ident, $v:expr) => { $p.put_u8(*$v) };
    (@put U16, $p:ident, $v:expr) => { $p.put_u16(*$v) };
    (@put I16, $p:ident, $v:expr) => { $p.put_i16(*$v) };
    // A string cut by the end of the packet keeps what arrived.
    (@get Str, $r:ident) => {
        $r.cstr("").unwrap_or_else(|_| {
            let rest = $r.bytes($r.remaining(), "").unwrap_or_default();
            String::from_utf8_lossy(rest).into_owned()
        })
    };
    (@get U8, $r:ident) => { $r.u8("").unwrap_or(0) };
    (@get U16, $r:ident) => { $r.u16("").unwrap_or(0) };
    (@get I16, $r:ident) => { $r.i16("").unwrap_or(0) };
}

config_fields! {
    /// Robot class, e.g. `Pioneer`.
    robot_type: Str = "Pioneer",
    robot_subtype: Str = "p3dx",
    /// `SIM` makes ARIA treat the server as a simulator.
    serial_number: Str = "SIM",
    four_mots: U8 = 0,
    rot_vel_top: U16 = 9999,
    trans_vel_top: U16 = 9999,
    rot_accel_top: U16 = 9999,
    trans_accel_top: U16 = 9999,
    pwm_max: U16 = 400,
    name: Str = "MobileSim",
    sip_cycle_ms: U8 = 100,
    host_baud: U8 = 0,
    aux1_baud: U8 = 0,
    has_gripper: U16 = 0,
    front_sonar: U16 = 1,
    /// One byte, unlike `front_sonar`.
    rear_sonar: U8 = 1,
    low_battery: U16 = 0,
    rev_count: U16 = 0,
    watchdog_ms: U16 = 2000,
    normal_mpacs: U8 = 0,
    stall_val: U16 = 0,
    stall_count: U16 = 0,
    joy_vel: U16 = 0,
    joy_rot_vel: U16 = 0,
    /// Current limit, deg/s.
    rot_vel_max: U16 = 150,
    /// Current limit, mm/s.
    trans_vel_max: U16 = 3000,
    rot_accel: U16 = 100,
    rot_decel: U16 = 100,
    rot_kp: U16 = 0,
    rot_kv: U16 = 0,
    rot_ki: U16 = 0,
    trans_accel: U16 = 300,
    trans_decel: U16 = 300,
    trans_kp: U16 = 0,
    trans_kv: U16 = 0,
    trans_ki: U16 = 0,
    front_bumps: U8 = 0,
    rear_bumps: U8 = 0,
    charger: U8 = 0,
    sonar_cycle_ms: U8 = 0,
    auto_baud: U8 = 2,
    gyro_type: U8 = 0,
    drift_factor: I16 = 0,
    aux2_baud: U8 = 0,
    aux3_baud: U8 = 0,
    ticks_mm: U16 = 0,
    shutdown_voltage: U16 = 0,
    /// `S.` marks the simulator.
    firmware_version: Str = "S.0",
    gyro_cw: U16 = 0,
    gyro_ccw: U16 = 0,
    kinematics_delay_ms: U8 = 0,
    lat_vel_top: U16 = 9999,
    lat_accel_top: U16 = 9999,
    lat_vel_max: U16 = 3000,
    lat_accel: U16 = 300,
    lat_decel: U16 = 300,
    /// The last field MobileSim sends.
    powerbot_charge_threshold: U16 = 0,
}
