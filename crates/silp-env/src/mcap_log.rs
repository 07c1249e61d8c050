//! Rollout logging to MCAP (Foxglove well-known schemas, JSON encoding).
