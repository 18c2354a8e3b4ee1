//! Python bindings: the `dsh._core` extension module.
//!
//! Only binding code lives here; the logic is in the plain Rust crates. Each area has its own
//! file with a `register` function, called from the one `#[pymodule]` below.
use pyo3::prelude::*;

mod area;
mod behaviors;
// The benchmarks' bindings (`dsh bench`), apart from the library's: the feature is on in the
// shipped build (pyproject.toml), so `dsh bench` works from an installed dsh.
#[cfg(feature = "bench")]
mod bench;
mod convert;
mod errors;
mod host;
mod localize;
mod native;
mod pioneer;
mod planner;
mod record;
mod ros2;
mod runtime;
mod schema;
mod servers;
mod signals;
mod sim;
mod vision;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    area::register(m)?;
    m.add_class::<runtime::PyRuntime>()?;
    m.add_class::<runtime::PyTrigger>()?;
    m.add_class::<schema::SchemaHandle>()?;
    #[cfg(feature = "bench")]
    bench::register(m)?;
    sim::register(m)?;
    native::register(m)?;
    behaviors::register(m)?;
    planner::register(m)?;
    localize::register(m)?;
    pioneer::register(m)?;
    record::register(m)?;
    servers::register(m)?;
    ros2::register(m)?;
    vision::register(m)?;
    Ok(())
}
