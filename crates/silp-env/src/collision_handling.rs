//! What an episode does after a step collides: the three types of SILP+ §4.3 and the
//! in-step recovery of our first reading.

use std::str::FromStr;

use crate::error::{EnvError, Result};
use crate::names::parse_name;

/// What follows a colliding step (Luo & Schomaker, SILP+, RAS 2023, Algorithm 1 and §4.3;
/// docs/DESIGN.md "MDP"). Every type gives the colliding step reward −10 and puts the arm
/// back where it was before the step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CollisionHandling {
    /// Type-0, "early-reset on collisions": the colliding step ends the episode
    /// (`terminated`, not a success).
    Terminate,
    /// Type-1, "continue as if nothing happens": the env behaves as under [`Self::Store`];
    /// a learner does not store the collision rows (the env's dynamics are the same, the
    /// learner asks [`Self::stores_collisions`]).
    Skip,
    /// Type-2, "learn from collisions and successes", the authors' choice and the default:
    /// the colliding step is a transition back to the pre-collision state, and each
    /// following step executes a uniformly random action instead of the commanded one until
    /// a step is collision-free (SILP+ Algorithm 1: `while collision: a = random action;
    /// env.step(a)`). Each of those steps is a real step: counted against `T`, rewarded and
    /// reported like any other.
    #[default]
    Store,
    /// Our first reading: the random collision-free continuation is searched inside the
    /// colliding step (up to `recovery_tries` draws, for free), so the colliding step's next
    /// state is wherever the recovery moved the arm.
    InStep,
}

/// The valid names, for error messages.
pub const COLLISION_HANDLING_NAMES: &str =
    "terminate (type-0), skip (type-1), store (type-2), in-step";

impl CollisionHandling {
    /// Every variant.
    pub const ALL: [Self; 4] = [Self::Terminate, Self::Skip, Self::Store, Self::InStep];

    /// The name used on the command line and in Python.
    pub fn name(self) -> &'static str {
        match self {
            Self::Terminate => "terminate",
            Self::Skip => "skip",
            Self::Store => "store",
            Self::InStep => "in-step",
        }
    }

    /// SILP+'s name for the type (`None` for [`Self::InStep`], which is ours).
    pub fn paper_type(self) -> Option<&'static str> {
        match self {
            Self::Terminate => Some("type-0"),
            Self::Skip => Some("type-1"),
            Self::Store => Some("type-2"),
            Self::InStep => None,
        }
    }

    /// Whether the steps after a collision run random actions until one is collision-free.
    pub fn recovers_by_steps(self) -> bool {
        matches!(self, Self::Skip | Self::Store)
    }

    /// Whether a learner stores the colliding transitions in its replay buffer.
    pub fn stores_collisions(self) -> bool {
        !matches!(self, Self::Skip)
    }
}

impl FromStr for CollisionHandling {
    type Err = EnvError;
    fn from_str(s: &str) -> Result<Self> {
        parse_name(
            s,
            &Self::ALL,
            |k, key| k.name() == key || k.paper_type() == Some(key),
            "collision_handling",
            COLLISION_HANDLING_NAMES,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_paper_types_round_trip() {
        for k in CollisionHandling::ALL {
            assert_eq!(k.name().parse::<CollisionHandling>().ok(), Some(k));
            if let Some(t) = k.paper_type() {
                assert_eq!(t.parse::<CollisionHandling>().ok(), Some(k));
            }
        }
        assert_eq!(
            " In_Step ".parse::<CollisionHandling>().ok(),
            Some(CollisionHandling::InStep)
        );
        assert_eq!(CollisionHandling::default(), CollisionHandling::Store);
        let err = match "type-3".parse::<CollisionHandling>() {
            Err(e) => e.to_string(),
            Ok(k) => panic!("parsed as {k:?}"),
        };
        assert!(
            err.contains("type-3") && err.contains("store (type-2)"),
            "{err}"
        );
    }
}
