//! Errors of the planning crate.
//!
//! "No path" is not an error: searches return `Option`, the PRM returns [`crate::PrmOutcome`].

use silp_env::EnvError;
use silp_kin::KinError;

/// Everything that can go wrong in `silp-graph`. Variants carry the values a caller needs;
/// row indices count rows of the whole `states` buffer handed in.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GraphError {
    /// An episode has no states.
    #[error("episode {episode} has no states")]
    EmptyEpisode {
        /// Episode index in the batch (0 for a single episode).
        episode: usize,
    },
    /// A goal node index beyond the episode.
    #[error("goal index {index} is out of range for an episode of {len} states")]
    GoalIndexOutOfRange {
        /// The index given.
        index: usize,
        /// States in the episode.
        len: usize,
    },
    /// A state entry is NaN or infinite.
    #[error("state row {row} column {col} is not finite ({value})")]
    NonFiniteState {
        /// Row of the state buffer.
        row: usize,
        /// Column (0..15).
        col: usize,
        /// The value.
        value: f64,
    },
    /// A state's active joint lies outside the model's joint limits.
    #[error(
        "state row {row}: joint {joint} = {value} rad is outside its limits [{lower}, {upper}]"
    )]
    JointOutOfLimits {
        /// Row of the state buffer.
        row: usize,
        /// Active-joint index (0 = shoulder pan).
        joint: usize,
        /// The angle.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A state's end-effector slice disagrees with forward kinematics of its joints
    /// (wrong robot model or tool length, or a corrupted buffer).
    #[error("state row {row}: end effector is {error} m from FK of its joints (tolerance {tolerance} m)")]
    InconsistentEe {
        /// Row of the state buffer.
        row: usize,
        /// Distance between the stored and the computed TCP position (m).
        error: f64,
        /// The tolerance allowed.
        tolerance: f64,
    },
    /// A state's obstacle or goal differs from the episode's first state.
    #[error("state row {row} column {col} = {value} differs from the episode's first state ({first}); rows of one episode share obstacle and goal")]
    EpisodeMismatch {
        /// Row of the state buffer.
        row: usize,
        /// Column (6..15).
        col: usize,
        /// The value in this row.
        value: f64,
        /// The value in the episode's first row.
        first: f64,
    },
    /// The roadmap connection distance is not positive and finite.
    #[error("connection distance d = {d} must be positive and finite")]
    InvalidDistance {
        /// The distance given (m).
        d: f64,
    },
    /// A hindsight strategy name that does not exist.
    #[error("unknown hindsight strategy {given:?}; valid strategies: {valid}")]
    UnknownStrategy {
        /// What was asked for.
        given: String,
        /// The valid names.
        valid: &'static str,
    },
    /// A buffer has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    WrongLength {
        /// Which argument.
        what: &'static str,
        /// Length required.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// Episode offsets are not a non-decreasing sequence from 0 to the number of rows.
    #[error("offsets[{index}] = {offset} is invalid: offsets must rise from 0 to the {rows} rows")]
    InvalidOffsets {
        /// Position in `offsets`.
        index: usize,
        /// The offset there.
        offset: usize,
        /// Rows in the state buffer.
        rows: usize,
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
    /// The caller's interrupt check asked a long computation to stop (Ctrl-C in Python).
    #[error("interrupted")]
    Interrupted,
    /// An environment error (collision shapes of the model).
    #[error(transparent)]
    Env(#[from] EnvError),
    /// A kinematics error (non-finite or out-of-limit configuration).
    #[error(transparent)]
    Kin(#[from] KinError),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, GraphError>;
