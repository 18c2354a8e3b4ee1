//! `dsh serve --ros2`: the simulator (with its Pioneer ports, as `dsh sim`) and every robot of
//! it published over ROS 2 by `dsh-ros2`'s bridge, in place of otos and oculo.
use dsh_pioneer::{PortConfig, SimSetup};
use dsh_ros2::{BridgeConfig, SimBridge};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::{PyServers, bind_addr, secs, start, stats_dict};
use crate::errors;
use crate::ros2::ros2_config;

/// The simulator with ``robots`` robots, each served on P2OS from ``sim_port`` + n and over
/// ROS 2 (topics and frames: docs/ros2.md). ``domain`` and ``range`` (``"localhost"``, the
/// default, or ``"subnet"``) override ``ROS_DOMAIN_ID`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE``;
/// ``watchdog`` stops a robot whose ``cmd_vel`` went silent; ``map_tf`` publishes the ground
/// truth ``map`` -> ``odom``; ``stamped`` reads ``cmd_vel`` as ``TwistStamped``; ``balls`` as
/// ``serve_all``'s.
#[pyfunction]
#[pyo3(signature = (*, map=None, model="p2dx", robots=1, seed=0, bind="127.0.0.1", sim_port=8101, watchdog=1.0, domain=None, range=None, map_tf=true, stamped=false, verbose=false, balls=Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub(super) fn serve_ros2(
    py: Python<'_>,
    map: Option<std::path::PathBuf>,
    model: &str,
    robots: usize,
    seed: u64,
    bind: &str,
    sim_port: u16,
    watchdog: f64,
    domain: Option<u16>,
    range: Option<&str>,
    map_tf: bool,
    stamped: bool,
    verbose: bool,
    balls: Vec<crate::sim::BallArgs>,
) -> PyResult<PyServers> {
    let balls: Vec<_> = balls.into_iter().map(crate::sim::ball_spec).collect();
    if !(1..=64).contains(&robots) {
        return Err(errors::invalid(format!(
            "robots must be 1 to 64, not {robots}"
        )));
    }
    let at = bind_addr(bind, sim_port)?;
    let config = BridgeConfig {
        ros2: ros2_config(domain, range)?,
        watchdog: secs(watchdog, "watchdog")?,
        map_tf,
        stamped_cmd_vel: stamped,
        ..BridgeConfig::default()
    };
    let setup = SimSetup {
        map,
        robots,
        model: model.to_owned(),
        seed,
        port: PortConfig {
            bind: at.ip(),
            base_port: at.port(),
            verbose,
            ..PortConfig::default()
        },
        ..SimSetup::default()
    };
    start(py, move |r| {
        let sim = dsh_pioneer::serve(&setup).map_err(errors::serve(at, robots))?;
        let world = r.sim.insert(sim).world();
        super::add_balls(&world, &balls)?;
        r.ros2 = Some(SimBridge::start(world, config).map_err(errors::to_py)?);
        Ok(())
    })
}

/// The bridge's counters, and its domain.
pub(super) fn stats<'py>(py: Python<'py>, b: &SimBridge) -> PyResult<Bound<'py, PyDict>> {
    let d = stats_dict(py, b.stats().named())?;
    d.set_item("domain", b.domain())?;
    Ok(d)
}
