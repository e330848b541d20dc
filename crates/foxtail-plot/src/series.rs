//! Line plots with linear axes: one panel ([`line_svg`]), stacked panels sharing
//! the x axis ([`stacked_svg`]) and two panels, linear over log10 ([`two_panel_svg`]).

use std::path::Path;

use crate::{PlotError, Result};
use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    draw_centered_note, draw_err, draw_legend, draw_legend_at, draw_no_data, draw_runs, font,
    format_log_label, format_value, linear, padded_log_range, padded_range, render_by_extension,
    runs, series_extent, text_width, to_log, Bounds, Extent, Figure, LogAxis, Series, MARKER_COLOR,
};

/// Size of the single-panel line-plot figure, in pixels.
const LINE_SIZE: (u32, u32) = (1000, 650);
/// Size of the two-panel figure, in pixels.
const TWO_PANEL_SIZE: (u32, u32) = (1000, 800);
/// Height of one panel of the stacked figure, in pixels.
const STACKED_PANEL_HEIGHT: u32 = 330;

/// Two stacked panels sharing the x axis: the top panel linear y (e.g. normal
/// forces), the bottom panel log10 y (e.g. force ratio). Vertical markers (x
/// values with a text label) are drawn across both panels as thin grey dashed
/// lines. Points with non-positive y are skipped on the log panel.
///
/// The extension of `path` picks the backend: PNG for `.png`, SVG otherwise.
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
    let figure = TwoPanel {
        title,
        x_label,
        top_y_label,
        top,
        bottom_y_label,
        bottom,
        markers,
    };
    render_by_extension(path, TWO_PANEL_SIZE, &figure)
}

/// Simple single-panel line plot (linear axes).
///
/// The extension of `path` picks the backend: PNG for `.png`, SVG otherwise.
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
    line_plot(path, title, x_label, y_label, series, false)
}

/// [`line_svg`] over an index (bristle 1, 2, ...): the x axis has one tick per
/// integer, labelled as an integer, and no ticks between them.
pub fn indexed_line_svg(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    line_plot(path, title, x_label, y_label, series, true)
}

/// [`line_svg`] and [`indexed_line_svg`]: one panel of `series`, with integer x ticks
/// when `integer_x`.
fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    integer_x: bool,
) -> Result<()> {
    let figure = LinePlot {
        title,
        x_label,
        y_label,
        series,
        integer_x,
    };
    render_by_extension(path, LINE_SIZE, &figure)
}

/// Size of the parity figure, in pixels (a near-square plot area, so y = x runs close
/// to the diagonal).
const PARITY_SIZE: (u32, u32) = (760, 720);

/// A parity plot: `points` `(x, y)` (e.g. a cheap estimate against the reference)
/// as dots labelled `label` in the legend, over the dashed line y = x. Both axes
/// share one range, padded by 5 % of the data's span on each side so no dot sits on
/// the frame, and the diagonal runs across the whole plot under the dots. The legend
/// stands at the lower right, which a parity plot leaves empty (its points lie along
/// the diagonal).
///
/// The extension of `path` picks the backend: PNG for `.png`, SVG otherwise.
/// Non-finite points are left out; a plot without finite points carries a "no data"
/// caption.
pub fn parity_svg(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64)],
    label: &str,
) -> Result<()> {
    let figure = Parity {
        title,
        x_label,
        y_label,
        points,
        label,
    };
    render_by_extension(path, PARITY_SIZE, &figure)
}

/// Arguments of [`parity_svg`].
struct Parity<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    points: &'a [(f64, f64)],
    label: &'a str,
}

impl Figure for Parity<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let finite: Vec<(f64, f64)> = self
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let mut ext = Extent::default();
        for &(x, y) in &finite {
            ext.add(x);
            ext.add(y);
        }
        if ext.get().is_none() {
            return draw_no_data(root, self.title);
        }
        root.fill(&WHITE).map_err(draw_err)?;
        let r = padded_range(ext.get(), 0.05)?;
        let (lo, hi) = (r.start, r.end);
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, font(20.0))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(r.clone(), r.clone())
            .map_err(draw_err)?;
        let mut mesh = chart.configure_mesh();
        house_mesh(&mut mesh, self.x_label, self.y_label, false);
        mesh.draw().map_err(draw_err)?;
        let diagonal = Series {
            label: "y = x".into(),
            points: vec![(lo, lo), (hi, hi)],
            color: MARKER_COLOR,
            dashed: true,
        };
        draw_runs(
            &mut chart,
            &diagonal,
            vec![diagonal.points.clone()],
            &Bounds::new(&r, &r),
        )?;
        let dot = super::series_color(0).filled();
        chart
            .draw_series(finite.iter().map(|&p| Circle::new(p, 4, dot)))
            .map_err(draw_err)?
            .label(self.label)
            .legend(move |(x, y)| Circle::new((x + 12, y), 4, dot));
        draw_legend_at(&mut chart, SeriesLabelPosition::LowerRight)
    }
}

