//! Figure output for foxtail: line plots, stacked linear/log panels, log-scaled
//! heatmaps, bristle shape drawings and robot drawings, written with `plotters`
//! (and, for the animation and the side-by-side robot figure, as hand-written SVG).
//!
//! The tree, by kind of figure:
//! - this module: what every figure shares: the bundled font, the palette
//!   ([`PALETTE`], [`series_color`]), [`Series`], the choice of backend by file
//!   extension, and the numeric helpers (padded ranges, log ticks, tick labels,
//!   clipping) and drawing helpers (legend, "no data" captions);
//! - `series`: line plots ([`line_svg`]; over an index, [`indexed_line_svg`]), two
//!   panels linear/log
//!   ([`two_panel_svg`]) and stacked panels ([`stacked_svg`]);
//! - `curves`: a quantity over its ratio to a baseline, linear or log x
//!   ([`ratio_curves_svg`]; the payload curve);
//! - `heatmap`: log-scaled heatmaps ([`heatmap()`]);
//! - `histogram`: histograms of a sample with marked values ([`histogram_svg`]);
//! - `shapes`: bristle shapes over the ground line ([`shapes_svg`]);
//! - `strip`: a strip of robot frames, one panel per instant ([`robot_strip`]);
//! - [`animation`]: the animated SVG of a run and the [`animation::Frame`] of
//!   the robot at one instant that the robot figures draw;
//! - [`robot`]: robots in their pipes side by side, as SVG;
//! - [`files`]: atomic writes of files, JSON and figures (temp file + rename);
//! - [`simulation`]: everything `foxtail simulate --out` writes for a run (time
//!   series, summary, figures, animation), shared by the CLI, `reproduce` and Python;
//! - [`stress`]: the bristles' peak stress and amplitude against the material's
//!   yield and fatigue strength (`stress.svg`);
//! - [`page`]: the report pages of `foxtail reproduce` (`REPORT.md`, `index.html`,
//!   the README's generated section).
//!
//! Every plotters figure except the heatmap (which writes both) picks its
//! backend from the path: PNG when it ends in `.png`, SVG otherwise, with the
//! same layout.
//!
//! All entry points are tolerant of bad data: non-finite values are skipped (lines
//! are broken at them), empty inputs produce a figure whose caption says
//! "no data", and degenerate axis ranges (all values equal) are padded. Errors are
//! only returned for I/O failures and for structurally inconsistent inputs (such as
//! a heatmap whose value count does not match its grid).
//!
//! Text is rendered with the bundled DejaVu Sans font, registered with plotters
//! under the family name `"sans-serif"` the first time any function here is called.

pub mod animation;
mod curves;
pub mod files;
mod heatmap;
mod histogram;
pub mod page;
pub mod robot;
mod series;
mod shapes;
pub mod simulation;
pub mod stress;
mod strip;

pub use curves::{ratio_curves_svg, RatioCurves};
pub use heatmap::heatmap;
pub use histogram::histogram_svg;
pub use series::{indexed_line_svg, line_svg, parity_svg, stacked_svg, two_panel_svg};
pub use shapes::{grouped_shapes_svg, shapes_svg, ShapeGroup};
pub use strip::robot_strip;

use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Why a figure or a result file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A file could not be created, written or renamed.
    #[error("{what}: {source}")]
    File {
        /// What was being done, with the path.
        what: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// An I/O error without a path to name.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A value could not be written as JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// plotters failed to draw.
    #[error("plotting failed: {0}")]
    Draw(String),
    /// The data cannot be drawn (a range too large, cells out of order, ...).
    #[error("{0}")]
    Data(String),
}

impl PlotError {
    /// The same error, prefixed by what was being drawn.
    pub fn context(self, what: &str) -> PlotError {
        PlotError::Data(format!("{what}: {self}"))
    }

    /// An I/O error while `what` (which names the path).
    pub fn file(what: String) -> impl FnOnce(std::io::Error) -> PlotError {
        move |source| PlotError::File { what, source }
    }
}

/// This crate's results.
pub type Result<T, E = PlotError> = std::result::Result<T, E>;

/// Return a [`PlotError::Data`] built like `format!`.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::PlotError::Data(format!($($arg)*)))
    };
}
pub(crate) use bail;

/// Font family used for every piece of text.
const FONT: &str = "sans-serif";
/// Bundled font data, registered with plotters on first use.
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
/// Outcome of the one-time font registration.
static FONT_REGISTERED: OnceLock<bool> = OnceLock::new();

