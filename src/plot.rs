//! Figure output for foxtail: line plots, stacked linear/log panels, log-scaled
//! heatmaps and bristle shape drawings, written with `plotters` as SVG (and PNG
//! for heatmaps).
//!
//! All entry points are tolerant of bad data: non-finite values are skipped (lines
//! are broken at them), empty inputs produce a figure whose caption says
//! "no data", and degenerate axis ranges (all values equal) are padded. Errors are
//! only returned for I/O failures and for structurally inconsistent inputs (such as
//! a heatmap whose value count does not match its grid).
//!
//! Text is rendered with the bundled DejaVu Sans font, registered with plotters
//! under the family name `"sans-serif"` the first time any function here is called.

use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

use anyhow::{anyhow, bail, Context, Result};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::full_palette::BROWN;

/// Font family used for every piece of text.
const FONT: &str = "sans-serif";
/// Bundled font data, registered with plotters on first use.
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// Outcome of the one-time font registration.
static FONT_REGISTERED: OnceLock<bool> = OnceLock::new();

/// Size of the single-panel line-plot SVG figure, in pixels.
const LINE_SIZE: (u32, u32) = (1000, 650);
/// Size of the two-panel SVG figure, in pixels.
const TWO_PANEL_SIZE: (u32, u32) = (1000, 800);
/// Size of the heatmap figures (PNG and SVG), in pixels.
const HEATMAP_SIZE: (u32, u32) = (900, 700);
/// Size of the bristle-shape SVG figure, in pixels.
const SHAPES_SIZE: (u32, u32) = (900, 750);

/// Colour of heatmap cells without a value (unconverged points).
const MISSING_COLOR: RGBColor = RGBColor(210, 210, 210);
/// Colour of heatmap cells whose value cannot be shown on a log scale.
const INVALID_COLOR: RGBColor = RGBColor(150, 150, 150);
/// Colour of vertical marker lines.
const MARKER_COLOR: RGBColor = RGBColor(120, 120, 120);
/// Line colours for heatmap overlays (the first one is red).
const OVERLAY_COLORS: [RGBColor; 4] = [
    RGBColor(230, 0, 0),
    RGBColor(255, 140, 0),
    RGBColor(255, 0, 255),
    RGBColor(0, 200, 255),
];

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

/// Converts any displayable plotting error into an [`anyhow::Error`].
fn draw_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

// ---------------------------------------------------------------------------
// Public API
// ---------------------------------------------------------------------------

/// Two stacked panels sharing the x axis, written as SVG: the top panel linear y
/// (e.g. normal forces), the bottom panel log10 y (e.g. force ratio). Vertical
/// markers (x values with a text label) are drawn across both panels as thin
/// grey dashed lines. Points with non-positive y are skipped on the log panel.
///
/// Non-finite points (and non-positive ones on the log panel) break the line
/// rather than being bridged. If neither panel has any drawable point the figure
/// only carries a "no data" caption.
#[allow(clippy::too_many_arguments)]
pub fn two_panel_svg(
    path: &Path,
    title: &str,
    x_label: &str,
    top_y_label: &str,
    top: &[Series],
    bottom_y_label: &str,
    bottom: &[Series],
    markers: &[(f64, String)],
) -> Result<()> {
    ensure_font()?;
    let root = SVGBackend::new(path, TWO_PANEL_SIZE).into_drawing_area();
    draw_two_panel(
        &root,
        title,
        x_label,
        top_y_label,
        top,
        bottom_y_label,
        bottom,
        markers,
    )?;
    root.present()
        .map_err(draw_err)
        .with_context(|| format!("writing {}", path.display()))
}