/// Stacked line-plot panels sharing the x axis (one per `(title, y label, series)`):
/// the layout of the paper's multi-graph result figures (e.g. figure 27).
///
/// Each panel's legend stands in a column to the right of the plots, beside its
/// panel, so it never covers data; the column is as wide as the longest label,
/// and every panel keeps the same plot width so the x axes line up.
///
/// The extension of `path` picks the backend: PNG for `.png`, SVG otherwise.
pub fn stacked_svg(
    path: &Path,
    x_label: &str,
    panels: &[(String, String, Vec<Series>)],
) -> Result<()> {
    let n = panels.len().max(1);
    let height = u32::try_from(n)
        .ok()
        .and_then(|n| n.checked_mul(STACKED_PANEL_HEIGHT))
        .ok_or_else(|| PlotError::Data(format!("{n} stacked panels are too many to draw")))?;
    let widest = panels
        .iter()
        .flat_map(|(_, _, series)| legend_entries(series))
        .map(|s| text_width(&s.label, LEGEND_FONT))
        .fold(0.0, f64::max);
    let legend_w = if widest > 0.0 {
        (widest + f64::from(LEGEND_SAMPLE_W + 4 * LEGEND_PAD)).min(LEGEND_MAX_W) as u32
    } else {
        0
    };
    render_by_extension(
        path,
        (LINE_SIZE.0 + legend_w, height),
        &Stacked {
            x_label,
            panels,
            legend_w,
        },
    )
}

/// Font size of the legend labels in the column beside stacked panels.
const LEGEND_FONT: f64 = 14.0;
/// Length of the line sample before each legend label, in pixels.
const LEGEND_SAMPLE_W: u32 = 24;
/// Padding around and between legend samples and labels, in pixels.
const LEGEND_PAD: u32 = 8;
/// Widest legend column; longer labels are cut by the figure's edge.
const LEGEND_MAX_W: f64 = 360.0;
/// Top of the first legend row in a panel, level with the top of the plot area
/// (the panel caption and the chart margin above it), in pixels.
const LEGEND_TOP: i32 = 52;
/// Height of one legend row, in pixels (less when a panel has many series).
const LEGEND_ROW_H: i32 = 20;

/// The series a legend lists: labelled and with at least one finite point.
fn legend_entries(series: &[Series]) -> impl Iterator<Item = &Series> {
    series.iter().filter(|s| {
        !s.label.is_empty() && s.points.iter().any(|(x, y)| x.is_finite() && y.is_finite())
    })
}

/// The legend of `series` as a column of rows (line sample, label) in `area`,
/// from the top of the plot area down; rows shrink to fit a long list.
fn draw_side_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    series: &[Series],
) -> Result<()> {
    let entries: Vec<&Series> = legend_entries(series).collect();
    if entries.is_empty() {
        return Ok(());
    }
    let (_, h) = area.dim_in_pixel();
    let room = i32::try_from(h).unwrap_or(i32::MAX) - LEGEND_TOP - 50;
    let n = i32::try_from(entries.len()).unwrap_or(i32::MAX);
    let row = (room / n.max(1)).clamp(12, LEGEND_ROW_H);
    let pad = LEGEND_PAD as i32;
    let sample = LEGEND_SAMPLE_W as i32;
    for (k, s) in entries.iter().enumerate() {
        let y = LEGEND_TOP + row / 2 + row * k as i32;
        let style = s.color.stroke_width(2);
        let line = vec![(pad, y), (pad + sample, y)];
        if s.dashed {
            area.draw(&DashedPathElement::new(line, 6, 4, style))
                .map_err(draw_err)?;
        } else {
            area.draw(&PathElement::new(line, style))
                .map_err(draw_err)?;
        }
        let text =
            font(if row < 16 { 12.0 } else { LEGEND_FONT }).pos(Pos::new(HPos::Left, VPos::Center));
        area.draw(&Text::new(s.label.clone(), (2 * pad + sample, y), text))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Arguments of [`line_svg`] and [`indexed_line_svg`].
struct LinePlot<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: &'a [Series],
    /// x is an index (1, 2, ...): integer ticks only.
    integer_x: bool,
}

/// The label of an index tick: the integer, or nothing between integers.
fn integer_label(v: f64) -> String {
    let k = v.round();
    if (v - k).abs() < 1e-6 {
        format!("{k:.0}")
    } else {
        String::new()
    }
}

impl Figure for LinePlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        draw_line_plot(
            root,
            self.title,
            self.x_label,
            self.y_label,
            self.series,
            true,
            self.integer_x,
        )
    }
}

