//! Ctrl-C for long runs: the GIL is released while they compute, so Python's own
//! `KeyboardInterrupt` cannot be raised until they return. The calling thread runs
//! Python's signal handlers itself a few times a second ([`SignalPoll`]); when one
//! raises, the runs stop at their next sample through the dynamics crate's
//! per-thread stop flag ([`foxtail_dynamics::sim::set_thread_stop_flag`]), and the
//! exception is raised once the run has returned.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use foxtail_dynamics::sim::set_thread_stop_flag;
use pyo3::prelude::*;

/// How often the signal handlers run: well under the second Ctrl-C may take.
pub const POLL_INTERVAL: Duration = Duration::from_millis(50);

/// Runs Python's signal handlers from a thread that released the GIL.
pub struct SignalPoll {
    last: Instant,
    /// The exception a handler raised, once one has.
    pub error: Option<PyErr>,
    /// Set when a handler raised.
    pub flag: Arc<AtomicBool>,
}

impl SignalPoll {
    /// A poller that sets `flag` when a handler raises.
    pub fn new(flag: Arc<AtomicBool>) -> Self {
        SignalPoll {
            last: Instant::now(),
            error: None,
            flag,
        }
    }

    /// Run the handlers if [`POLL_INTERVAL`] has passed since the last time (they only
    /// run on Python's main thread; elsewhere this does nothing). Cheap to call after
    /// every integrator step.
    pub fn poll(&mut self) {
        if self.error.is_some() || self.last.elapsed() < POLL_INTERVAL {
            return;
        }
        self.last = Instant::now();
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            self.error = Some(e);
            self.flag.store(true, Ordering::SeqCst);
        }
    }
}

/// Sets the calling thread's stop flag for as long as it lives, then restores the
/// one before (a panic included).
pub struct ThreadStop {
    prev: Option<Arc<AtomicBool>>,
}

impl ThreadStop {
    /// Stop this thread's simulations when `flag` is set.
    pub fn set(flag: &Arc<AtomicBool>) -> Self {
        ThreadStop {
            prev: set_thread_stop_flag(Some(flag.clone())),
        }
    }
}

impl Drop for ThreadStop {
    fn drop(&mut self) {
        set_thread_stop_flag(self.prev.take());
    }
}