/// Heatmap of a scalar on a regular grid, with a log10 colour scale (viridis),
/// a colour bar with tick labels in the original units (e.g. 1, 10, 100), labelled axes,
/// and cells whose value is None drawn in light grey (and listed in the caption as
/// "N unconverged points" when N > 0). `values[j * xs.len() + i]` is the value at
/// `(xs[i], ys[j])`; xs and ys are cell centres, increasing. Optional overlay polylines
/// (e.g. an analytic boundary) are drawn in white/red with a legend label.
/// Written both as PNG (bitmap backend, e.g. 900x700) and SVG.
///
/// Values that cannot be shown on a log scale (`Some` of zero, negative or
/// non-finite numbers) are drawn in a darker grey and counted as "invalid values"
/// in the caption. Empty `xs` or `ys` give a "no data" figure. Returns an error if
/// `values.len() != xs.len() * ys.len()` or if `xs`/`ys` are not finite and
/// strictly increasing.
#[allow(clippy::too_many_arguments)]
pub fn heatmap(
    png_path: &Path,
    svg_path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    values: &[Option<f64>],
    colorbar_label: &str,
    overlays: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    ensure_font()?;
    let grid = HeatGrid::new(xs, ys, values)?;
    let args = HeatmapArgs {
        title,
        x_label,
        y_label,
        colorbar_label,
        overlays,
    };
    {
        let root = BitMapBackend::new(png_path, HEATMAP_SIZE).into_drawing_area();
        draw_heatmap(&root, &args, grid.as_ref())?;
        root.present()
            .map_err(draw_err)
            .with_context(|| format!("writing {}", png_path.display()))?;
    }
    let root = SVGBackend::new(svg_path, HEATMAP_SIZE).into_drawing_area();
    draw_heatmap(&root, &args, grid.as_ref())?;
    root.present()
        .map_err(draw_err)
        .with_context(|| format!("writing {}", svg_path.display()))
}

/// Simple single-panel line plot (linear axes), SVG.
///
/// Non-finite points break the line; a series without drawable points is left
/// out, and a plot with no drawable points at all carries a "no data" caption.
pub fn line_svg(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    ensure_font()?;
    let root = SVGBackend::new(path, LINE_SIZE).into_drawing_area();
    draw_line_plot(&root, title, x_label, y_label, series)?;
    root.present()
        .map_err(draw_err)
        .with_context(|| format!("writing {}", path.display()))
}