/// Colour of vertical marker lines and of "no data" notes.
const MARKER_COLOR: RGBColor = RGBColor(120, 120, 120);

/// The colours cycled through for series and shapes (matplotlib's "tab" order).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// The k-th colour of [`PALETTE`], cycling.
pub fn series_color(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// One line of a line plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label; an empty label leaves the series out of the legend.
    pub label: String,
    /// `(x, y)` points in drawing order. Non-finite points break the line.
    pub points: Vec<(f64, f64)>,
    /// Line colour.
    pub color: RGBColor,
    /// Draw the line dashed instead of solid.
    pub dashed: bool,
}

/// Registers the bundled font under [`FONT`] exactly once per process.
fn ensure_font() -> Result<()> {
    let ok = *FONT_REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        bail!("failed to register the bundled DejaVuSans.ttf font with plotters")
    }
}

/// Register the bundled font (DejaVu Sans as `sans-serif`) with plotters, for
/// figures drawn with plotters directly rather than through this crate (the design
/// map of `foxtail-optimize`). Idempotent.
pub fn register_bundled_font() -> Result<()> {
    ensure_font()
}

/// Width of `text` in the bundled font at `size`, pixels (0 if it cannot be measured).
fn text_width(text: &str, size: f64) -> f64 {
    if ensure_font().is_err() {
        return 0.0;
    }
    font(size)
        .font
        .box_size(text)
        .map_or(0.0, |(w, _)| f64::from(w))
}

/// Converts any displayable plotting error into a [`PlotError::Draw`].
fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

// ---------------------------------------------------------------------------
// Backends
// ---------------------------------------------------------------------------

/// The file format a figure is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    /// Vector graphics, plotters' `SVGBackend`.
    Svg,
    /// Raster graphics, plotters' `BitMapBackend`.
    Png,
}

impl Format {
    /// PNG when `path` ends in `.png` (any case), SVG otherwise.
    fn of(path: &Path) -> Self {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        {
            Self::Png
        } else {
            Self::Svg
        }
    }
}

/// A figure that can be drawn onto any plotters backend.
trait Figure {
    /// Draws the whole figure onto `root` (which it is expected to fill).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Draws `figure` at `size` pixels into `path` in `format`.
fn render(path: &Path, format: Format, size: (u32, u32), figure: &impl Figure) -> Result<()> {
    ensure_font()?;
    let presented = match format {
        Format::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            figure.draw(&root)?;
            root.present().map_err(draw_err)
        }
        Format::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            figure.draw(&root)?;
            root.present().map_err(draw_err)
        }
    };
    presented.map_err(|e| e.context(&format!("writing {}", path.display())))
}

/// Draws `figure` at `size` pixels into `path`, in the format its extension names.
fn render_by_extension(path: &Path, size: (u32, u32), figure: &impl Figure) -> Result<()> {
    render(path, Format::of(path), size, figure)
}

// ---------------------------------------------------------------------------
// Numeric helpers: ranges, ticks, labels, clipping
// ---------------------------------------------------------------------------

/// Axis-aligned box in data coordinates used for clipping.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bounds {
    x: (f64, f64),
    y: (f64, f64),
}

impl Bounds {
    fn new(x: &Range<f64>, y: &Range<f64>) -> Self {
        Self {
            x: (x.start, x.end),
            y: (y.start, y.end),
        }
    }

    fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x.0 && p.0 <= self.x.1 && p.1 >= self.y.0 && p.1 <= self.y.1
    }
}

/// Running min/max of finite values.
#[derive(Debug, Clone, Copy, Default)]
struct Extent(Option<(f64, f64)>);

impl Extent {
    fn add(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        self.0 = Some(match self.0 {
            None => (v, v),
            Some((lo, hi)) => (lo.min(v), hi.max(v)),
        });
    }

    fn get(self) -> Option<(f64, f64)> {
        self.0
    }
}

/// Turns `(lo, hi)` into a drawable range: a relative `margin` of the span is
/// added on both sides, and a degenerate (zero-width) range is widened.
fn padded_range(ext: Option<(f64, f64)>, margin: f64) -> Result<Range<f64>> {
    let (lo, hi) = ext.unwrap_or((0.0, 1.0));
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    let (lo, hi) = if span <= scale * 1e-9 || span <= f64::MIN_POSITIVE {
        let pad = if scale > 0.0 { 0.1 * scale } else { 1.0 };
        (lo - pad, hi + pad)
    } else {
        (lo - margin * span, hi + margin * span)
    };
    if lo.is_finite() && hi.is_finite() && lo < hi {
        Ok(lo..hi)
    } else {
        bail!("data range [{lo}, {hi}] is too large to plot")
    }
}

