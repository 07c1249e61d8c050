//! Maps the crates' errors onto the Python exceptions of `silp.errors`, in one place.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use silp_env::EnvError;
use silp_graph::GraphError;
use silp_kin::KinError;

/// Builds an instance of `silp.errors.<name>` carrying `msg`.
pub fn silp_err(name: &str, msg: String) -> PyErr {
    Python::attach(|py| {
        let cls = py
            .import("silp.errors")
            .and_then(|m| m.getattr(name))
            .and_then(|c| c.cast_into::<pyo3::types::PyType>().map_err(PyErr::from));
        match cls {
            Ok(cls) => PyErr::from_type(cls, msg),
            Err(e) => PyRuntimeError::new_err(format!(
                "{msg} (and silp.errors.{name} is unavailable: {e})"
            )),
        }
    })
}

/// The exception class for a kinematics error.
pub fn kin_err(e: KinError) -> PyErr {
    let name = match &e {
        KinError::UrdfIo { .. } => "UrdfNotFoundError",
        KinError::UrdfParse { .. } | KinError::UrdfModel { .. } => "UrdfError",
        KinError::NonFinite { .. } => "NonFiniteError",
        KinError::OutOfLimits { .. } => "JointLimitError",
        KinError::WrongLength { .. } => "ShapeError",
        _ => "SilpError",
    };
    silp_err(name, e.to_string())
}

/// The exception class for an environment error.
pub fn env_err(e: EnvError) -> PyErr {
    let name = match e {
        EnvError::Kin(k) => return kin_err(k),
        EnvError::UnknownTask { .. } => "UnknownNameError",
        EnvError::NonFiniteAction { .. } => "NonFiniteError",
        EnvError::ActionOutOfBounds { .. } | EnvError::WrongLength { .. } => "ShapeError",
        EnvError::InvalidConfig { .. } => "InvalidConfigError",
        EnvError::NeedsReset => "EpisodeOverError",
        EnvError::SamplerExhausted { .. } => "SamplerError",
        EnvError::InvalidState { .. } => "InvalidInputError",
        EnvError::Output { .. } => "OutputError",
        EnvError::UnknownName { .. } => "UnknownNameError",
        EnvError::PolicyNotFound { .. } => "PolicyNotFoundError",
        EnvError::PolicyFormat { .. } => "PolicyFormatError",
        EnvError::SafetyFilter { .. } => "SafetyFilterError",
        _ => "SilpError",
    };
    silp_err(name, e.to_string())
}

/// A `ShapeError` for an array argument.
pub fn shape_err(what: &str, want: &str, got: &[usize]) -> PyErr {
    silp_err(
        "ShapeError",
        format!("{what} must have shape {want}, got {got:?}"),
    )
}

/// The exception class for a planner error.
pub fn graph_err(e: GraphError) -> PyErr {
    let name = match e {
        GraphError::Env(inner) => return env_err(inner),
        GraphError::Kin(inner) => return kin_err(inner),
        GraphError::UnknownStrategy { .. } => "UnknownNameError",
        GraphError::NonFiniteState { .. } => "NonFiniteError",
        GraphError::WrongLength { .. } | GraphError::InvalidOffsets { .. } => "ShapeError",
        GraphError::InvalidDistance { .. } | GraphError::InvalidConfig { .. } => {
            "InvalidConfigError"
        }
        GraphError::JointOutOfLimits { .. } => "JointLimitError",
        GraphError::EmptyEpisode { .. }
        | GraphError::GoalIndexOutOfRange { .. }
        | GraphError::InconsistentEe { .. }
        | GraphError::EpisodeMismatch { .. } => "InvalidInputError",
        _ => "SilpError",
    };
    silp_err(name, e.to_string())
}
