//! What a step does whose motion would take the TCP out of the workspace.

use std::str::FromStr;

use crate::error::{EnvError, Result};
use crate::names::parse_name;

/// What a step does whose motion would take the TCP out of the workspace without touching
/// anything (docs/DESIGN.md "MDP"). A motion that also touches the table or the obstacle is
/// a collision either way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WorkspaceExit {
    /// A collision: reward −10, the arm steps back and a random recovery action follows
    /// (our first reading of the paper's "restricted workspace").
    #[default]
    Collision,
    /// The motion is refused: the arm stays where it is, the reward is the usual
    /// `−|ee − g|` of the unchanged state, and the step is not a collision.
    Stay,
}

/// The valid names, for error messages.
pub const WORKSPACE_EXIT_NAMES: &str = "collision, stay";

impl WorkspaceExit {
    /// Every variant.
    pub const ALL: [Self; 2] = [Self::Collision, Self::Stay];

    /// The name used on the command line and in Python.
    pub fn name(self) -> &'static str {
        match self {
            Self::Collision => "collision",
            Self::Stay => "stay",
        }
    }
}

impl FromStr for WorkspaceExit {
    type Err = EnvError;
    fn from_str(s: &str) -> Result<Self> {
        parse_name(
            s,
            &Self::ALL,
            |k, key| k.name() == key,
            "workspace_exit",
            WORKSPACE_EXIT_NAMES,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_ones_list_the_valid() {
        for k in WorkspaceExit::ALL {
            assert_eq!(k.name().parse::<WorkspaceExit>().ok(), Some(k));
        }
        assert_eq!(
            " Stay ".parse::<WorkspaceExit>().ok(),
            Some(WorkspaceExit::Stay)
        );
        let err = match "clip".parse::<WorkspaceExit>() {
            Err(e) => e.to_string(),
            Ok(k) => panic!("parsed as {k:?}"),
        };
        assert!(
            err.contains("clip") && err.contains("collision, stay"),
            "{err}"
        );
    }
}