/// Like [`padded_range`] but for log10-space values: the total span is at least
/// 0.2 decades so tick labels stay distinguishable.
fn padded_log_range(ext: Option<(f64, f64)>, margin: f64) -> Result<Range<f64>> {
    let (lo, hi) = ext.unwrap_or((0.0, 1.0));
    let (lo, hi) = (lo - margin * (hi - lo), hi + margin * (hi - lo));
    let min_span = 0.2;
    let (lo, hi) = if hi - lo < min_span {
        let mid = 0.5 * (lo + hi);
        (mid - 0.5 * min_span, mid + 0.5 * min_span)
    } else {
        (lo, hi)
    };
    if lo.is_finite() && hi.is_finite() && lo < hi {
        Ok(lo..hi)
    } else {
        bail!("log data range [{lo}, {hi}] is too large to plot")
    }
}

/// A "nice" step (1, 2 or 5 times a power of ten) giving about `target` ticks
/// over `span`.
fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let m = if norm < 1.5 {
        1.0
    } else if norm < 3.5 {
        2.0
    } else if norm < 7.5 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// Major and minor tick positions (in log10 space) for a log axis spanning
/// `range` (also in log10 space).
fn log_ticks(range: &Range<f64>) -> (Vec<f64>, Vec<f64>) {
    let (a, b) = (range.start, range.end);
    let span = b - a;
    let eps = 1e-9 * span.max(1.0);
    let inside = |v: f64| v >= a - eps && v <= b + eps;
    let k0 = a.floor() as i64;
    let k1 = b.ceil() as i64;
    let decades: Vec<f64> = (k0..=k1).map(|k| k as f64).filter(|&v| inside(v)).collect();

    if decades.len() >= 3 {
        let stride = decades.len().div_ceil(10).max(1);
        let major: Vec<f64> = decades.iter().copied().step_by(stride).collect();
        let minor = if stride == 1 && span <= 8.0 {
            (k0..=k1)
                .flat_map(|k| (2..=9).map(move |m| k as f64 + f64::from(m).log10()))
                .filter(|&v| inside(v))
                .collect()
        } else {
            Vec::new()
        };
        return (major, minor);
    }

    let one_two_five: Vec<f64> = (k0..=k1)
        .flat_map(|k| [1.0f64, 2.0, 5.0].map(|m| k as f64 + m.log10()))
        .filter(|&v| inside(v))
        .collect();
    if one_two_five.len() >= 3 {
        let minor = (k0..=k1)
            .flat_map(|k| (1..=9).map(move |m| k as f64 + f64::from(m).log10()))
            .filter(|&v| inside(v))
            .collect();
        return (one_two_five, minor);
    }

    // Less than about half a decade: linear ticks in value space.
    let (lo, hi) = (10f64.powf(a), 10f64.powf(b));
    let step = nice_step(hi - lo, 5);
    let mut major = Vec::new();
    if step.is_finite() && step > 0.0 {
        let mut n = (lo / step).ceil();
        while n * step <= hi * (1.0 + 1e-12) && major.len() < 50 {
            let v = (n * step).log10();
            if inside(v) {
                major.push(v);
            }
            n += 1.0;
        }
    }
    (major, Vec::new())
}

/// Compact tick label for a value in original units (used on log axes).
fn format_value(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let exp = v.abs().log10().floor();
    if !(-3.0..5.0).contains(&exp) {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((mantissa, e)) => format!("{}e{e}", trim_zeros(mantissa)),
            None => s,
        }
    } else {
        let decimals = (3.0 - exp).max(0.0) as usize;
        trim_zeros(&format!("{v:.decimals$}")).to_string()
    }
}

/// Tick label for a log10-space axis value, in original units.
fn format_log_label(v: f64) -> String {
    let k = v.round();
    if (v - k).abs() < 1e-9 && !(-3.0..5.0).contains(&k) {
        // Exact decades far from 1: avoid under/overflow of 10^v.
        format!("1e{k}")
    } else {
        format_value(10f64.powf(v))
    }
}