/// Stacked line-plot panels sharing the x axis (one per `(title, y label, series)`),
/// SVG: the layout of the paper's multi-graph result figures (e.g. figure 27).
pub fn stacked_svg(
    path: &Path,
    x_label: &str,
    panels: &[(String, String, Vec<Series>)],
) -> Result<()> {
    ensure_font()?;
    let n = panels.len().max(1);
    let root = SVGBackend::new(path, (LINE_SIZE.0, 330 * n as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    for (area, (title, y_label, series)) in root.split_evenly((n, 1)).iter().zip(panels) {
        draw_line_plot(area, title, x_label, y_label, series)?;
    }
    root.present()
        .map_err(draw_err)
        .with_context(|| format!("writing {}", path.display()))
}

/// Bristle shapes: each shape is a polyline of (x_mm, y_mm) joint positions with a label,
/// drawn with equal axis scaling, the ground line y = ground_mm drawn, SVG.
///
/// Joints are marked with dots; the region below the ground line is lightly
/// shaded. Non-finite joints break the polyline. With no drawable joint the
/// figure carries a "no data" caption.
pub fn shapes_svg(
    path: &Path,
    title: &str,
    shapes: &[(String, Vec<(f64, f64)>)],
    ground_mm: f64,
) -> Result<()> {
    ensure_font()?;
    let root = SVGBackend::new(path, SHAPES_SIZE).into_drawing_area();
    draw_shapes(&root, title, shapes, ground_mm)?;
    root.present()
        .map_err(draw_err)
        .with_context(|| format!("writing {}", path.display()))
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
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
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

// ---------------------------------------------------------------------------
// Line plot
// ---------------------------------------------------------------------------

fn draw_line_plot<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let (ex, ey) = series_extent(series, linear);
    if ex.get().is_none() {
        return draw_no_data(root, title);
    }
    root.fill(&WHITE).map_err(draw_err)?;
    let xr = padded_range(ex.get(), 0.0)?;
    let yr = padded_range(ey.get(), 0.05)?;
    let bounds = Bounds::new(&xr, &yr);
    let mut chart = ChartBuilder::on(root)
        .caption(title, font(22.0))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(xr, yr)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(font(14.0))
        .axis_desc_style(font(16.0))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(draw_err)?;
    let mut any_label = false;
    for s in series {
        any_label |= draw_runs(&mut chart, s, runs(&s.points, linear), &bounds)?;
    }
    if any_label {
        draw_legend(&mut chart)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Two stacked panels
// ---------------------------------------------------------------------------

#[allow(clippy::too_many_arguments)]
fn draw_two_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    top_y_label: &str,
    top: &[Series],
    bottom_y_label: &str,
    bottom: &[Series],
    markers: &[(f64, String)],
) -> Result<()> {
    let (tx, ty) = series_extent(top, linear);
    let (bx, by) = series_extent(bottom, to_log);
    if tx.get().is_none() && bx.get().is_none() {
        return draw_no_data(root, title);
    }
    root.fill(&WHITE).map_err(draw_err)?;
    let area = root.titled(title, font(22.0)).map_err(draw_err)?;

    let mut ex = Extent::default();
    for (lo, hi) in [tx.get(), bx.get()].into_iter().flatten() {
        ex.add(lo);
        ex.add(hi);
    }
    let markers: Vec<(f64, &str)> = markers
        .iter()
        .filter(|(x, _)| x.is_finite())
        .map(|(x, l)| (*x, l.as_str()))
        .collect();
    for (x, _) in &markers {
        ex.add(*x);
    }
    let xr = padded_range(ex.get(), 0.0)?;
    let top_yr = padded_range(ty.get(), 0.05)?;
    let bot_yr = padded_log_range(by.get(), 0.05)?;

    let (_, h) = area.dim_in_pixel();
    let (top_area, bot_area) = area.split_vertically((h as f64 * 0.47) as i32);
    let y_area = 85;
    let right = 20;

    // Top panel: linear y, no x tick labels (shared with the bottom panel).
    let mut top_chart = ChartBuilder::on(&top_area)
        .margin_top(25)
        .margin_right(right)
        .margin_left(10)
        .margin_bottom(5)
        .x_label_area_size(0)
        .y_label_area_size(y_area)
        .build_cartesian_2d(xr.clone(), top_yr.clone())
        .map_err(draw_err)?;
    top_chart
        .configure_mesh()
        .y_desc(top_y_label)
        .label_style(font(14.0))
        .axis_desc_style(font(16.0))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(draw_err)?;
    // Frame the panel (the x axis line is otherwise missing without a label area).
    top_chart
        .draw_series(std::iter::once(Rectangle::new(
            [(xr.start, top_yr.start), (xr.end, top_yr.end)],
            BLACK.stroke_width(1),
        )))
        .map_err(draw_err)?;

    // Bottom panel: log10 y (stored in log space, labelled in original units).
    let mut bot_chart = ChartBuilder::on(&bot_area)
        .margin_top(5)
        .margin_right(right)
        .margin_left(10)
        .margin_bottom(10)
        .x_label_area_size(50)
        .y_label_area_size(y_area)
        .build_cartesian_2d(xr.clone(), LogAxis::new(bot_yr.clone()))
        .map_err(draw_err)?;
    bot_chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(bottom_y_label)
        .y_label_formatter(&|v: &f64| format_log_label(*v))
        .label_style(font(14.0))
        .axis_desc_style(font(16.0))
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(draw_err)?;

    // Markers across both panels.
    let marker_style = MARKER_COLOR.stroke_width(1);
    for (i, (x, label)) in markers.iter().enumerate() {
        top_chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(*x, top_yr.start), (*x, top_yr.end)],
                6,
                4,
                marker_style,
            )))
            .map_err(draw_err)?;
        bot_chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(*x, bot_yr.start), (*x, bot_yr.end)],
                6,
                4,
                marker_style,
            )))
            .map_err(draw_err)?;
        if !label.is_empty() {
            let dy = -20 + 13 * (i % 2) as i32;
            top_chart
                .draw_series(std::iter::once(
                    EmptyElement::at((*x, top_yr.end))
                        + Text::new(label.to_string(), (3, dy), font(12.0).color(&MARKER_COLOR)),
                ))
                .map_err(draw_err)?;
        }
    }

    // Data.
    let top_bounds = Bounds::new(&xr, &top_yr);
    let mut top_label = false;
    for s in top {
        top_label |= draw_runs(&mut top_chart, s, runs(&s.points, linear), &top_bounds)?;
    }
    if ty.get().is_none() {
        draw_centered_note(&top_chart.plotting_area().strip_coord_spec(), "no data")?;
    }
    if top_label {
        draw_legend(&mut top_chart)?;
    }

    let bot_bounds = Bounds::new(&xr, &bot_yr);
    let mut bot_label = false;
    for s in bottom {
        bot_label |= draw_runs(&mut bot_chart, s, runs(&s.points, to_log), &bot_bounds)?;
    }
    if by.get().is_none() {
        draw_centered_note(&bot_chart.plotting_area().strip_coord_spec(), "no data")?;
    }
    if bot_label {
        draw_legend(&mut bot_chart)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Heatmap
// ---------------------------------------------------------------------------

/// Text arguments and overlays of a heatmap.
struct HeatmapArgs<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    colorbar_label: &'a str,
    overlays: &'a [(String, Vec<(f64, f64)>)],
}

