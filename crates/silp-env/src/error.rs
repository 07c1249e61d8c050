//! Errors of the environment crate.

use silp_kin::KinError;

/// Everything that can go wrong in `silp-env`. Variants carry the values a caller needs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// A kinematics error (URDF, limits, non-finite joints).
    #[error(transparent)]
    Kin(#[from] KinError),
    /// A task name or number that does not exist.
    #[error("unknown task {given:?}; valid tasks: {valid}")]
    UnknownTask {
        /// What was asked for.
        given: String,
        /// The valid names.
        valid: &'static str,
    },
    /// A name (scenario, ...) that does not exist.
    #[error("unknown {what} {given:?}; valid: {valid}")]
    UnknownName {
        /// What kind of name.
        what: &'static str,
        /// What was asked for.
        given: String,
        /// The valid names.
        valid: &'static str,
    },
    /// An action entry is NaN or infinite.
    #[error("action of env {env} has non-finite entry [{index}] = {value}")]
    NonFiniteAction {
        /// Environment index in a batch (0 for a single env).
        env: usize,
        /// Action component.
        index: usize,
        /// The value.
        value: f64,
    },
    /// An action entry lies outside `[−1, 1]` while the env is in strict mode.
    #[error(
        "action of env {env} has entry [{index}] = {value} outside [-1, 1] (strict action mode)"
    )]
    ActionOutOfBounds {
        /// Environment index in a batch.
        env: usize,
        /// Action component.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A buffer or batch has the wrong size.
    #[error("{what} has length {got}, expected {expected}")]
    WrongLength {
        /// Which argument.
        what: &'static str,
        /// Length required.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A configuration value is invalid.
    #[error("invalid setting {field} = {value}: {reason}")]
    InvalidConfig {
        /// The setting.
        field: &'static str,
        /// Its value, printed.
        value: String,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// `step` was called on an episode that has ended (or was never reset).
    #[error("the episode is over (or was never started): call reset() before step()")]
    NeedsReset,
    /// The task sampler found no valid episode within its budget of tries.
    #[error("task {task}: no valid start/goal/obstacle found in {tries} tries")]
    SamplerExhausted {
        /// The task.
        task: String,
        /// Tries made.
        tries: u32,
    },
    /// A state vector handed in is invalid (non-finite entry, outside limits, colliding).
    #[error("invalid state: {reason}")]
    InvalidState {
        /// What is wrong.
        reason: String,
    },
    /// Writing a rollout file failed.
    #[error("cannot write {path}: {message}")]
    Output {
        /// The file.
        path: String,
        /// The underlying error.
        message: String,
    },
    /// A policy file does not exist or cannot be read.
    #[error("cannot read policy {path}: {message}")]
    PolicyNotFound {
        /// The file.
        path: std::path::PathBuf,
        /// The I/O error.
        message: String,
    },
    /// A policy file is not an actor `silp-train` wrote (wrong names, shapes, dtype, metadata).
    #[error("policy {path}: {reason}")]
    PolicyFormat {
        /// The file.
        path: String,
        /// The tensor at fault, if one is.
        tensor: Option<String>,
        /// What is wrong, with the shape expected.
        reason: String,
    },
    /// The safety filter's QP solver failed (not an infeasible QP, which has a fallback).
    #[error("safety filter: {reason}")]
    SafetyFilter {
        /// The solver status or error.
        reason: String,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, EnvError>;
