//! A strip of robot frames side by side, one panel per instant ([`robot_strip`]):
//! the layout of the paper's phase illustrations (figures 15, 22, 24, 26, 28, 32
//! and 35). Every panel shows the same window at equal x and y scale, so the
//! panels can be compared by eye like the photographs they stand for.

use std::ops::Range;
use std::path::Path;

use crate::{bail, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::animation::Frame;
use super::{
    draw_centered_note, draw_err, draw_no_data, font, format_value, linear, padded_range,
    render_by_extension, runs, text_width, Extent, Figure,
};

/// At most this many panels in a row; more frames wrap into further rows.
const MAX_COLS: usize = 4;
/// Size of the figure when there is nothing to draw, in pixels.
const EMPTY_SIZE: (u32, u32) = (900, 500);
/// Width of a panel's plotting area for a window of ordinary aspect, in pixels.
const PLOT_W: f64 = 420.0;
/// Least and greatest height of a panel's plotting area, in pixels.
const PLOT_H: (f64, f64) = (150.0, 480.0);
/// Greatest width of the whole figure that a wide window may widen it to, in pixels.
const MAX_FIGURE_W: f64 = 2000.0;
/// Margin around each panel, in pixels.
const MARGIN: u32 = 12;
/// Height of the x tick label area and width of the y one, in pixels.
const LABEL_AREAS: (u32, u32) = (42, 52);
/// Height reserved for the figure title, in pixels.
const TITLE_H: u32 = 44;
/// Font size of the title (shrunk, down to the smallest caption size, to fit).
const TITLE_FONT: f64 = 22.0;
/// Largest and smallest font size of the panel captions (one size for all; a
/// caption too long at the smallest is shortened with "...").
const CAPTION_FONT: (f64, f64) = (16.0, 12.0);
/// Font size of the tick labels (the axis descriptions are one point larger).
const TICK_FONT: f64 = 12.0;

/// Colour of the walls (drawn thick), and of the shading beyond them (lightly).
const WALL_COLOR: RGBColor = RGBColor(110, 110, 110);
/// Fill of the body segments.
const BODY_FILL: RGBColor = RGBColor(218, 218, 218);
/// Outline of the body segments.
const BODY_EDGE: RGBColor = RGBColor(60, 60, 60);
/// Bristles on the lower side, blue as in the animation.
const LOWER_COLOR: RGBColor = RGBColor(31, 119, 180);
/// Bristles on the upper side, red as in the animation.
const UPPER_COLOR: RGBColor = RGBColor(192, 57, 43);

/// A strip of robot frames, one panel per `(caption, frame)` (e.g. "t = 0.50 s,
/// phase 1: pressed"), in one row, or in rows of at most four when there are more
/// than four frames.
///
/// Every panel shows the same window, the union of all frames' bodies, bristles
/// and walls, padded, at equal x and y scale (mm). Walls are thick grey lines
/// with the region beyond them lightly shaded; body segments are filled light
/// grey with a dark outline; bristles on the lower side are blue and those on
/// the upper side red (`upper_side[k]` for bristle k; missing entries count as
/// lower), with their joints as small dots.
///
/// The extension of `path` picks the backend: PNG for `.png`, SVG otherwise.
///
/// Non-finite points are skipped (a bristle's polyline is broken at them). With
/// no frames, or no finite point in any of them, the figure carries a "no data"
/// caption.
pub fn robot_strip(
    path: &Path,
    title: &str,
    frames: &[(String, Frame)],
    upper_side: &[bool],
) -> Result<()> {
    let Some((xr, yr)) = window(frames) else {
        return render_by_extension(path, EMPTY_SIZE, &NoData { title });
    };
    let layout = Layout::new(title, frames, &xr, &yr)?;
    let figure = Strip {
        title,
        frames,
        upper_side,
        xr,
        yr,
        layout,
    };
    render_by_extension(path, figure.layout.size, &figure)
}

/// The padded union bounding box of all finite points and walls, mm; `None`
/// when no frame has a finite body or bristle point.
fn window(frames: &[(String, Frame)]) -> Option<(Range<f64>, Range<f64>)> {
    let mut ex = Extent::default();
    let mut ey = Extent::default();
    for (_, f) in frames {
        for &(x, y) in f.segments.iter().chain(&f.bristles).flatten() {
            if x.is_finite() && y.is_finite() {
                ex.add(x);
                ey.add(y);
            }
        }
    }
    let (x0, x1) = ex.get()?;
    for (_, f) in frames {
        ey.add(f.lower_mm);
        if let Some(u) = f.upper_mm {
            ey.add(u);
        }
    }
    let (y0, y1) = ey.get()?;
    let pad = 0.05 * (x1 - x0).max(y1 - y0);
    let xr = padded_range(Some((x0 - pad, x1 + pad)), 0.0).ok()?;
    let yr = padded_range(Some((y0 - pad, y1 + pad)), 0.0).ok()?;
    Some((xr, yr))
}

/// Pixel layout of the strip, chosen before the backend is created.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Layout {
    rows: usize,
    cols: usize,
    /// Whole figure, pixels.
    size: (u32, u32),
    /// Font sizes of the title and of the panel captions.
    title_font: f64,
    caption_font: f64,
}

