//! The package's exceptions and the conversion of the loader's errors into them.

use mbd_model::LoadError;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    mbd,
    MbdError,
    PyException,
    "Base class of the errors of the mbd package."
);
create_exception!(
    mbd,
    ModelError,
    MbdError,
    "A model (or an override of it) that cannot be read or compiled: the message starts with \
     file:line:column; the attributes `file`, `line`, `column` (None when not located), \
     `path` (the spec path, e.g. `joints[0].j`), `kind`, `help` and `report` (the message \
     with the offending source line, as `mbd check` prints it) say where and what."
);
create_exception!(
    mbd,
    SimulationError,
    MbdError,
    "A run that failed: the message gives the simulated time and the cause; `results` holds \
     the rows computed up to the failure, `summary` the run's summary."
);
create_exception!(
    mbd,
    ModesError,
    MbdError,
    "No modes: no equilibrium, no freedom, a failed run to the operating point, or a bad \
     `spin` name."
);

/// The report as `mbd` prints it: the message, the source line with the offending text
/// marked, and the help; plain text, no colours.
fn rendered(e: &LoadError) -> String {
    let mut s = String::new();
    let handler =
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(100);
    match handler.render_report(&mut s, e) {
        Ok(()) => s,
        Err(_) => e.to_string(),
    }
}

/// A [`ModelError`] carrying `e`'s message, location and help as attributes.
pub fn model_error(py: Python<'_>, e: &LoadError) -> PyErr {
    let mut message = e.to_string();
    if let Some(help) = e.help_text() {
        message.push_str("\n  help: ");
        message.push_str(help);
    }
    let err = ModelError::new_err(message);
    let value = err.value(py);
    let set = || -> PyResult<()> {
        value.setattr("file", e.file())?;
        value.setattr("line", e.line())?;
        value.setattr("column", e.column())?;
        value.setattr("path", e.spec_path())?;
        value.setattr("kind", format!("{:?}", e.kind()))?;
        value.setattr("help", e.help_text())?;
        value.setattr("report", rendered(e))?;
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(other) => other,
    }
}

/// A [`ModelError`] for a bad argument that is not in a file (an override that does not
/// parse, a value out of range); `file`, `line` and `column` are None.
pub fn argument_error(py: Python<'_>, message: String) -> PyErr {
    let err = ModelError::new_err(message.clone());
    let value = err.value(py);
    let set = || -> PyResult<()> {
        for name in ["file", "line", "column", "path", "help"] {
            value.setattr(name, py.None())?;
        }
        value.setattr("kind", "Argument")?;
        value.setattr("report", message)?;
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(other) => other,
    }
}
