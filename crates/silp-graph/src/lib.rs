//! SILP planning (Luo, Kasaei, Schomaker, "Self-Imitation Learning by Planning", ICRA 2021,
//! Sec. IV-B and Algorithm 1).
//!
//! An episode's visited states become the nodes of a [`Roadmap`] (edges between end
//! effectors closer than `d`, plus the transitions the agent made); [`astar`] finds the
//! shortest path from the start to a goal node chosen with hindsight
//! ([`HindsightStrategy`]); [`relabel_path`] turns the path into transitions with the
//! paper's InsertNodes splitting of out-of-range actions. [`plan_demos`] /
//! [`plan_demos_batch`] do all of it and return flat buffers ([`DemoBatch`]); build a
//! [`SilpPlanner`] once to plan many episodes.
//! [`finish_demos`] adds goal-completion segments (ours, off by default).
//! [`PrmPlanner`] is the classical PRM baseline in joint space, and [`prm_actions`] turns its
//! path into a scripted expert's actions.
//!
//! ```
//! use silp_graph::{plan_demos, DemoSource, SilpPlanConfig};
//! use silp_kin::RobotModel;
//!
//! // An episode that swings the pan out and back, then bends the elbow: rows of 15.
//! let robot = RobotModel::default();
//! let mut states = Vec::new();
//! for j in [[0.0, -1.5, 1.5], [0.1, -1.5, 1.5], [0.2, -1.5, 1.5], [0.1, -1.5, 1.5], [0.0, -1.5, 1.6]] {
//!     states.extend_from_slice(&j);
//!     states.extend_from_slice(&robot.tcp_position(&j));
//!     states.extend_from_slice(&[0.6, 0.8, 0.6, 0.8, 0.0, 0.3]); // obstacle box
//!     states.extend_from_slice(&[0.0, 0.7, 0.5]); // goal, never reached
//! }
//! let (demo, plan) = plan_demos(&states, &robot, &SilpPlanConfig::default()).unwrap();
//! assert_eq!(plan.path, vec![0, 4]); // straight from the start to the last state
//! assert_eq!(plan.source, DemoSource::Planned);
//! assert_eq!(demo.len(), 1);
//! assert!(demo.dones[0]);
//! assert_eq!(demo.rewards[0], 1.0);
//! ```

mod adjacency;
mod astar;
mod demo;
mod error;
mod finish;
mod hindsight;
mod motion_check;
mod planner;
mod prm;
mod relabel;
mod roadmap;

pub use adjacency::{Adjacency, Graph};
pub use astar::{astar, dijkstra, Path};
pub use demo::DemoBatch;
pub use error::{GraphError, Result};
pub use finish::{finish_demos, FinishConfig, FinishStats, REPEAT_TOLERANCE};
pub use hindsight::{choose_goal, GoalChoice, HindsightStrategy, STRATEGY_NAMES};
pub use motion_check::{MotionChecker, DEFAULT_RESOLUTION};
pub use planner::{
    plan_demos, plan_demos_batch, DemoSource, EpisodePlan, SilpPlanConfig, SilpPlanner,
    EE_TOLERANCE, MAX_PLAN_STATES,
};
pub use prm::{
    prm_actions, PrmConfig, PrmOutcome, PrmPath, PrmPlanner, PrmQuery, PrmStats, INTERRUPT_EVERY,
    MAX_PRM_EDGES, MAX_PRM_K, MAX_PRM_SAMPLES, MIN_PRM_RESOLUTION,
};
pub use relabel::{relabel_path, Relabelled, ACTION_TOL};
pub use roadmap::{LazyStats, Roadmap, DEFAULT_D};
