//! MCAP rollout tests (filled in by the MCAP work).