/// Removes trailing zeros (and a trailing decimal point) from a decimal string.
fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// Splits a point sequence into runs of consecutive points accepted by `map`
/// (which may also transform them); rejected or non-finite points break runs.
fn runs(
    points: &[(f64, f64)],
    map: impl Fn((f64, f64)) -> Option<(f64, f64)>,
) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &p in points {
        match map(p).filter(|q| q.0.is_finite() && q.1.is_finite()) {
            Some(q) => cur.push(q),
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Liang–Barsky clipping of the segment `p0`–`p1` to `b`; returns the parameter
/// interval `(t0, t1)` of the visible part, if any.
fn clip_segment(p0: (f64, f64), p1: (f64, f64), b: &Bounds) -> Option<(f64, f64)> {
    let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, p0.0 - b.x.0),
        (dx, b.x.1 - p0.0),
        (-dy, p0.1 - b.y.0),
        (dy, b.y.1 - p0.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Clips a polyline to `b`, returning the visible pieces. A single point is
/// kept if it lies inside.
fn clip_polyline(line: &[(f64, f64)], b: &Bounds) -> Vec<Vec<(f64, f64)>> {
    if line.len() == 1 {
        return if b.contains(line[0]) {
            vec![line.to_vec()]
        } else {
            Vec::new()
        };
    }
    let lerp =
        |p: (f64, f64), q: (f64, f64), t: f64| (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1));
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in line.windows(2) {
        let (p, q) = (w[0], w[1]);
        match clip_segment(p, q, b) {
            Some((t0, t1)) => {
                if t0 > 0.0 || cur.is_empty() {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(lerp(p, q, t0));
                }
                cur.push(lerp(p, q, t1));
                if t1 < 1.0 {
                    out.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

// ---------------------------------------------------------------------------
// Shared drawing helpers
// ---------------------------------------------------------------------------

/// Text style in the bundled font.
fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// Fills `root` with white and draws `"<title> (no data)"` with a centred note.
fn draw_no_data<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str) -> Result<()> {
    root.fill(&WHITE).map_err(draw_err)?;
    let caption = if title.is_empty() {
        "no data".to_string()
    } else {
        format!("{title} (no data)")
    };
    let area = root.titled(&caption, font(22.0)).map_err(draw_err)?;
    draw_centered_note(&area, "no data")
}

/// Draws `text` in the middle of `area` in grey.
fn draw_centered_note<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    let style = font(18.0)
        .color(&MARKER_COLOR)
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ));
    area.draw(&Text::new(
        text.to_string(),
        ((w / 2) as i32, (h / 2) as i32),
        style,
    ))
    .map_err(draw_err)
}

/// Draws one series (already transformed into chart coordinates, split into
/// runs) clipped to `bounds`, registering its legend entry on the first piece.
fn draw_runs<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    series: &Series,
    pieces: Vec<Vec<(f64, f64)>>,
    bounds: &Bounds,
) -> Result<bool>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let style = series.color.stroke_width(2);
    let mut labelled = series.label.is_empty();
    let mut drew = false;
    for piece in pieces.iter().flat_map(|r| clip_polyline(r, bounds)) {
        let anno = if piece.len() == 1 {
            chart
                .draw_series(std::iter::once(Circle::new(piece[0], 3, style.filled())))
                .map_err(draw_err)?
        } else if series.dashed {
            chart
                .draw_series(std::iter::once(DashedPathElement::new(piece, 8, 5, style)))
                .map_err(draw_err)?
        } else {
            chart
                .draw_series(std::iter::once(PathElement::new(piece, style)))
                .map_err(draw_err)?
        };
        drew = true;
        if !labelled {
            labelled = true;
            anno.label(series.label.as_str());
            if series.dashed {
                anno.legend(move |(x, y)| {
                    DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, style)
                });
            } else {
                anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
            }
        }
    }
    Ok(drew && !series.label.is_empty())
}

/// Draws the legend box in the upper right corner.
fn draw_legend<'a, DB, X, Y>(chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>) -> Result<()>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    draw_legend_at(chart, SeriesLabelPosition::UpperRight)
}

/// [`draw_legend`] at `position` (a figure whose curves fall to the right puts it
/// where they leave room).
fn draw_legend_at<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(font(14.0))
        .draw()
        .map_err(draw_err)
}

/// Extent of the finite x and y values of all series, with an optional filter
/// and transform applied to each point first.
fn series_extent(
    series: &[Series],
    map: impl Fn((f64, f64)) -> Option<(f64, f64)>,
) -> (Extent, Extent) {
    let mut ex = Extent::default();
    let mut ey = Extent::default();
    for p in series.iter().flat_map(|s| s.points.iter().copied()) {
        if let Some((x, y)) = map(p).filter(|q| q.0.is_finite() && q.1.is_finite()) {
            ex.add(x);
            ey.add(y);
        }
    }
    (ex, ey)
}

