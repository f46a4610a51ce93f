//! The report's errors: a preset that does not give a valid scenario, a run that fails, the
//! model refusing the report's own parameters, a result without what the report reads, and
//! I/O on the report's files (with the path).

use agrivib_model::analysis::AnalysisError;
use agrivib_model::parameters::ParameterError;
use agrivib_scenarios::{FieldError, RunError};
use std::path::PathBuf;

/// Why the paper report could not be built or written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A preset is unknown, or it (with the report's changes) is not a valid scenario.
    #[error("preset {name}: {source}")]
    Preset { name: String, source: FieldError },
    /// A scenario of the report gave no result.
    #[error("run of preset {name}: {source}")]
    Run { name: String, source: RunError },
    /// The model refused parameters the report sets (the sweep's stiffnesses).
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// An analysis of the model crate refused its input.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// A result (or the model) lacks something the report reads.
    #[error("{0}")]
    Missing(String),
    /// Reading or writing the report's directory.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl ReportError {
    pub(crate) fn missing(what: impl Into<String>) -> ReportError {
        ReportError::Missing(what.into())
    }
}
