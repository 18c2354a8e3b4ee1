//! `dsh-camera-server [--source pattern|FILE] [--bind IP] [--port N] [--rate HZ] [--verbose]`:
//! runs oculo until killed. `--rate` is the camera's frames per second (30; 0 answers every
//! request at once, unpaced).
use std::net::{IpAddr, SocketAddr};
use std::path::Path;
use std::process::ExitCode;

use dsh_camera_server::{
    CameraServer, CameraServerConfig, DEFAULT_RATE_HZ, FrameSource, Pattern, Still, file,
};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            dsh_base::log::warn!("dsh-camera-server", "{e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let mut source = "pattern".to_owned();
    let mut ip: IpAddr = [127, 0, 0, 1].into();
    let mut port = 3001u16;
    let mut rate_hz = DEFAULT_RATE_HZ;
    let mut verbose = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--source" => source = value()?,
            "--bind" => ip = value()?.parse().map_err(|e| format!("--bind: {e}"))?,
            "--port" => port = value()?.parse().map_err(|e| format!("--port: {e}"))?,
            "--rate" => rate_hz = value()?.parse().map_err(|e| format!("--rate: {e}"))?,
            "--verbose" => verbose = true,
            other => return Err(format!("unknown option {other}")),
        }
    }
    let source: Box<dyn FrameSource> = if source == "pattern" {
        Box::new(Pattern::source())
    } else {
        Box::new(Still::new(
            file::load(Path::new(&source)).map_err(|e| e.to_string())?,
        ))
    };
    let config = CameraServerConfig {
        bind: SocketAddr::new(ip, port),
        rate_hz,
        verbose,
        ..CameraServerConfig::default()
    };
    let server = CameraServer::start(config, source).map_err(|e| e.to_string())?;
    println!("oculo: {}", server.address());
    loop {
        std::thread::park();
    }
}