/// Validated heatmap grid with cell edges.
struct HeatGrid<'a> {
    x_edges: Vec<f64>,
    y_edges: Vec<f64>,
    nx: usize,
    values: &'a [Option<f64>],
}

impl<'a> HeatGrid<'a> {
    /// Validates the grid; `Ok(None)` means there is nothing to draw.
    fn new(xs: &[f64], ys: &[f64], values: &'a [Option<f64>]) -> Result<Option<Self>> {
        if xs.is_empty() || ys.is_empty() {
            return Ok(None);
        }
        let expected = xs
            .len()
            .checked_mul(ys.len())
            .ok_or_else(|| anyhow!("heatmap grid {}x{} is too large", xs.len(), ys.len()))?;
        if values.len() != expected {
            bail!(
                "heatmap has {} values but the grid is {}x{} = {expected}",
                values.len(),
                xs.len(),
                ys.len()
            );
        }
        Ok(Some(Self {
            x_edges: cell_edges(xs).context("heatmap x coordinates")?,
            y_edges: cell_edges(ys).context("heatmap y coordinates")?,
            nx: xs.len(),
            values,
        }))
    }
}

/// Cell edges for increasing cell centres: midpoints between neighbours, and
/// half a spacing beyond the outermost centres.
fn cell_edges(c: &[f64]) -> Result<Vec<f64>> {
    if c.iter().any(|v| !v.is_finite()) {
        bail!("cell centres must be finite");
    }
    if c.windows(2).any(|w| w[1] <= w[0]) {
        bail!("cell centres must be strictly increasing");
    }
    let n = c.len();
    let mut e = Vec::with_capacity(n + 1);
    if n == 1 {
        let half = if c[0] != 0.0 { 0.1 * c[0].abs() } else { 0.5 };
        e.push(c[0] - half);
        e.push(c[0] + half);
    } else {
        e.push(c[0] - 0.5 * (c[1] - c[0]));
        e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    }
    if e.iter().all(|v| v.is_finite()) {
        Ok(e)
    } else {
        bail!("cell edges overflow")
    }
}

/// Viridis colour for a log10 value within the colour range.
fn viridis(log_v: f64, range: &Range<f64>) -> RGBColor {
    let t = ((log_v - range.start) / (range.end - range.start)).clamp(0.0, 1.0);
    let t = if t.is_finite() { t } else { 0.0 };
    ViridisRGB::get_color(t)
}

