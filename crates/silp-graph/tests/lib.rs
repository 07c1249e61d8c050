//! Integration tests of silp-graph: one binary, one module per concept.
// Tests unwrap: a panic is the failure report.
#![allow(clippy::unwrap_used)]
mod astar;
mod finish;
mod hindsight;
mod planner;
mod prm;
mod relabel;
mod roadmap;
mod support;
