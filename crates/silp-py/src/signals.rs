//! Ctrl-C in long native calls that run with the GIL released.
//!
//! The planners take an `interrupted` callback ([`silp_graph::PrmPlanner::build_interruptible`],
//! [`silp_graph::SilpPlanner::plan_batch_interruptible`]); [`SignalCheck::interrupted`] is that
//! callback: at most every [`CHECK_PERIOD`] it takes the GIL and runs Python's signal handlers,
//! so a `KeyboardInterrupt` stops the call within a fraction of a second and is raised as is.

use std::time::{Duration, Instant};

use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use silp_graph::GraphError;

use crate::errors::graph_err;

/// The longest time between two signal checks.
pub const CHECK_PERIOD: Duration = Duration::from_millis(50);

/// Throttled signal checks, and the exception a handler raised.
pub struct SignalCheck {
    last: Instant,
    pending: Option<PyErr>,
}

impl SignalCheck {
    /// A check whose first look is one period from now.
    pub fn new() -> Self {
        Self {
            last: Instant::now(),
            pending: None,
        }
    }

    /// `true` once a Python signal handler has raised (the exception is kept for [`Self::error`]).
    pub fn interrupted(&mut self) -> bool {
        if self.pending.is_some() {
            return true;
        }
        if self.last.elapsed() < CHECK_PERIOD {
            return false;
        }
        self.last = Instant::now();
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            self.pending = Some(e);
        }
        self.pending.is_some()
    }

    /// The Python exception for a planner error: the handler's own for an interruption.
    pub fn error(&mut self, e: GraphError) -> PyErr {
        match e {
            GraphError::Interrupted => self
                .pending
                .take()
                .unwrap_or_else(|| PyKeyboardInterrupt::new_err("interrupted")),
            other => graph_err(other),
        }
    }
}
