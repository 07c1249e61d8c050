//! Integration tests of silp-env: one binary, one module per concept.
mod collision;
mod env;
mod mcap_log;
mod task;
mod vec_env;