impl Layout {
    fn new(
        title: &str,
        frames: &[(String, Frame)],
        xr: &Range<f64>,
        yr: &Range<f64>,
    ) -> Result<Self> {
        let n = frames.len().max(1);
        let cols = n.min(MAX_COLS);
        let rows = n.div_ceil(MAX_COLS);

        // Plotting area of one panel: about the window's aspect, within limits
        // (a wide window widens the panel; the window is then fitted exactly).
        let aspect = (xr.end - xr.start) / (yr.end - yr.start);
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let extra_w = f64::from(LABEL_AREAS.1 + 2 * MARGIN);
        let max_w = (MAX_FIGURE_W / cols as f64 - extra_w).max(PLOT_W);
        let (mut pw, mut ph) = (PLOT_W, PLOT_W / aspect);
        if ph < PLOT_H.0 {
            ph = PLOT_H.0;
            pw = (ph * aspect).clamp(PLOT_W, max_w);
        } else if ph > PLOT_H.1 {
            ph = PLOT_H.1;
            pw = (ph * aspect).max(0.5 * PLOT_W);
        }
        let panel_w = pw + extra_w;

        // The largest caption font (down to a floor) at which every caption fits.
        let widest = |size: f64| {
            frames
                .iter()
                .map(|(label, _)| text_width(label, size))
                .fold(0.0, f64::max)
        };
        let mut caption_font = CAPTION_FONT.0;
        while caption_font > CAPTION_FONT.1 && widest(caption_font) > panel_w - 8.0 {
            caption_font -= 1.0;
        }
        let panel_h = ph + f64::from(LABEL_AREAS.0 + 2 * MARGIN) + 1.6 * caption_font + 8.0;

        let width = panel_w * cols as f64;
        let mut title_font = TITLE_FONT;
        while title_font > CAPTION_FONT.1 && text_width(title, title_font) > width - 16.0 {
            title_font -= 1.0;
        }
        let height = f64::from(TITLE_H) + panel_h * rows as f64;
        let to_px = |v: f64| -> Result<u32> {
            if (1.0..=30_000.0).contains(&v) {
                Ok(v.round() as u32)
            } else {
                bail!(
                    "a strip of {} robot frames is too large to draw",
                    frames.len()
                )
            }
        };
        Ok(Self {
            rows,
            cols,
            size: (to_px(width)?, to_px(height)?),
            title_font,
            caption_font,
        })
    }
}