/// Arguments of [`stacked_svg`].
struct Stacked<'a> {
    x_label: &'a str,
    panels: &'a [(String, String, Vec<Series>)],
    /// Width of the legend column, pixels (0: no legends).
    legend_w: u32,
}

impl Figure for Stacked<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let n = self.panels.len().max(1);
        root.fill(&WHITE).map_err(draw_err)?;
        for (area, (title, y_label, series)) in root.split_evenly((n, 1)).iter().zip(self.panels) {
            let (w, _) = area.dim_in_pixel();
            let (plot, legend) = area.split_horizontally(w.saturating_sub(self.legend_w));
            draw_line_plot(&plot, title, self.x_label, y_label, series, false, false)?;
            draw_side_legend(&legend, series)?;
        }
        Ok(())
    }
}

/// Arguments of [`two_panel_svg`].
struct TwoPanel<'a> {
    title: &'a str,
    x_label: &'a str,
    top_y_label: &'a str,
    top: &'a [Series],
    bottom_y_label: &'a str,
    bottom: &'a [Series],
    markers: &'a [(f64, String)],
}

impl Figure for TwoPanel<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        draw_two_panel(
            root,
            self.title,
            self.x_label,
            self.top_y_label,
            self.top,
            self.bottom_y_label,
            self.bottom,
            self.markers,
        )
    }
}

/// The mesh every line panel draws (foxtail's axes: 14 px tick labels, 16 px axis
/// descriptions, faint grid lines; `light_grid` keeps the minor lines, else only
/// the major ones), shared by the line plots here and [`crate::curves`]. Tick-label
/// formatters are the caller's: set them on the returned style before `draw`.
pub(crate) fn house_mesh<'m, 'a, 'b, X, Y, DB>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
    x_desc: &str,
    y_desc: &str,
    light_grid: bool,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB>
where
    X: Ranged,
    Y: Ranged,
    DB: DrawingBackend,
{
    if !x_desc.is_empty() {
        mesh.x_desc(x_desc);
    }
    mesh.y_desc(y_desc)
        .label_style(font(14.0))
        .axis_desc_style(font(16.0))
        .light_line_style(if light_grid {
            BLACK.mix(0.05)
        } else {
            WHITE.mix(0.0)
        })
        .bold_line_style(BLACK.mix(0.12))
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
    legend: bool,
    integer_x: bool,
) -> Result<()> {
    let (ex, ey) = series_extent(series, linear);
    if ex.get().is_none() {
        return draw_no_data(root, title);
    }
    root.fill(&WHITE).map_err(draw_err)?;
    let xr = padded_range(ex.get(), 0.0)?;
    let (xr_start, xr_end) = (xr.start, xr.end);
    let mut yr = padded_range(ey.get(), 0.05)?;
    if integer_x {
        // room above the data for the legend, which would otherwise cover the
        // highest line (the stress figure's yield)
        yr.end += 0.25 * (yr.end - yr.start);
    }
    let bounds = Bounds::new(&xr, &yr);
    let mut chart = ChartBuilder::on(root)
        .caption(title, font(22.0))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(xr, yr)
        .map_err(draw_err)?;
    let mut mesh = chart.configure_mesh();
    house_mesh(&mut mesh, x_label, y_label, false);
    let y_fmt = |v: &f64| format_value(*v);
    if integer_x {
        // one tick per index, labelled as an integer (bristle 1, 2, ...)
        let n = (xr_end - xr_start).round().clamp(1.0, 40.0) as usize;
        mesh.x_labels(n + 1)
            .x_label_formatter(&|v: &f64| integer_label(*v))
            .y_label_formatter(&y_fmt);
    }
    mesh.draw().map_err(draw_err)?;
    let mut any_label = false;
    for s in series {
        any_label |= draw_runs(&mut chart, s, runs(&s.points, linear), &bounds)?;
        if integer_x && !s.dashed {
            // a dot per index: the values are per item, the line only guides the eye
            let dots = s
                .points
                .iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite());
            chart
                .draw_series(dots.map(|&p| Circle::new(p, 3, s.color.filled())))
                .map_err(draw_err)?;
        }
    }
    if any_label && legend {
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
    house_mesh(&mut top_chart.configure_mesh(), "", top_y_label, false)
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
    house_mesh(
        &mut bot_chart.configure_mesh(),
        x_label,
        bottom_y_label,
        true,
    )
    .y_label_formatter(&|v: &f64| format_log_label(*v))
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
    draw_panel_data(&mut top_chart, top, linear, &top_bounds, ty.get().is_some())?;
    let bot_bounds = Bounds::new(&xr, &bot_yr);
    draw_panel_data(
        &mut bot_chart,
        bottom,
        to_log,
        &bot_bounds,
        by.get().is_some(),
    )
}

