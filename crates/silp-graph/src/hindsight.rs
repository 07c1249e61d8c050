//! Which visited state a demonstration plans to (paper Sec. IV-B: virtual goals from HER,
//! Andrychowicz et al., NeurIPS 2017).

use rand::Rng;
use silp_env::distance;

use crate::error::GraphError;

/// Valid strategy names, for error messages.
pub const STRATEGY_NAMES: &str = "final, closest, random";

/// How to pick the goal node of an episode whose real goal was not reached.
///
/// The paper takes virtual goals "from states that the agent has already visited" via HER
/// without naming a strategy. SILP plans one demonstration per episode, so this is a
/// single-goal choice (unlike HER's `future`, which draws several per transition).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HindsightStrategy {
    /// The last visited state (default). It is HER's single-goal strategy (`final`); it makes
    /// the longest demonstration of the episode (the path can span everything the agent
    /// explored), and unlike `closest` it does not depend on the real goal, so it still
    /// teaches reaching when the policy wanders away from the goal.
    #[default]
    Final,
    /// The visited state whose end effector is closest to the real goal (the earliest on a
    /// tie), other than the start when the episode has more than one state.
    Closest,
    /// A visited state drawn uniformly among all but the start.
    Random,
}

impl HindsightStrategy {
    /// The strategy's name as parsed by `FromStr`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Final => "final",
            Self::Closest => "closest",
            Self::Random => "random",
        }
    }
}

impl std::str::FromStr for HindsightStrategy {
    type Err = GraphError;
    /// Parses `final`, `closest` or `random` (case and surrounding blanks ignored).
    fn from_str(s: &str) -> Result<Self, GraphError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "final" => Ok(Self::Final),
            "closest" => Ok(Self::Closest),
            "random" => Ok(Self::Random),
            _ => Err(GraphError::UnknownStrategy {
                given: s.to_string(),
                valid: STRATEGY_NAMES,
            }),
        }
    }
}

impl std::fmt::Display for HindsightStrategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The goal node and goal position a demonstration plans to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalChoice {
    /// Index of the goal node in the episode (0 = the start: nothing to demonstrate).
    pub index: usize,
    /// The goal position written into the demonstration's states.
    pub goal: [f64; 3],
    /// `true` when `goal` is a virtual (hindsight) goal, `false` for the real goal.
    pub relabelled: bool,
}

/// Picks the goal of one episode from its end-effector positions `ee` (trajectory order).
///
/// When `reached` (the real goal was reached: the last state is within the success radius
/// of `real_goal`), the goal node is the last state and the goal stays `real_goal`: no
/// relabelling. Otherwise `strategy` picks a visited state and its end effector becomes the
/// virtual goal. `rng` is only drawn from by [`HindsightStrategy::Random`] (once). With fewer
/// than two states (and the goal not reached) the index is 0: nothing to demonstrate.
pub fn choose_goal(
    strategy: HindsightStrategy,
    ee: &[[f64; 3]],
    real_goal: &[f64; 3],
    reached: bool,
    rng: &mut impl Rng,
) -> GoalChoice {
    let n = ee.len();
    let last = n.saturating_sub(1);
    if reached || n < 2 {
        return GoalChoice {
            index: last,
            goal: *real_goal,
            relabelled: false,
        };
    }
    let index = match strategy {
        HindsightStrategy::Final => last,
        HindsightStrategy::Closest => {
            let mut best = 1;
            for i in 2..n {
                if distance(&ee[i], real_goal) < distance(&ee[best], real_goal) {
                    best = i;
                }
            }
            best
        }
        HindsightStrategy::Random => rng.random_range(1..n),
    };
    GoalChoice {
        index,
        goal: ee[index],
        relabelled: true,
    }
}
