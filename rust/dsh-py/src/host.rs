//! The interpreter as a host of schema threads: attached once for life, detached while waiting.

use std::time::Duration;

use dsh_core::{Host, measure_reacquire};
use pyo3::prelude::*;

pub struct PyHost;

impl Host for PyHost {
    fn run_thread(&self, body: &mut dyn FnMut()) {
        // `try_attach` refuses during interpreter finalization instead of panicking.
        if Python::try_attach(|_py| body()).is_none() {
            dsh_base::log::warn!(
                "dsh",
                "a schema thread could not attach to the interpreter (finalizing?)"
            );
        }
    }

    fn blocking(&self, wait: &mut (dyn FnMut() + Send)) -> Duration {
        // The thread is attached already, so this attach only borrows the token.
        Python::attach(|py| measure_reacquire(wait, |w| py.detach(w)))
    }
}
