//! Bindings for the servers benchmark (`dsh bench servers`) and the camera's pace
//! (`dsh bench camera`), measured in Rust.
use std::net::SocketAddr;

use dsh_camera_server::{FrameSource, Pattern};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;
use crate::servers::{secs, sim_camera, simulator};

/// The servers benchmark, measured in Rust: reading latency with ``clients`` encoder
/// subscribers (``readings`` SIPs every ``period`` s), frames/s beside plain loopback TCP for
/// ``budget`` s each, and resident memory per client over ``memory_clients`` clients.
#[pyfunction]
#[pyo3(signature = (*, clients=64, readings=200, period=0.005, budget=1.0, memory_clients=200))]
pub(super) fn bench_servers<'py>(
    py: Python<'py>,
    clients: usize,
    readings: usize,
    period: f64,
    budget: f64,
    memory_clients: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let period = secs(period, "period")?;
    let budget = secs(budget, "budget")?;
    let (latency, baseline, frames, memory) = py
        .detach(|| -> std::io::Result<_> {
            Ok((
                dsh_bench::servers::latency(clients, readings, period)?,
                dsh_bench::servers::fanout_baseline(clients, readings, period)?,
                dsh_bench::camera::frames(budget)?,
                dsh_bench::servers::memory_per_client(memory_clients)?,
            ))
        })
        .map_err(errors::io("the servers benchmark", None))?;
    let d = PyDict::new(py);
    d.set_item("clients", latency.clients)?;
    d.set_item("readings", latency.readings)?;
    d.set_item("samples", latency.samples_us.len())?;
    d.set_item("latency_p50_us", latency.quantile(0.5))?;
    d.set_item("latency_p99_us", latency.quantile(0.99))?;
    d.set_item("latency_max_us", latency.quantile(1.0))?;
    d.set_item("dropped", latency.dropped)?;
    d.set_item("baseline_p50_us", baseline.quantile(0.5))?;
    d.set_item("baseline_p99_us", baseline.quantile(0.99))?;
    d.set_item("frame_bytes", frames.frame_bytes)?;
    d.set_item("oculo_fps", frames.oculo_fps)?;
    d.set_item("tcp_request_fps", frames.tcp_request_fps)?;
    d.set_item("tcp_stream_fps", frames.tcp_stream_fps)?;
    d.set_item("memory_clients", memory_clients)?;
    d.set_item("bytes_per_client", memory)?;
    Ok(d)
}

/// The camera's pace: for each count in ``clients``, that many greedy clients (each asks for
/// the next 320x240 colour frame the moment one lands) at ``rate`` Hz and then unpaced (rate
/// 0), ``budget`` s each, over ``source`` ("sim": the simulated robot's camera, or
/// "pattern"). One dict per run: ``rate``, ``clients``, ``seconds``, ``server_cpu`` (CPU time
/// of the server's threads over wall time), ``fps`` and ``missed`` per client,
/// ``rendered_per_s``, ``bytes_per_s``.
#[pyfunction]
#[pyo3(signature = (*, source="sim", rate=30.0, clients=vec![1, 4], budget=3.0))]
pub(super) fn bench_camera<'py>(
    py: Python<'py>,
    source: &str,
    rate: f64,
    clients: Vec<usize>,
    budget: f64,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let budget = secs(budget, "budget")?;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(errors::invalid(format!(
            "rate must be positive Hz, not {rate}"
        )));
    }
    let port = match source {
        "sim" => Some(simulator(
            None,
            "p2dx",
            0,
            SocketAddr::new([127, 0, 0, 1].into(), 0),
            false,
        )?),
        "pattern" => None,
        other => {
            return Err(errors::invalid(format!(
                "source must be 'sim' or 'pattern', not {other:?}"
            )));
        }
    };
    let make = || -> Box<dyn FrameSource> {
        match &port {
            Some(p) => sim_camera(p),
            None => Box::new(Pattern::source()),
        }
    };
    let mut runs = Vec::new();
    for &n in &clients {
        for r in [rate, 0.0] {
            let frames = make();
            let report = py
                .detach(move || dsh_bench::camera::pacing(frames, r, n.max(1), budget))
                .map_err(errors::io("the camera benchmark", None))?;
            let d = PyDict::new(py);
            d.set_item("rate", report.rate_hz)?;
            d.set_item("clients", report.clients)?;
            d.set_item("seconds", report.seconds)?;
            d.set_item("server_cpu", report.server_cpu)?;
            d.set_item("fps", report.fps)?;
            d.set_item("missed", report.missed)?;
            d.set_item("rendered_per_s", report.rendered_per_s)?;
            d.set_item("bytes_per_s", report.bytes_per_s)?;
            runs.push(d);
        }
    }
    Ok(runs)
}