fn draw_heatmap<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    args: &HeatmapArgs<'_>,
    grid: Option<&HeatGrid<'_>>,
) -> Result<()> {
    let Some(grid) = grid else {
        return draw_no_data(root, args.title);
    };

    // Classify values and find the colour range (log10 of positive values).
    let mut n_missing = 0usize;
    let mut n_invalid = 0usize;
    let mut ext = Extent::default();
    for v in grid.values {
        match v {
            None => n_missing += 1,
            Some(v) if v.is_finite() && *v > 0.0 && v.log10().is_finite() => ext.add(v.log10()),
            Some(_) => n_invalid += 1,
        }
    }
    let mut notes = Vec::new();
    if ext.get().is_none() {
        notes.push("no data".to_string());
    }
    if n_missing > 0 {
        notes.push(format!(
            "{n_missing} unconverged point{}",
            if n_missing == 1 { "" } else { "s" }
        ));
    }
    if n_invalid > 0 {
        notes.push(format!(
            "{n_invalid} invalid value{}",
            if n_invalid == 1 { "" } else { "s" }
        ));
    }
    let caption = match (args.title.is_empty(), notes.is_empty()) {
        (_, true) => args.title.to_string(),
        (true, false) => notes.join(", "),
        (false, false) => format!("{} ({})", args.title, notes.join(", ")),
    };
    let crange = padded_log_range(ext.get(), 0.0)?;

    root.fill(&WHITE).map_err(draw_err)?;
    let area = root.titled(&caption, font(20.0)).map_err(draw_err)?;
    let (w, _) = area.dim_in_pixel();
    let bar_w = 130u32.min(w / 3);
    let (main, bar) = area.split_horizontally((w - bar_w) as i32);

    let xr = grid.x_edges[0]..grid.x_edges[grid.x_edges.len() - 1];
    let yr = grid.y_edges[0]..grid.y_edges[grid.y_edges.len() - 1];
    let margin_top = 15;
    let x_area = 50;
    let mut chart = ChartBuilder::on(&main)
        .margin_top(margin_top)
        .margin_bottom(10)
        .margin_left(10)
        .margin_right(10)
        .x_label_area_size(x_area)
        .y_label_area_size(80)
        .build_cartesian_2d(xr.clone(), yr.clone())
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(args.x_label)
        .y_desc(args.y_label)
        .label_style(font(14.0))
        .axis_desc_style(font(16.0))
        .draw()
        .map_err(draw_err)?;

    let cells = grid.values.iter().enumerate().map(|(k, v)| {
        let (i, j) = (k % grid.nx, k / grid.nx);
        let color = match v {
            None => MISSING_COLOR,
            Some(v) if v.is_finite() && *v > 0.0 => viridis(v.log10(), &crange),
            Some(_) => INVALID_COLOR,
        };
        Rectangle::new(
            [
                (grid.x_edges[i], grid.y_edges[j]),
                (grid.x_edges[i + 1], grid.y_edges[j + 1]),
            ],
            color.filled(),
        )
    });
    chart.draw_series(cells).map_err(draw_err)?;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(xr.start, yr.start), (xr.end, yr.end)],
            BLACK.stroke_width(1),
        )))
        .map_err(draw_err)?;

    // Overlays: white halo under a coloured line.
    let bounds = Bounds::new(&xr, &yr);
    let mut any_label = false;
    for (k, (label, pts)) in args.overlays.iter().enumerate() {
        let color = OVERLAY_COLORS[k % OVERLAY_COLORS.len()];
        let pieces: Vec<Vec<(f64, f64)>> = runs(pts, linear)
            .iter()
            .flat_map(|r| clip_polyline(r, &bounds))
            .filter(|p| p.len() > 1)
            .collect();
        chart
            .draw_series(
                pieces
                    .iter()
                    .map(|p| PathElement::new(p.clone(), WHITE.stroke_width(6))),
            )
            .map_err(draw_err)?;
        let anno = chart
            .draw_series(
                pieces
                    .into_iter()
                    .map(|p| PathElement::new(p, color.stroke_width(3))),
            )
            .map_err(draw_err)?;
        if !label.is_empty() {
            any_label = true;
            anno.label(label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
        }
    }
    for (count, color, label) in [
        (n_missing, MISSING_COLOR, "unconverged"),
        (n_invalid, INVALID_COLOR, "invalid (<= 0 or NaN)"),
    ] {
        if count > 0 {
            any_label = true;
            chart
                .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
                .map_err(draw_err)?
                .label(label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 24, y + 6)], color.filled())
                });
        }
    }
    if any_label {
        draw_legend(&mut chart)?;
    }

    // Colour bar, vertically aligned with the heatmap's plotting area.
    let mut cbar = ChartBuilder::on(&bar)
        .margin_top(margin_top)
        .margin_bottom(10 + x_area)
        .margin_left(10)
        .margin_right(5)
        .right_y_label_area_size((bar_w as i32 - 50).max(20))
        .build_cartesian_2d(0.0..1.0, LogAxis::new(crange.clone()))
        .map_err(draw_err)?;
    cbar.configure_mesh()
        .disable_mesh()
        .y_desc(args.colorbar_label)
        .y_label_formatter(&|v: &f64| format_log_label(*v))
        .label_style(font(14.0))
        .axis_desc_style(font(16.0))
        .draw()
        .map_err(draw_err)?;
    let steps = 256;
    let span = crange.end - crange.start;
    cbar.draw_series((0..steps).map(|s| {
        let lo = crange.start + span * s as f64 / steps as f64;
        let hi = crange.start + span * (s + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, lo), (1.0, hi)],
            viridis(0.5 * (lo + hi), &crange).filled(),
        )
    }))
    .map_err(draw_err)?;
    cbar.draw_series(std::iter::once(Rectangle::new(
        [(0.0, crange.start), (1.0, crange.end)],
        BLACK.stroke_width(1),
    )))
    .map_err(draw_err)?;
    Ok(())
}

