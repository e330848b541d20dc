//! A per-attempt trace of the step loop, for studying where a run's attempts go
//! (README, "Where the attempts go"; `scripts/step_trace.py` summarises one). Off
//! unless [`super::RadauSettings::step_trace`] names a file (by default the one the
//! environment variable `FOXTAIL_STEP_TRACE` names, so any command can be traced):
//! then every [`super::integrate`] call appends to it one CSV line per step attempt and
//! per event, each line tagged with the call (`run`: process id and a counter), and
//! written by one `write` to a file opened for appending, so the integrations of an
//! optimizer's threads or of several processes interleave whole lines. It changes
//! nothing the integrator computes.
//!
//! With [`super::RadauSettings::step_trace_groups`] (`FOXTAIL_STEP_TRACE_GROUPS`) too,
//! each attempt whose error was estimated also appends a line to a second file: the
//! RMS scaled error of each of the system's [`super::OdeSystem::state_groups`] (the
//! robot's body and each bristle, positions and velocities together), whose squares,
//! weighted by the groups' sizes, sum to the square of the attempt's `err` times the
//! differential states where the groups cover them all (`err` is at least 1e-10,
//! RADAU5's floor). `scripts/step_trace.py --groups` bounds a multirate method's
//! saving with it (README, "Would a multirate method reach it"). Only with the trace on.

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

/// The environment variable that adds the per-group errors: the file to append them to.
pub const STEP_TRACE_GROUPS_ENV: &str = "FOXTAIL_STEP_TRACE_GROUPS";

/// The first field of the per-group file's header lines. Its lines: first, per traced
/// integration, `groups,RUN,` and one `NAME[SIZE]` per group (SIZE: its differential
/// states); then per attempt whose error was estimated
/// `attempt,RUN,t_s,h_s,outcome,err,nd,` and the groups' RMS scaled errors in that
/// order (`nd`: the differential states, over which `err` is the RMS). Lines carry
/// their run, so parallel integrations may interleave them.
const GROUPS_PREFIX: &str = "groups";

/// Integrations traced so far by this process.
static RUNS: AtomicUsize = AtomicUsize::new(0);

/// An open trace file.
pub(super) struct StepTrace {
    out: File,
    run: String,
    /// The `half` column: the system's positions, if it is second order.
    half: String,
    line: String,
    /// The per-group file, with the groups as differential-state index lists.
    groups: Option<(File, Vec<Vec<usize>>)>,
}

/// The groups' differential states: a second-order system's group covers its
/// positions `r` and the velocities `r + half`, all below `nd` (the algebraic states
/// carry no error).
fn group_states(
    groups: &[(String, std::ops::Range<usize>)],
    half: Option<usize>,
    nd: usize,
) -> Vec<Vec<usize>> {
    groups
        .iter()
        .map(|(_, r)| {
            let v = half.map(|m| r.clone().map(move |i| i + m));
            r.clone()
                .chain(v.into_iter().flatten())
                .filter(|&i| i < nd)
                .collect()
        })
        .collect()
}

/// Write `line` to `out` with one call, so that parallel integrations interleave
/// whole lines, and clear it (errors ignored: the trace must not stop a run).
fn emit(out: &mut File, line: &mut String) {
    let _ = out.write_all(line.as_bytes());
    line.clear();
}

impl StepTrace {
    /// The trace appending to `path`, if any, of a system with `half` positions if it
    /// is second order, and its per-group errors to `groups_path`, if any, for the
    /// system's `groups` (asked for only then) over its `nd` differential states (a
    /// file that cannot be opened is said once on stderr and the run goes on without
    /// it).
    pub(super) fn open(
        path: Option<&Path>,
        half: Option<usize>,
        groups_path: Option<&Path>,
        groups: impl FnOnce() -> Vec<(String, std::ops::Range<usize>)>,
        nd: usize,
    ) -> Option<Self> {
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
                    groups: None,
                };
                if trace.out.metadata().map(|m| m.len() == 0).unwrap_or(false) {
                    trace.line.push_str(HEADER);
                    trace.line.push('\n');
                    trace.flush();
                }
                if let Some(gp) = groups_path {
                    match OpenOptions::new().create(true).append(true).open(gp) {
                        Ok(mut f) => {
                            let groups = groups();
                            let states = group_states(&groups, half, nd);
                            let mut head = format!("{GROUPS_PREFIX},{}", trace.run);
                            for ((name, _), st) in groups.iter().zip(&states) {
                                let _ = write!(head, ",{name}[{}]", st.len());
                            }
                            head.push('\n');
                            emit(&mut f, &mut head);
                            trace.groups = Some((f, states));
                        }
                        Err(e) => eprintln!(
                            "step trace: cannot open {}: {e}; no per-group errors",
                            gp.display()
                        ),
                    }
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

    /// Write the line built in `self.line` to the trace file ([`emit`]).
    fn flush(&mut self) {
        emit(&mut self.out, &mut self.line);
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
        // both files' lines begin with the same fields: the per-group line is built
        // on them first, then cut back to them for the trace's own line
        let _ = write!(
            self.line,
            "attempt,{},{t:e},{h:e},{outcome},{err:e}",
            self.run
        );
        if let Some((f, states)) = &mut self.groups {
            let common = self.line.len();
            let _ = write!(self.line, ",{}", e.len());
            for st in states.iter() {
                let ss: f64 = st.iter().map(|&i| (e[i] / scal[i]).powi(2)).sum();
                let _ = write!(self.line, ",{:e}", (ss / st.len().max(1) as f64).sqrt());
            }
            self.line.push('\n');
            // one write, so that parallel integrations interleave whole lines
            let _ = f.write_all(self.line.as_bytes());
            self.line.truncate(common);
        }
        let _ = writeln!(
            self.line,
            ",{iterations},{},{worst},{}",
            first as u8, self.half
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
