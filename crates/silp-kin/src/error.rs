//! Errors of the kinematics crate.

use std::path::PathBuf;

/// Everything that can go wrong in `silp-kin`. Variants carry the values a caller needs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KinError {
    /// The URDF file does not exist or cannot be read.
    #[error("cannot read URDF {path}: {source}")]
    UrdfIo {
        /// The file that was asked for.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The URDF text is not valid URDF XML.
    #[error("malformed URDF {origin}: {message}")]
    UrdfParse {
        /// File path, or `<string>` for text passed directly.
        origin: String,
        /// The parser's message (it names the element).
        message: String,
    },
    /// The URDF parsed but does not describe the robot SILP needs.
    #[error("URDF {origin}: {element}: {message}")]
    UrdfModel {
        /// File path, or `<string>`.
        origin: String,
        /// The link or joint at fault, e.g. `joint 'elbow_joint'`.
        element: String,
        /// What is wrong with it.
        message: String,
    },
    /// An input number is NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Position of the bad entry.
        index: usize,
        /// The value itself.
        value: f64,
    },
    /// A joint angle lies outside its limits.
    #[error("joint {joint} = {value} rad is outside its limits [{lower}, {upper}]")]
    OutOfLimits {
        /// Active-joint index (0 = shoulder pan).
        joint: usize,
        /// The angle given.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A slice had the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    WrongLength {
        /// Which argument.
        what: &'static str,
        /// Length required.
        expected: usize,
        /// Length given.
        got: usize,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, KinError>;

/// Checks that every entry of `values` is finite.
pub fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(KinError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}
