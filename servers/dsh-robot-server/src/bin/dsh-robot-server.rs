//! `dsh-robot-server [--robot tcp:HOST:PORT|serial:DEV[:BAUD]] [--bind IP] [--port N]
//! [--laser-181] [--verbose]`: runs otos until killed (`--laser-181`: every laser reading, not
//! JDE's 180).
use std::net::{IpAddr, SocketAddr};
use std::process::ExitCode;

use dsh_robot_server::{RobotLink, RobotServer, RobotServerConfig};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            dsh_base::log::warn!("dsh-robot-server", "{e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let mut robot = RobotLink::Tcp("127.0.0.1:8101".into());
    let mut ip: IpAddr = [127, 0, 0, 1].into();
    let mut port = 3000u16;
    let mut verbose = false;
    let mut laser_181 = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--robot" => robot = RobotLink::parse(&value()?)?,
            "--bind" => ip = value()?.parse().map_err(|e| format!("--bind: {e}"))?,
            "--port" => port = value()?.parse().map_err(|e| format!("--port: {e}"))?,
            "--verbose" => verbose = true,
            "--laser-181" => laser_181 = true,
            other => return Err(format!("unknown option {other}")),
        }
    }
    let mut config = RobotServerConfig::new(robot);
    config.bind = SocketAddr::new(ip, port);
    config.verbose = verbose;
    config.laser_181 = laser_181;
    let server = RobotServer::start(config).map_err(|e| e.to_string())?;
    println!("otos: {}", server.address());
    loop {
        std::thread::park();
    }
}
