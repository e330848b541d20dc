//! A per-attempt trace of the step loop, for studying where a run's attempts go
//! (README, "Where the attempts go"; `scripts/step_trace.py` summarises one). Off
//! unless [`super::RadauSettings::step_trace`] names a file (by default the one the
//! environment variable `FOXTAIL_STEP_TRACE` names, so any command can be traced):
//! then every [`super::integrate`] call appends to it one CSV line per step attempt and
//! per event, each line tagged with the call (`run`: process id and a counter), and
//! written by one `write` to a file opened for appending, so the integrations of an
//! optimizer's threads or of several processes interleave whole lines. It changes
//! nothing the integrator computes.

use std::fmt::Write as _;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The environment variable that switches the trace on: the file to append to.
pub const STEP_TRACE_ENV: &str = "FOXTAIL_STEP_TRACE";

/// The columns, written once at the head of a new file. kind: attempt (outcome
/// accepted, rejected, or newton: Newton failed) or event (t_s the located event);
/// err the scaled error estimate; worst the index of the state whose scaled error is
/// largest; half the number of positions of a second-order system (the velocities
/// follow).
pub(super) const HEADER: &str = "kind,run,t_s,h_s,outcome,err,newton_iterations,first,worst,half";

/// Integrations traced so far by this process.
static RUNS: AtomicUsize = AtomicUsize::new(0);

/// An open trace file.
pub(super) struct StepTrace {
    out: File,
    run: String,
    /// The `half` column: the system's positions, if it is second order.
    half: String,
    line: String,
}

impl StepTrace {
    /// The trace appending to `path`, if any, of a system with `half` positions if it
    /// is second order (a file that cannot be opened is said once on stderr and the
    /// run goes on untraced).
    pub(super) fn open(path: Option<&Path>, half: Option<usize>) -> Option<Self> {
        let path = path?;
        match OpenOptions::new().create(true).append(true).open(path) {
            Ok(out) => {
                let mut trace = StepTrace {
                    out,
                    run: format!(
                        "{}-{}",
                        std::process::id(),
                        RUNS.fetch_add(1, Ordering::Relaxed)
                    ),
                    half: half.map(|h| h.to_string()).unwrap_or_default(),
                    line: String::new(),
                };
                if trace.out.metadata().map(|m| m.len() == 0).unwrap_or(false) {
                    trace.line.push_str(HEADER);
                    trace.line.push('\n');
                    trace.flush();
                }
                Some(trace)
            }
            Err(e) => {
                eprintln!(
                    "step trace: cannot open {}: {e}; not tracing",
                    path.display()
                );
                None
            }
        }
    }

    /// Write the line built in `self.line` with one call (errors ignored: the trace
    /// must not stop a run).
    fn flush(&mut self) {
        let _ = self.out.write_all(self.line.as_bytes());
        self.line.clear();
    }

    /// One step attempt from `t` of size `h` whose Newton iteration converged in
    /// `iterations`, with error estimate `err` (vector `e` against the scales `scal`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn attempt(
        &mut self,
        t: f64,
        h: f64,
        err: f64,
        iterations: usize,
        first: bool,
        e: &[f64],
        scal: &[f64],
    ) {
        let worst = e
            .iter()
            .zip(scal)
            .map(|(e, s)| (e / s).abs())
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |a, (i, v)| if v > a.1 { (i, v) } else { a },
            )
            .0;
        let outcome = if err < 1.0 { "accepted" } else { "rejected" };
        let _ = writeln!(
            self.line,
            "attempt,{},{t:e},{h:e},{outcome},{err:e},{iterations},{},{worst},{}",
            self.run, first as u8, self.half
        );
        self.flush();
    }

    /// A step attempt whose Newton iteration failed after `iterations`.
    pub(super) fn newton_failure(&mut self, t: f64, h: f64, iterations: usize, first: bool) {
        let _ = writeln!(
            self.line,
            "attempt,{},{t:e},{h:e},newton,,{iterations},{},,",
            self.run, first as u8
        );
        self.flush();
    }

    /// An event located at `te`, where the run restarts.
    pub(super) fn event(&mut self, te: f64) {
        let _ = writeln!(self.line, "event,{},{te:e},,,,,,,", self.run);
        self.flush();
    }
}
