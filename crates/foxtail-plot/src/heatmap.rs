//! Heatmaps of a scalar on a regular grid with a log10 colour scale ([`heatmap()`]).

use std::ops::Range;
use std::path::Path;

use crate::{bail, PlotError, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    clip_polyline, draw_err, draw_legend, draw_no_data, font, format_log_label, linear,
    padded_log_range, render, runs, Bounds, Extent, Figure, Format, LogAxis,
};

/// Size of the heatmap figures (PNG and SVG), in pixels.
const HEATMAP_SIZE: (u32, u32) = (900, 700);

/// Colour of heatmap cells without a value (unconverged points).
const MISSING_COLOR: RGBColor = RGBColor(210, 210, 210);
/// Colour of heatmap cells whose value cannot be shown on a log scale.
const INVALID_COLOR: RGBColor = RGBColor(150, 150, 150);
/// Line colours for heatmap overlays (the first one is red).
const OVERLAY_COLORS: [RGBColor; 4] = [
    RGBColor(230, 0, 0),
    RGBColor(255, 140, 0),
    RGBColor(255, 0, 255),
    RGBColor(0, 200, 255),
];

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
    let grid = HeatGrid::new(xs, ys, values)?;
    let args = HeatmapArgs {
        title,
        x_label,
        y_label,
        colorbar_label,
        overlays,
    };
    let figure = HeatmapFigure {
        args,
        grid: grid.as_ref(),
    };
    render(png_path, Format::Png, HEATMAP_SIZE, &figure)?;
    render(svg_path, Format::Svg, HEATMAP_SIZE, &figure)
}

/// A heatmap ready to draw.
struct HeatmapFigure<'a> {
    args: HeatmapArgs<'a>,
    grid: Option<&'a HeatGrid<'a>>,
}

impl Figure for HeatmapFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        draw_heatmap(root, &self.args, self.grid)
    }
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
        let expected = xs.len().checked_mul(ys.len()).ok_or_else(|| {
            PlotError::Data(format!(
                "heatmap grid {}x{} is too large",
                xs.len(),
                ys.len()
            ))
        })?;
        if values.len() != expected {
            bail!(
                "heatmap has {} values but the grid is {}x{} = {expected}",
                values.len(),
                xs.len(),
                ys.len()
            );
        }
        Ok(Some(Self {
            x_edges: cell_edges(xs).map_err(|e| e.context("heatmap x coordinates"))?,
            y_edges: cell_edges(ys).map_err(|e| e.context("heatmap y coordinates"))?,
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
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::super::test_support::{assert_nonempty, out_dir};
    use super::*;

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
}