/// `text`, shortened with "..." if needed to fit `max_w` pixels at font `size`,
/// so that a long caption cannot run into the next panel's.
fn fit(text: &str, size: f64, max_w: f64) -> String {
    if text_width(text, size) <= max_w {
        return text.to_string();
    }
    let mut chars: Vec<char> = text.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let short = format!("{}...", chars.iter().collect::<String>().trim_end());
        if text_width(&short, size) <= max_w {
            return short;
        }
    }
    String::new()
}

/// The "no data" figure.
struct NoData<'a> {
    title: &'a str,
}

impl Figure for NoData<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        draw_no_data(root, self.title)
    }
}

/// Arguments of [`robot_strip`] with the window and layout worked out.
struct Strip<'a> {
    title: &'a str,
    frames: &'a [(String, Frame)],
    upper_side: &'a [bool],
    xr: Range<f64>,
    yr: Range<f64>,
    layout: Layout,
}

impl Strip<'_> {
    /// A panel's chart over the window `(xr, yr)`.
    fn chart<'b, DB: DrawingBackend>(
        &self,
        area: &'b DrawingArea<DB, Shift>,
        label: &str,
        xr: Range<f64>,
        yr: Range<f64>,
    ) -> Result<ChartContext<'b, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>> {
        ChartBuilder::on(area)
            .caption(label, font(self.layout.caption_font))
            .margin(MARGIN)
            .x_label_area_size(LABEL_AREAS.0)
            .y_label_area_size(LABEL_AREAS.1)
            .build_cartesian_2d(xr, yr)
            .map_err(draw_err)
    }
}

impl Figure for Strip<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(draw_err)?;
        let (title_area, grid) = root.split_vertically(TITLE_H);
        if !self.title.is_empty() {
            let (w, h) = title_area.dim_in_pixel();
            let style = font(self.layout.title_font).pos(Pos::new(HPos::Center, VPos::Center));
            title_area
                .draw(&Text::new(
                    fit(self.title, self.layout.title_font, f64::from(w) - 16.0),
                    ((w / 2) as i32, (h / 2) as i32),
                    style,
                ))
                .map_err(draw_err)?;
        }
        let panels = grid.split_evenly((self.layout.rows, self.layout.cols));

        // One window for all panels, widened on one axis to the first panel's
        // pixel aspect so that x and y share a scale.
        let Some(first) = panels.first() else {
            return Ok(());
        };
        let probe = self.chart(first, "", self.xr.clone(), self.yr.clone())?;
        let (pw, ph) = probe.plotting_area().dim_in_pixel();
        let (pw, ph) = (f64::from(pw.max(1)), f64::from(ph.max(1)));
        let (xr, yr) = (&self.xr, &self.yr);
        let scale = ((xr.end - xr.start) / pw).max((yr.end - yr.start) / ph);
        let (cx, cy) = (0.5 * (xr.start + xr.end), 0.5 * (yr.start + yr.end));
        let xr = padded_range(Some((cx - 0.5 * scale * pw, cx + 0.5 * scale * pw)), 0.0)?;
        let yr = padded_range(Some((cy - 0.5 * scale * ph, cy + 0.5 * scale * ph)), 0.0)?;

        for (area, (label, frame)) in panels.iter().zip(self.frames) {
            let max_w = f64::from(area.dim_in_pixel().0) - 8.0;
            let label = fit(label, self.layout.caption_font, max_w);
            let mut chart = self.chart(area, &label, xr.clone(), yr.clone())?;
            draw_frame(&mut chart, frame, self.upper_side, &xr, &yr)?;
        }
        Ok(())
    }
}

