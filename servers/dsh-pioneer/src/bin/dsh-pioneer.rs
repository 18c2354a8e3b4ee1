//! Thin command-line entry: `dsh-pioneer [--map FILE] [--robots N] [--port 8101] [--bind ADDR]
//! [--model p2dx|p3dx|p3at] [--seed N] [--verbose]`, the same options as `dsh sim`.
use std::process::ExitCode;

use dsh_pioneer::{SimSetup, serve};

const USAGE: &str = "usage: dsh-pioneer [--map FILE] [--robots N] [--port 8101] [--bind 127.0.0.1] \
                     [--model p2dx|p3dx|p3at] [--seed N] [--verbose]";

fn parse(mut args: impl Iterator<Item = String>) -> Result<SimSetup, String> {
    let mut setup = SimSetup::default();
    while let Some(flag) = args.next() {
        if flag == "--verbose" {
            setup.port.verbose = true;
            continue;
        }
        if flag == "--help" || flag == "-h" {
            return Err(String::new());
        }
        let value = args.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let bad = |what: &str| format!("{flag}: not {what}: {value:?}");
        match flag.as_str() {
            "--map" => setup.map = Some(value.into()),
            "--robots" => setup.robots = value.parse().map_err(|_| bad("a number of robots"))?,
            "--port" => setup.port.base_port = value.parse().map_err(|_| bad("a TCP port"))?,
            "--bind" => setup.port.bind = value.parse().map_err(|_| bad("an IP address"))?,
            "--model" => setup.model = value,
            "--seed" => setup.seed = value.parse().map_err(|_| bad("a seed"))?,
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    Ok(setup)
}

fn main() -> ExitCode {
    let setup = match parse(std::env::args().skip(1)) {
        Ok(setup) => setup,
        Err(message) => {
            if !message.is_empty() {
                dsh_base::log::warn!("dsh-pioneer", "{message}");
            }
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    let port = match serve(&setup) {
        Ok(port) => port,
        Err(e) => {
            dsh_base::log::warn!("dsh-pioneer", "{e}");
            return ExitCode::FAILURE;
        }
    };
    for (n, addr) in port.addresses().iter().enumerate() {
        println!("robot {n} ({}): {addr}", setup.model);
    }
    println!("serving; Ctrl-C to stop");
    // The port's threads do the work; Ctrl-C ends the process and the OS closes the sockets.
    loop {
        std::thread::park();
    }
}
