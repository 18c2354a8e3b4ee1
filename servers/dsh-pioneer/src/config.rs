//! What to serve and how: the port settings, and the simulator setup the `dsh sim` command
//! builds a world from (map, number of robots, model).
use std::fmt;
use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;
use std::time::Duration;

use dsh_sim::{MapError, OdometryConfig, RobotModel, SimError, World, WorldConfig, load_map};

/// Settings of the Pioneer port.
#[derive(Debug, Clone, PartialEq)]
pub struct PortConfig {
    /// Address to listen on; 127.0.0.1 unless told otherwise.
    pub bind: IpAddr,
    /// TCP port of robot 0; robot n listens on `base_port + n`. 0 gives every robot an
    /// ephemeral port (see [`crate::PioneerPort::addresses`]).
    pub base_port: u16,
    /// Name in the SYNC2 reply and CONFIGpac. `MobileSim` makes ARIA treat us as a simulator
    /// and ask for the in-band laser, which this port provides.
    pub name: String,
    /// Class in the SYNC2 reply.
    pub class: String,
    /// SIP period (MobileSim and ARCOS: 100 ms).
    pub sip_cycle: Duration,
    /// Stop the robot after this much silence, resume on the next packet (ARCOS: 2 s);
    /// `None` disables it.
    pub watchdog: Option<Duration>,
    /// Log connections to stderr.
    pub verbose: bool,
}

impl Default for PortConfig {
    fn default() -> Self {
        Self {
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            base_port: 8101,
            name: "MobileSim".into(),
            class: "Pioneer".into(),
            sip_cycle: Duration::from_millis(100),
            watchdog: Some(Duration::from_secs(2)),
            verbose: false,
        }
    }
}

/// A simulator to build and serve: the `dsh sim` options.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSetup {
    /// ARIA `.map` file; the built-in office when `None`.
    pub map: Option<PathBuf>,
    /// Number of robots (at least 1).
    pub robots: usize,
    /// `p2dx`, `p3dx` or `p3at`.
    pub model: String,
    /// World seed (sensor noise, odometry error).
    pub seed: u64,
    /// How the robots' odometry errs (dsh-sim's default: MobileSim's noise on each update; a
    /// fixed error drifts as a worn robot does).
    pub odometry: OdometryConfig,
    pub port: PortConfig,
}

impl Default for SimSetup {
    fn default() -> Self {
        Self {
            map: None,
            robots: 1,
            model: "p2dx".into(),
            seed: 0,
            odometry: OdometryConfig::default(),
            port: PortConfig::default(),
        }
    }
}

impl SimSetup {
    /// The world: the map, and the robots at its home. Robot 0 stands on the home pose when it
    /// is free; every further robot on the nearest free spot around it, with the same heading
    /// (dsh-sim's `World::add_robot_at_home`, the search the Python API's `add_robot` uses), so
    /// no robot starts inside a wall or another robot. The caller may teleport them afterwards.
    pub fn build_world(&self) -> Result<World, ServeError> {
        let model = RobotModel::by_name(&self.model)
            .ok_or_else(|| ServeError::UnknownModel(self.model.clone()))?;
        if self.robots == 0 {
            return Err(ServeError::NoRobots);
        }
        let config = WorldConfig {
            seed: self.seed,
            odometry: self.odometry,
            ..WorldConfig::default()
        };
        let mut world = match &self.map {
            Some(path) => World::new(load_map(path).map_err(ServeError::Map)?, config),
            None => World::office(config),
        };
        for _ in 0..self.robots {
            world
                .add_robot_at_home(model.clone())
                .map_err(ServeError::Sim)?;
        }
        Ok(world)
    }
}

/// Why the port could not start.
#[derive(Debug)]
pub enum ServeError {
    Map(MapError),
    UnknownModel(String),
    NoRobots,
    Sim(SimError),
    /// A port number past 65535 (`base_port + n`).
    PortRange {
        base: u16,
        robots: usize,
    },
    Io(std::io::Error),
}

impl fmt::Display for ServeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Map(e) => write!(f, "cannot load the map: {e}"),
            Self::UnknownModel(m) => write!(f, "unknown robot model {m:?} (p2dx, p3dx or p3at)"),
            Self::NoRobots => write!(f, "the world has no robots to serve"),
            Self::Sim(e) => write!(f, "cannot place the robots: {e}"),
            Self::PortRange { base, robots } => {
                write!(f, "{robots} robots from port {base} run past port 65535")
            }
            Self::Io(e) => write!(f, "cannot listen: {e}"),
        }
    }
}

impl std::error::Error for ServeError {}

impl From<std::io::Error> for ServeError {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}