// ---------------------------------------------------------------------------
// Bristle shapes
// ---------------------------------------------------------------------------

fn draw_shapes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    shapes: &[(String, Vec<(f64, f64)>)],
    ground_mm: f64,
) -> Result<()> {
    let mut ex = Extent::default();
    let mut ey = Extent::default();
    for &(x, y) in shapes.iter().flat_map(|(_, p)| p.iter()) {
        if x.is_finite() && y.is_finite() {
            ex.add(x);
            ey.add(y);
        }
    }
    if ex.get().is_none() {
        return draw_no_data(root, title);
    }
    let ground = ground_mm.is_finite().then_some(ground_mm);
    if let Some(g) = ground {
        ey.add(g);
    }
    root.fill(&WHITE).map_err(draw_err)?;
    let area = root.titled(title, font(22.0)).map_err(draw_err)?;

    // Pad the data box, then widen one axis so both have the same scale.
    let (x0, x1) = ex.get().unwrap_or((0.0, 1.0));
    let (y0, y1) = ey.get().unwrap_or((0.0, 1.0));
    let pad = 0.06 * (x1 - x0).max(y1 - y0);
    let xr = padded_range(Some((x0 - pad, x1 + pad)), 0.0)?;
    let yr = padded_range(Some((y0 - pad, y1 + pad)), 0.0)?;

    let builder = |xr: Range<f64>, yr: Range<f64>| {
        ChartBuilder::on(&area)
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(xr, yr)
            .map_err(draw_err)
    };
    let (pw, ph) = builder(xr.clone(), yr.clone())?
        .plotting_area()
        .dim_in_pixel();
    let (pw, ph) = (f64::from(pw.max(1)), f64::from(ph.max(1)));
    let scale = ((xr.end - xr.start) / pw).max((yr.end - yr.start) / ph);
    let (cx, cy) = (0.5 * (xr.start + xr.end), 0.5 * (yr.start + yr.end));
    let xr = padded_range(Some((cx - 0.5 * scale * pw, cx + 0.5 * scale * pw)), 0.0)?;
    let yr = padded_range(Some((cy - 0.5 * scale * ph, cy + 0.5 * scale * ph)), 0.0)?;
    let bounds = Bounds::new(&xr, &yr);

    let mut chart = builder(xr.clone(), yr.clone())?;
    chart
        .configure_mesh()
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .label_style(font(14.0))
        .axis_desc_style(font(16.0))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.1))
        .draw()
        .map_err(draw_err)?;

    let mut any_label = false;
    if let Some(g) = ground.filter(|g| *g > yr.start && *g < yr.end) {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(xr.start, yr.start), (xr.end, g)],
                BROWN.mix(0.12).filled(),
            )))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(xr.start, g), (xr.end, g)],
                BROWN.stroke_width(2),
            )))
            .map_err(draw_err)?
            .label(format!("ground (y = {} mm)", format_value(g)))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BROWN.stroke_width(2)));
        any_label = true;
    }

    for (k, (label, pts)) in shapes.iter().enumerate() {
        let color = series_color(k);
        let series = Series {
            label: label.clone(),
            points: Vec::new(),
            color,
            dashed: false,
        };
        let pieces = runs(pts, linear);
        let joints: Vec<(f64, f64)> = pieces
            .iter()
            .flatten()
            .copied()
            .filter(|p| bounds.contains(*p))
            .collect();
        any_label |= draw_runs(&mut chart, &series, pieces, &bounds)?;
        chart
            .draw_series(
                joints
                    .into_iter()
                    .map(|p| Circle::new(p, 3, color.filled())),
            )
            .map_err(draw_err)?;
    }
    if any_label {
        draw_legend(&mut chart)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// Fresh, unique output directory for one test; removed again when the test
    /// finishes unless `FOXTAIL_KEEP_PLOTS` is set (to inspect the figures).
    struct OutDir(PathBuf);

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

    fn out_dir(name: &str) -> OutDir {
        let dir = std::env::temp_dir().join(format!("foxtail-plot-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create test output dir");
        OutDir(dir)
    }

    fn assert_nonempty(path: &Path) {
        let meta =
            std::fs::metadata(path).unwrap_or_else(|e| panic!("{} missing: {e}", path.display()));
        assert!(meta.len() > 0, "{} is empty", path.display());
    }

    fn series(label: &str, points: Vec<(f64, f64)>, color: RGBColor, dashed: bool) -> Series {
        Series {
            label: label.to_string(),
            points,
            color,
            dashed,
        }
    }

    #[test]
    fn line_plot_with_nan_and_empty() {
        let dir = out_dir("line");
        let pts: Vec<(f64, f64)> = (0..50)
            .map(|i| {
                let x = f64::from(i) * 0.1;
                (x, if i == 20 { f64::NAN } else { x.sin() })
            })
            .collect();
        let s = [
            series("sin", pts, BLUE, false),
            series("flat", vec![(0.0, 0.5), (5.0, 0.5)], RED, true),
            series("", vec![(f64::NAN, 1.0)], GREEN, false),
        ];
        let p = dir.join("line.svg");
        line_svg(&p, "Line plot", "x", "y", &s).expect("line plot");
        assert_nonempty(&p);

        let p = dir.join("empty.svg");
        line_svg(&p, "Empty", "x", "y", &[]).expect("empty line plot");
        assert_nonempty(&p);
        let text = std::fs::read_to_string(&p).expect("read svg");
        assert!(text.contains("no data"));

        let p = dir.join("constant.svg");
        line_svg(
            &p,
            "Single point",
            "x",
            "y",
            &[series("one", vec![(2.0, 3.0)], BLUE, false)],
        )
        .expect("single point plot");
        assert_nonempty(&p);
    }

    #[test]
    fn two_panel_figure() {
        let dir = out_dir("two-panel");
        let top = [
            series(
                "N1",
                (0..100)
                    .map(|i| (f64::from(i), f64::from(i).sqrt()))
                    .collect(),
                BLUE,
                false,
            ),
            series("N2", vec![(0.0, 2.0), (99.0, 2.0)], RED, true),
        ];
        let bottom = [series(
            "ratio",
            (0..100)
                .map(|i| {
                    (
                        f64::from(i),
                        if i % 17 == 0 { 0.0 } else { 1.05f64.powi(i) },
                    )
                })
                .collect(),
            BLACK,
            false,
        )];
        let markers = vec![(30.0, "slip".to_string()), (70.0, "lift-off".to_string())];
        let p = dir.join("two.svg");
        two_panel_svg(
            &p, "Forces", "t (s)", "N (mN)", &top, "ratio", &bottom, &markers,
        )
        .expect("two panel");
        assert_nonempty(&p);

        // Empty bottom panel, all-equal top panel.
        let p = dir.join("two-partial.svg");
        let flat = [series("c", vec![(0.0, 1.0), (1.0, 1.0)], BLUE, false)];
        let neg = [series("neg", vec![(0.0, -1.0), (1.0, 0.0)], RED, false)];
        two_panel_svg(&p, "Partial", "x", "a", &flat, "b", &neg, &[]).expect("partial");
        assert_nonempty(&p);

        let p = dir.join("two-empty.svg");
        two_panel_svg(&p, "Empty", "x", "a", &[], "b", &[], &markers).expect("empty");
        assert_nonempty(&p);
    }

    fn grid(nx: usize, ny: usize) -> (Vec<f64>, Vec<f64>) {
        let xs = (0..nx).map(|i| 0.5 + i as f64).collect();
        let ys = (0..ny).map(|j| 10.0 + 2.0 * j as f64).collect();
        (xs, ys)
    }

    #[test]
    fn heatmap_png_and_svg() {
        let dir = out_dir("heatmap");
        let (xs, ys) = grid(40, 30);
        let values: Vec<Option<f64>> = (0..30)
            .flat_map(|j| {
                (0..40).map(move |i| {
                    if (i + j) % 23 == 0 {
                        None
                    } else {
                        Some(10f64.powf(3.0 * f64::from(i) / 40.0 + f64::from(j) / 30.0))
                    }
                })
            })
            .collect();
        let boundary: Vec<(f64, f64)> = (0..=50)
            .map(|k| (f64::from(k) * 0.9 - 2.0, 12.0 + 0.03 * f64::from(k * k)))
            .collect();
        let overlays = vec![("analytic boundary".to_string(), boundary)];
        let png = dir.join("heat.png");
        let svg = dir.join("heat.svg");
        heatmap(
            &png,
            &svg,
            "Force ratio",
            "stiffness (N/m)",
            "angle (deg)",
            &xs,
            &ys,
            &values,
            "ratio",
            &overlays,
        )
        .expect("heatmap");
        assert_nonempty(&png);
        assert_nonempty(&svg);
        let text = std::fs::read_to_string(&svg).expect("read svg");
        assert!(text.contains("unconverged points"));
    }

    #[test]
    fn heatmap_constant_and_degenerate() {
        let dir = out_dir("heatmap-constant");
        let (xs, ys) = grid(5, 4);
        let values = vec![Some(3.0); 20];
        let (png, svg) = (dir.join("const.png"), dir.join("const.svg"));
        heatmap(
            &png,
            &svg,
            "Constant",
            "x",
            "y",
            &xs,
            &ys,
            &values,
            "v",
            &[],
        )
        .expect("constant");
        assert_nonempty(&png);
        assert_nonempty(&svg);

        // Single cell, mixed invalid values.
        let (png, svg) = (dir.join("one.png"), dir.join("one.svg"));
        heatmap(
            &png,
            &svg,
            "One",
            "x",
            "y",
            &[0.0],
            &[1.0],
            &[Some(-1.0)],
            "v",
            &[],
        )
        .expect("single cell");
        assert_nonempty(&png);

        // All unconverged.
        let (png, svg) = (dir.join("none.png"), dir.join("none.svg"));
        heatmap(
            &png,
            &svg,
            "None",
            "x",
            "y",
            &xs,
            &ys,
            &[None; 20],
            "v",
            &[],
        )
        .expect("all none");
        assert_nonempty(&svg);

        // Empty grid.
        let (png, svg) = (dir.join("empty.png"), dir.join("empty.svg"));
        heatmap(&png, &svg, "Empty", "x", "y", &[], &[], &[], "v", &[]).expect("empty");
        assert_nonempty(&png);
        assert_nonempty(&svg);

        // Mismatched sizes are an error, not a panic.
        let (png, svg) = (dir.join("bad.png"), dir.join("bad.svg"));
        assert!(heatmap(
            &png,
            &svg,
            "Bad",
            "x",
            "y",
            &xs,
            &ys,
            &[Some(1.0)],
            "v",
            &[]
        )
        .is_err());
    }

    #[test]
    fn shapes_figure() {
        let dir = out_dir("shapes");
        let shapes: Vec<(String, Vec<(f64, f64)>)> = (0..4)
            .map(|k| {
                let bend = 0.02 * f64::from(k);
                let pts = (0..=10)
                    .map(|i| {
                        let s = f64::from(i) * 2.0;
                        (s * (bend * s).sin() * 0.5, 20.0 - s * (bend * s).cos())
                    })
                    .collect();
                (format!("load {k}"), pts)
            })
            .collect();
        let p = dir.join("shapes.svg");
        shapes_svg(&p, "Bristle shapes", &shapes, 0.5).expect("shapes");
        assert_nonempty(&p);

        let p = dir.join("shapes-empty.svg");
        shapes_svg(&p, "No shapes", &[], 0.0).expect("empty shapes");
        assert_nonempty(&p);

        let p = dir.join("shapes-point.svg");
        shapes_svg(
            &p,
            "Point",
            &[("p".to_string(), vec![(1.0, 1.0)])],
            f64::NAN,
        )
        .expect("single point shape");
        assert_nonempty(&p);
    }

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