/// Draws one frame: mesh, walls and their shading, body segments, bristles.
fn draw_frame<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    frame: &Frame,
    upper_side: &[bool],
    xr: &Range<f64>,
    yr: &Range<f64>,
) -> Result<()> {
    chart
        .configure_mesh()
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .x_labels(6)
        .y_labels(5)
        .x_label_formatter(&|v: &f64| format_value(*v))
        .y_label_formatter(&|v: &f64| format_value(*v))
        .label_style(font(TICK_FONT))
        .axis_desc_style(font(TICK_FONT + 1.0))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.08))
        .draw()
        .map_err(draw_err)?;

    // Walls, with the region beyond each (below the lower, above the upper) shaded.
    let inside = |v: f64| v.is_finite() && v > yr.start && v < yr.end;
    let walls = [(Some(frame.lower_mm), yr.start), (frame.upper_mm, yr.end)];
    for (wall, beyond) in walls {
        let Some(v) = wall.filter(|v| inside(*v)) else {
            continue;
        };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(xr.start, v), (xr.end, beyond)],
                WALL_COLOR.mix(0.15).filled(),
            )))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(xr.start, v), (xr.end, v)],
                WALL_COLOR.stroke_width(3),
            )))
            .map_err(draw_err)?;
    }

    // Body segments: the finite corners as a filled, outlined polygon.
    for seg in &frame.segments {
        let corners: Vec<(f64, f64)> = seg
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        if corners.len() >= 3 {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    corners.clone(),
                    BODY_FILL.filled(),
                )))
                .map_err(draw_err)?;
        }
        if let Some(&start) = corners.first() {
            let mut outline = corners;
            outline.push(start);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    outline,
                    BODY_EDGE.stroke_width(1),
                )))
                .map_err(draw_err)?;
        }
    }

    let drawable = frame
        .segments
        .iter()
        .chain(&frame.bristles)
        .flatten()
        .any(|p| p.0.is_finite() && p.1.is_finite());
    if !drawable {
        draw_centered_note(&chart.plotting_area().strip_coord_spec(), "no data")?;
    }

    // Bristles over the body, joints as dots.
    for (k, bristle) in frame.bristles.iter().enumerate() {
        let color = if upper_side.get(k).copied().unwrap_or(false) {
            UPPER_COLOR
        } else {
            LOWER_COLOR
        };
        for piece in runs(bristle, linear) {
            chart
                .draw_series(piece.iter().map(|&p| Circle::new(p, 2, color.filled())))
                .map_err(draw_err)?;
            if piece.len() > 1 {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        piece,
                        color.stroke_width(2),
                    )))
                    .map_err(draw_err)?;
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::super::animation::rectangle;
    use super::super::test_support::{assert_nonempty, assert_png, out_dir};
    use super::*;

    /// A three-segment robot between walls at 0 and 14 mm, its body shifted by
    /// `dx` mm and its lower bristles bent by `bend` (rad per link).
    fn robot(t_s: f64, dx: f64, bend: f64, upper_mm: Option<f64>) -> Frame {
        let segments = (0..3)
            .map(|k| rectangle(dx + 12.0 * f64::from(k), 7.0, 0.0, 10.0, 3.0))
            .collect();
        let bristle = |root: (f64, f64), dir: f64| -> Vec<(f64, f64)> {
            let mut p = root;
            let mut angle: f64 = dir * (-std::f64::consts::FRAC_PI_2 - 0.5);
            let mut pts = vec![p];
            for _ in 0..10 {
                p = (p.0 + 0.6 * angle.cos(), p.1 + 0.6 * angle.sin());
                pts.push(p);
                angle += dir * bend;
            }
            pts
        };
        let mut bristles = Vec::new();
        for k in 0..3 {
            let x = dx + 12.0 * f64::from(k);
            bristles.push(bristle((x, 5.5), 1.0));
        }
        for k in 0..3 {
            let x = dx + 12.0 * f64::from(k);
            // the lower bristle mirrored about the body's mid-line, y = 7 mm
            bristles.push(
                bristle((x, 5.5), 1.0)
                    .into_iter()
                    .map(|(px, py)| (px, 14.0 - py))
                    .collect(),
            );
        }
        Frame {
            t_s,
            segments,
            bristles,
            lower_mm: 0.0,
            upper_mm,
        }
    }

    fn upper() -> Vec<bool> {
        vec![false, false, false, true, true, true]
    }

    #[test]
    fn two_frame_strip_as_svg_and_png() {
        let dir = out_dir("strip");
        let frames = vec![
            (
                "t = 0.00 s, phase 0: rest".to_string(),
                robot(0.0, 0.0, 0.05, Some(14.0)),
            ),
            (
                "t = 0.50 s, phase 1: pressed".to_string(),
                robot(0.5, 1.5, 0.2, Some(12.5)),
            ),
        ];
        let svg = dir.join("strip.svg");
        robot_strip(&svg, "Press and release", &frames, &upper()).expect("svg strip");
        assert_nonempty(&svg);
        let text = std::fs::read_to_string(&svg).expect("read svg");
        assert!(text.starts_with("<svg") && text.contains("phase 1: pressed"));
        let png = dir.join("strip.png");
        robot_strip(&png, "Press and release", &frames, &upper()).expect("png strip");
        assert_png(&png);
    }

    #[test]
    fn many_frames_wrap_into_rows_of_four() {
        let frames: Vec<(String, Frame)> = (0..6)
            .map(|k| {
                let t = 0.25 * f64::from(k);
                (
                    format!("t = {t:.2} s, phase {}: a long caption", k % 3),
                    robot(t, f64::from(k), 0.03 * f64::from(k), Some(14.0 - 0.2 * t)),
                )
            })
            .collect();
        let long = "a caption far too long for one panel of the strip, ".repeat(4);
        assert!(fit(&long, 9.0, 300.0).ends_with("..."));
        assert!(text_width(&fit(&long, 9.0, 300.0), 9.0) <= 300.0);
        assert_eq!(fit("short", 16.0, 300.0), "short");
        let (xr, yr) = window(&frames).expect("window");
        let layout = Layout::new("", &frames, &xr, &yr).expect("layout");
        assert_eq!((layout.rows, layout.cols), (2, 4));
        let mut frames = frames;
        frames[5].0 = long;
        let dir = out_dir("strip-wrap");
        let png = dir.join("wrap.png");
        robot_strip(&png, "Six frames", &frames, &upper()).expect("wrapped strip");
        assert_png(&png);
    }

    #[test]
    fn empty_and_non_finite_frames_do_not_panic() {
        let dir = out_dir("strip-hostile");
        let p = dir.join("empty.svg");
        robot_strip(&p, "Nothing", &[], &[]).expect("empty strip");
        assert!(std::fs::read_to_string(&p)
            .expect("read svg")
            .contains("no data"));
        let p = dir.join("empty.png");
        robot_strip(&p, "Nothing", &[], &[]).expect("empty png strip");
        assert_png(&p);

        let nan = Frame {
            t_s: f64::NAN,
            segments: vec![vec![(f64::NAN, 0.0), (1.0, f64::INFINITY)]],
            bristles: vec![vec![(f64::NAN, f64::NAN)]],
            lower_mm: f64::NAN,
            upper_mm: Some(f64::INFINITY),
        };
        let p = dir.join("nan.svg");
        robot_strip(&p, "", &[(String::new(), nan.clone())], &[]).expect("all non-finite");
        assert!(std::fs::read_to_string(&p)
            .expect("read svg")
            .contains("no data"));

        let mut partial = robot(0.0, 0.0, 0.1, None);
        partial.segments[1][2] = (f64::NAN, 3.0);
        partial.bristles[0][4] = (f64::INFINITY, 0.0);
        partial.bristles.push(vec![(1.0, 1.0)]);
        let frames = vec![
            ("partial".to_string(), partial),
            ("nan".to_string(), nan),
            ("point".to_string(), robot(0.0, 0.0, 0.0, Some(f64::NAN))),
        ];
        let p = dir.join("partial.png");
        robot_strip(&p, "Partly bad", &frames, &[true]).expect("partial strip");
        assert_png(&p);
    }
}