/// Log-panel transform: keeps points with positive y and maps y to log10(y).
fn to_log((x, y): (f64, f64)) -> Option<(f64, f64)> {
    (y > 0.0).then(|| (x, y.log10()))
}

/// Identity transform for linear panels.
fn linear(p: (f64, f64)) -> Option<(f64, f64)> {
    Some(p)
}

/// A y axis whose values are log10 of the data, with explicit decade-style tick
/// positions (see [`log_ticks`]); labels are formatted in original units.
#[derive(Debug, Clone)]
struct LogAxis {
    range: Range<f64>,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl LogAxis {
    fn new(range: Range<f64>) -> Self {
        let (major, minor) = log_ticks(&range);
        Self {
            range,
            major,
            minor,
        }
    }
}

impl Ranged for LogAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.range.start) / (self.range.end - self.range.start);
        let len = f64::from(limit.1) - f64::from(limit.0);
        let px = f64::from(limit.0) + len * t;
        if px.is_nan() {
            limit.0
        } else {
            // Saturating float-to-int conversion keeps wild values harmless.
            px.round() as i32
        }
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.range.clone()
    }
}

#[cfg(test)]
mod test_support {
    //! Output folders and checks shared by the figure tests.

    use std::path::{Path, PathBuf};

    use plotters::style::RGBColor;

    use super::Series;

    /// Fresh, unique output directory for one test; removed again when the test
    /// finishes unless `FOXTAIL_KEEP_PLOTS` is set (to inspect the figures).
    pub(super) struct OutDir(PathBuf);

