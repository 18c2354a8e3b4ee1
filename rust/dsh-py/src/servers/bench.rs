//! Binding for the servers benchmark (`dsh bench servers`), measured in Rust.
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::{os_err, secs};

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
                dsh_robot_server::bench::latency(clients, readings, period)?,
                dsh_robot_server::bench::fanout_baseline(clients, readings, period)?,
                dsh_camera_server::bench::frames(budget)?,
                dsh_robot_server::bench::memory_per_client(memory_clients)?,
            ))
        })
        .map_err(os_err)?;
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
