//! The native half of the Python package `mbd` (`mbd._mbd`): models loaded from RON with
//! their overrides, `check`, runs and modes, with errors as Python exceptions that carry
//! the loader's located messages. The Python half (`python/mbd/__init__.py`) turns the
//! results into numpy arrays and pandas frames; `docs/python.md` describes the package.
//!
//! Every long computation (assembly, a run, a modal analysis) releases the GIL
//! ([`pyo3::Python::detach`]), so Python threads (a Dask worker's, a notebook's) go on
//! meanwhile; a run polls Python's signal handlers after every output row, so Ctrl-C
//! stops it with the rows computed so far kept.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod engine;
mod errors;
mod model;
mod overrides;
mod sweep;

use pyo3::prelude::*;

/// Multibody dynamics for engine NVH (native extension of the `mbd` package).
#[pymodule]
mod _mbd {
    #[pymodule_export]
    use crate::engine::{clutch_whoop, flywheel_whirl};
    #[pymodule_export]
    use crate::errors::{MbdError, ModelError, ModesError, SimulationError};
    #[pymodule_export]
    use crate::model::Model;
    #[pymodule_export]
    use crate::sweep::{
        sweep_points, sweep_resolve, sweep_run_into, sweep_run_local, sweep_run_point,
        sweep_table_csv,
    };

    use super::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        Ok(())
    }
}