/// One panel's series through `map` (clipped to `bounds`), a "no data" note when
/// the panel has none, and its legend when a series is labelled.
fn draw_panel_data<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    series: &[Series],
    map: impl Fn((f64, f64)) -> Option<(f64, f64)> + Copy,
    bounds: &Bounds,
    has_data: bool,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let mut labelled = false;
    for s in series {
        labelled |= draw_runs(chart, s, runs(&s.points, map), bounds)?;
    }
    if !has_data {
        draw_centered_note(&chart.plotting_area().strip_coord_spec(), "no data")?;
    }
    if labelled {
        draw_legend(chart)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::super::test_support::{assert_nonempty, out_dir, series, svg_texts};
    use super::*;

    /// Over bristles 1 to 16 the x axis labels every integer once and nothing
    /// between them (stress.svg once ticked 0.5, 1.5, ...).
    #[test]
    fn an_indexed_plot_ticks_whole_numbers_only() {
        let dir = out_dir("indexed");
        let s = [series(
            "peak",
            (1..=16)
                .map(|b| (f64::from(b), 100.0 + f64::from(b)))
                .collect(),
            BLUE,
            false,
        )];
        let p = dir.join("indexed.svg");
        indexed_line_svg(&p, "t", "bristle", "MPa", &s).expect("indexed plot");
        let texts = svg_texts(&p);
        for b in 1..=16 {
            let n = texts.iter().filter(|t| **t == b.to_string()).count();
            assert_eq!(n, 1, "bristle {b}: {texts:?}");
        }
        assert!(
            !texts.iter().any(|t| t.contains('.')),
            "no fractional tick: {texts:?}"
        );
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

    /// The x of every SVG `<text>` element whose content is `label`.
    fn text_xs(svg: &str, label: &str) -> Vec<f64> {
        svg.split("<text")
            .skip(1)
            .filter_map(|el| {
                let (tag, rest) = el.split_once('>')?;
                let content = rest.split("</text>").next()?.trim();
                let x = tag.split("x=\"").nth(1)?.split('"').next()?;
                (content == label).then(|| x.parse().ok()).flatten()
            })
            .collect()
    }

    #[test]
    fn stacked_legends_stand_beside_the_plots() {
        let dir = out_dir("stacked-legend");
        let p = dir.join("stacked.svg");
        let rows: Vec<Series> = (1..=16)
            .map(|b| {
                series(
                    if b == 1 { "a long legend label" } else { "" },
                    vec![(0.0, f64::from(b)), (10.0, f64::from(b))],
                    BLUE,
                    false,
                )
            })
            .collect();
        let panels = vec![
            ("rows".to_string(), "bristle".to_string(), rows),
            (
                "two".to_string(),
                "y".to_string(),
                vec![series(
                    "second panel",
                    vec![(0.0, 0.0), (10.0, 1.0)],
                    RED,
                    true,
                )],
            ),
        ];
        stacked_svg(&p, "t (s)", &panels).expect("stacked");
        let svg = std::fs::read_to_string(&p).expect("read svg");
        // the plots keep the figure's usual width; the legend text starts right of it
        // (once each: no legend box is drawn over the plots as well)
        for label in ["a long legend label", "second panel"] {
            let xs = text_xs(&svg, label);
            assert_eq!(xs.len(), 1, "{label}: {xs:?}");
            assert!(
                xs[0] >= f64::from(LINE_SIZE.0),
                "{label} at x = {xs:?}, inside the plots"
            );
        }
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
}