    impl std::ops::Deref for OutDir {
        type Target = Path;
        fn deref(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for OutDir {
        fn drop(&mut self) {
            if std::env::var_os("FOXTAIL_KEEP_PLOTS").is_none() {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    pub(super) fn out_dir(name: &str) -> OutDir {
        let dir = std::env::temp_dir().join(format!("foxtail-plot-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create test output dir");
        OutDir(dir)
    }

    pub(super) fn assert_nonempty(path: &Path) {
        let meta =
            std::fs::metadata(path).unwrap_or_else(|e| panic!("{} missing: {e}", path.display()));
        assert!(meta.len() > 0, "{} is empty", path.display());
    }

    /// Asserts that `path` holds a PNG (starts with the PNG signature).
    pub(super) fn assert_png(path: &Path) {
        let bytes =
            std::fs::read(path).unwrap_or_else(|e| panic!("{} missing: {e}", path.display()));
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{} is not a PNG",
            path.display()
        );
    }

    /// The text of every `<text>` element of an SVG, trimmed, in order.
    pub(super) fn svg_texts(path: &Path) -> Vec<String> {
        let svg = std::fs::read_to_string(path).expect("read svg");
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = t.split_once('>')?.1;
                Some(body.split_once("</text>")?.0.trim().to_string())
            })
            .collect()
    }

    pub(super) fn series(
        label: &str,
        points: Vec<(f64, f64)>,
        color: RGBColor,
        dashed: bool,
    ) -> Series {
        Series {
            label: label.to_string(),
            points,
            color,
            dashed,
        }
    }
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::test_support::{assert_nonempty, assert_png, out_dir, series};
    use super::*;

    #[test]
    fn hostile_inputs_do_not_panic() {
        let dir = out_dir("hostile");
        let weird = [
            series(
                "weird",
                vec![
                    (f64::NAN, 1.0),
                    (f64::INFINITY, 2.0),
                    (1.0, f64::NEG_INFINITY),
                    (2.0, 1e-300),
                    (3.0, 1e300),
                ],
                BLUE,
                true,
            ),
            series("nan only", vec![(f64::NAN, f64::NAN)], RED, false),
        ];
        let markers = vec![(f64::NAN, "nan".to_string()), (2.5, String::new())];
        let p = dir.join("weird-line.svg");
        line_svg(&p, "", "", "", &weird).expect("weird line plot");
        assert_nonempty(&p);
        let p = dir.join("weird-parity.svg");
        let odd = [
            (f64::NAN, 1.0),
            (f64::INFINITY, 2.0),
            (1.0, 1e300),
            (2.0, -1e300),
        ];
        parity_svg(&p, "", "", "", &odd, "designs").expect("weird parity plot");
        assert_nonempty(&p);
        parity_svg(&p, "", "", "", &odd[..2], "designs").expect("parity plot without data");
        assert!(std::fs::read_to_string(&p).unwrap().contains("no data"));
        let p = dir.join("weird-two.svg");
        two_panel_svg(&p, "", "", "", &weird, "", &weird, &markers).expect("weird two panel");
        assert_nonempty(&p);

        let (png, svg) = (dir.join("weird.png"), dir.join("weird.svg"));
        let values = [
            Some(f64::NAN),
            Some(f64::INFINITY),
            Some(1e-300),
            Some(1e300),
        ];
        let overlays = vec![(
            String::new(),
            vec![(f64::NAN, 0.0), (-1e9, -1e9), (1e9, 1e9), (0.5, 0.5)],
        )];
        heatmap(
            &png,
            &svg,
            "",
            "",
            "",
            &[0.0, 1.0],
            &[0.0, 1.0],
            &values,
            "",
            &overlays,
        )
        .expect("weird heatmap");
        assert_nonempty(&png);
        assert!(heatmap(
            &png,
            &svg,
            "",
            "",
            "",
            &[1.0, 0.0],
            &[0.0],
            &values[..2],
            "",
            &[]
        )
        .is_err());

        let p = dir.join("weird-shapes.svg");
        let shapes = vec![(
            String::new(),
            vec![
                (f64::NAN, 0.0),
                (0.0, 0.0),
                (0.0, f64::INFINITY),
                (0.0, 0.0),
            ],
        )];
        shapes_svg(&p, "", &shapes, f64::INFINITY).expect("weird shapes");
        assert_nonempty(&p);
    }

    #[test]
    fn a_png_path_gives_a_png_with_the_same_figure() {
        let dir = out_dir("png");
        let line = [series(
            "sin",
            (0..40)
                .map(|i| (f64::from(i) * 0.1, (f64::from(i) * 0.1).sin()))
                .collect(),
            BLUE,
            false,
        )];
        let ratio = [series("ratio", vec![(0.0, 1.0), (3.9, 100.0)], RED, true)];
        for ext in ["svg", "png", "PNG"] {
            let p = dir.join(format!("line.{ext}"));
            line_svg(&p, "Line", "x", "y", &line).expect("line plot");
            let p2 = dir.join(format!("two.{ext}"));
            two_panel_svg(
                &p2,
                "Two",
                "x",
                "y",
                &line,
                "ratio",
                &ratio,
                &[(1.0, "m".into())],
            )
            .expect("two panel");
            let panels = vec![
                ("a".to_string(), "y".to_string(), line.to_vec()),
                ("b".to_string(), "r".to_string(), ratio.to_vec()),
            ];
            let p3 = dir.join(format!("stacked.{ext}"));
            stacked_svg(&p3, "x", &panels).expect("stacked");
            let p4 = dir.join(format!("shapes.{ext}"));
            shapes_svg(&p4, "Shapes", &[("s".into(), line[0].points.clone())], -1.0)
                .expect("shapes");
            for p in [p, p2, p3, p4] {
                if ext == "svg" {
                    let text = std::fs::read_to_string(&p).expect("read svg");
                    assert!(text.starts_with("<svg"), "{} is not an SVG", p.display());
                } else {
                    assert_png(&p);
                }
            }
        }
        // "no data" figures too
        let p = dir.join("empty.png");
        line_svg(&p, "Empty", "x", "y", &[]).expect("empty line plot");
        assert_png(&p);
    }

    #[test]
    fn tick_helpers() {
        assert_eq!(format_value(100.0), "100");
        assert_eq!(format_value(0.01), "0.01");
        assert_eq!(format_value(1e6), "1e6");
        assert_eq!(format_value(2.0000000000000004), "2");
        assert_eq!(format_log_label(-330.0), "1e-330");
        assert_eq!(format_log_label(2.0), "100");
        let (major, _) = log_ticks(&(0.0..3.0));
        assert_eq!(major.len(), 4);
        let (major, _) = log_ticks(&(0.01..0.05));
        assert!(!major.is_empty());
        assert!(padded_range(Some((1.0, 1.0)), 0.05).is_ok());
        assert!(padded_range(Some((0.0, 0.0)), 0.05).is_ok());
        let pieces = clip_polyline(
            &[(-1.0, 0.5), (0.5, 0.5), (2.0, 0.5)],
            &Bounds {
                x: (0.0, 1.0),
                y: (0.0, 1.0),
            },
        );
        assert_eq!(pieces, vec![vec![(0.0, 0.5), (0.5, 0.5), (1.0, 0.5)]]);
    }
}
