//! SILP planning (placeholder until the planner lands).
