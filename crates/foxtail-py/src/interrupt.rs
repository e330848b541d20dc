//! Ctrl-C for long runs: the GIL is released while they compute, so Python's own
//! `KeyboardInterrupt` cannot be raised until they return. The calling thread runs
//! Python's signal handlers itself a few times a second ([`SignalPoll`]); when one
//! raises, the runs stop within one integrator step through the dynamics crate's
//! per-thread stop flag ([`foxtail_dynamics::sim::set_thread_stop_flag`]), and the
//! exception is raised once the run has returned.
//!
//! The statics studies have no stop flag: they report each finished point, and
//! [`interruptible_statics`] unwinds them from that report once a handler has raised
//! (an [`Interrupted`] payload, thrown with `resume_unwind`, which runs no panic hook
//! and so prints nothing). A single equilibrium reports no points; it is left to
//! finish on its own thread (its solves are bounded: tens of milliseconds for Table
//! 1) while the exception is raised at once.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use foxtail_dynamics::sim::set_thread_stop_flag;
use pyo3::prelude::*;

use crate::{panic_message, Failure};

/// The unwinding payload that ends an interrupted statics study or search.
pub struct Interrupted;

/// How long an interrupted statics study may take to unwind before the exception is
/// raised without it (it then finishes, unread, on its own thread).
const UNWIND_GRACE: Duration = Duration::from_millis(500);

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

/// Run a statics study on a thread of its own while this thread (the GIL released)
/// runs Python's signal handlers. `work` gets the callback to report each finished
/// point with; after a handler has raised, that callback unwinds the study, and the
/// handler's exception (Ctrl-C's `KeyboardInterrupt`) is raised within
/// [`UNWIND_GRACE`] of the signal. A panic in `work` becomes `RuntimeError`.
pub fn interruptible_statics<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce(&(dyn Fn() + Sync)) -> Result<T, Failure> + Send + 'static,
) -> PyResult<T> {
    let flag = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::channel();
    let worker_flag = flag.clone();
    let spawned = std::thread::Builder::new()
        .name("foxtail-statics".into())
        .spawn(move || {
            let on_point = move || {
                if worker_flag.load(Ordering::SeqCst) {
                    resume_unwind(Box::new(Interrupted));
                }
            };
            // the receiver is gone only when the caller stopped waiting: nothing to tell
            let _ = tx.send(catch_unwind(AssertUnwindSafe(|| work(&on_point))));
        });
    let result = py.detach(move || {
        spawned.map_err(|e| Failure::Panic(format!("starting the statics thread: {e}")))?;
        let mut poll = SignalPoll::new(flag.clone());
        let outcome = loop {
            match rx.recv_timeout(POLL_INTERVAL / 5) {
                Ok(outcome) => break Some(outcome),
                Err(RecvTimeoutError::Disconnected) => break None,
                Err(RecvTimeoutError::Timeout) => {
                    poll.poll();
                    if poll.error.is_some() {
                        // let the study unwind, but raise on time whether it has or not
                        break rx.recv_timeout(UNWIND_GRACE).ok();
                    }
                }
            }
        };
        if let Some(e) = poll.error.take() {
            return Err(Failure::Interrupted(e));
        }
        match outcome {
            Some(Ok(r)) => r,
            Some(Err(p)) => Err(Failure::Panic(panic_message(p))),
            None => Err(Failure::Panic(
                "the statics thread ended without a result".into(),
            )),
        }
    });
    result.map_err(PyErr::from)
}
