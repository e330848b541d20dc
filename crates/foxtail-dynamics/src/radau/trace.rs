//! A per-attempt trace of the step loop, for studying where a run's attempts go
//! (README, "Where the attempts go"; `scripts/step_trace.py` summarises one). Off
//! unless [`super::RadauSettings::step_trace`] names a file (by default the one the
//! environment variable `FOXTAIL_STEP_TRACE` names, so any command can be traced):
//! then every [`super::integrate`] call appends to it one CSV line per step attempt and
//! per event. It changes nothing the integrator computes.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::Path;

/// The environment variable that switches the trace on: the file to append to.
pub const STEP_TRACE_ENV: &str = "FOXTAIL_STEP_TRACE";

/// An open trace file.
pub(super) struct StepTrace {
    out: BufWriter<File>,
}

impl StepTrace {
    /// The trace appending to `path`, if any (a file that cannot be opened is said
    /// once on stderr and the run goes on untraced).
    pub(super) fn open(path: Option<&Path>) -> Option<Self> {
        let path = path?;
        let fresh = std::fs::metadata(path)
            .map(|m| m.len() == 0)
            .unwrap_or(true);
        match OpenOptions::new().create(true).append(true).open(path) {
            Ok(file) => {
                let mut out = BufWriter::new(file);
                if fresh {
                    // kind: attempt (outcome accepted, rejected or newton: Newton
                    // failed) or event (t_s the located event); err the scaled error
                    // estimate; worst the index of the state whose scaled error is
                    // largest; half the number of positions (the velocities follow)
                    let _ = writeln!(
                        out,
                        "kind,t_s,h_s,outcome,err,newton_iterations,first,worst,half"
                    );
                }
                Some(StepTrace { out })
            }
            Err(e) => {
                eprintln!(
                    "{STEP_TRACE_ENV}: cannot open {}: {e}; not tracing",
                    path.to_string_lossy()
                );
                None
            }
        }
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
        half: Option<usize>,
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
            self.out,
            "attempt,{t:e},{h:e},{outcome},{err:e},{iterations},{},{worst},{}",
            first as u8,
            half.map(|h| h.to_string()).unwrap_or_default()
        );
    }

    /// A step attempt whose Newton iteration failed after `iterations`.
    pub(super) fn newton_failure(&mut self, t: f64, h: f64, iterations: usize, first: bool) {
        let _ = writeln!(
            self.out,
            "attempt,{t:e},{h:e},newton,,{iterations},{},,",
            first as u8
        );
    }

    /// An event located at `te`, where the run restarts.
    pub(super) fn event(&mut self, te: f64) {
        let _ = writeln!(self.out, "event,{te:e},,,,,,,");
    }
}
