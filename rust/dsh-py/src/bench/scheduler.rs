//! The Rust halves of `dsh bench scheduler` (the Python half measures Python schemas).

use dsh_bench::scheduler as bench;
use pyo3::prelude::*;

use crate::errors::to_py;

fn micros(samples: &[std::time::Duration]) -> Vec<f64> {
    samples
        .iter()
        .map(|d| d.as_nanos() as f64 / 1000.0)
        .collect()
}

/// Wake latencies in microseconds, of Rust schemas: (the runtime's parent-wakes-child under
/// `executor`, raw park/unpark).
#[pyfunction]
#[pyo3(signature = (rounds, executor="lanes"))]
pub(super) fn bench_wake_latency(
    py: Python<'_>,
    rounds: usize,
    executor: &str,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let executor = crate::runtime::executor_arg(executor)?;
    py.detach(|| {
        let runtime = bench::wake_latency(rounds, executor).map_err(to_py)?;
        let raw = bench::raw_park_latency(rounds);
        Ok((micros(&runtime), micros(&raw)))
    })
}

/// (wakes, lateness in seconds) of bare threads sleeping periodically: the OS floor.
#[pyfunction]
pub(super) fn bench_timed_wait_floor(
    py: Python<'_>,
    threads: usize,
    period: f64,
    seconds: f64,
) -> (u64, Vec<f64>) {
    let (n, late) = py.detach(|| {
        let period = std::time::Duration::from_secs_f64(period.max(1e-6));
        bench::timed_wait_floor(
            threads,
            period,
            std::time::Duration::from_secs_f64(seconds.max(0.0)),
        )
    });
    (n, late.iter().map(|d| d.as_secs_f64()).collect())
}

/// Nanoseconds per level decision with `siblings` children.
#[pyfunction]
pub(super) fn bench_decision(py: Python<'_>, siblings: usize, rounds: usize) -> f64 {
    py.detach(|| bench::decision_nanos(siblings.max(1), rounds.max(1)))
}
