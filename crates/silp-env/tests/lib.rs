//! Integration tests of silp-env: one binary, one module per concept.
#![allow(clippy::unwrap_used, reason = "tests fail loudly on errors")]
mod collision;
mod env;
mod mcap_log;
mod policy;
mod safety_filter;
mod scenario;
mod task;
mod vec_env;
