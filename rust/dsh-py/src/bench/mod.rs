//! The benchmarks' bindings, in one place and apart from the library's (`dsh bench`, measured
//! in `dsh-bench`): compiled with the `bench` feature, which the shipped build turns on. The
//! Python names are those `dsh.benchmarks` calls (`sim_bench`, `bench_*`).

use pyo3::prelude::*;

mod localize;
mod scheduler;
mod servers;
mod sim;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(scheduler::bench_wake_latency, m)?)?;
    m.add_function(wrap_pyfunction!(scheduler::bench_decision, m)?)?;
    m.add_function(wrap_pyfunction!(scheduler::bench_timed_wait_floor, m)?)?;
    m.add_function(wrap_pyfunction!(sim::sim_bench, m)?)?;
    m.add_function(wrap_pyfunction!(servers::bench_servers, m)?)?;
    m.add_function(wrap_pyfunction!(servers::bench_camera, m)?)?;
    m.add_function(wrap_pyfunction!(localize::bench_localize, m)?)?;
    Ok(())
}
