//! Figures as data: what a study wants drawn, with no drawing library in sight. The
//! CLI renders each spec as SVG and PNG and writes its data as CSV, so a figure and
//! its CSV always hold the same numbers.

use serde::Serialize;

/// One line of a panel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineSpec {
    /// Legend label.
    pub label: String,
    /// (x, y) points; non-finite points break the line.
    pub points: Vec<(f64, f64)>,
    /// Drawn dashed.
    pub dashed: bool,
}

impl LineSpec {
    /// A solid line.
    pub fn solid(label: impl Into<String>, points: Vec<(f64, f64)>) -> LineSpec {
        LineSpec {
            label: label.into(),
            points,
            dashed: false,
        }
    }

    /// A dashed line.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>) -> LineSpec {
        LineSpec {
            label: label.into(),
            points,
            dashed: true,
        }
    }
}

/// One panel of a figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PanelSpec {
    /// Panel title.
    pub title: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// log10 y axis.
    pub log_y: bool,
    /// The lines.
    pub lines: Vec<LineSpec>,
}

/// A figure of panels stacked over a shared x axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureSpec {
    /// File stem (the CLI writes `<name>.svg`, `<name>.png`, `<name>.csv`).
    pub name: String,
    /// Figure title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// Panels, top first.
    pub panels: Vec<PanelSpec>,
    /// Vertical markers (x, label) across every panel.
    pub markers: Vec<(f64, String)>,
}

/// Bristle shapes: labelled polylines of joint positions, mm, above a ground line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShapesSpec {
    /// File stem.
    pub name: String,
    /// Figure title.
    pub title: String,
    /// (label, joints in mm).
    pub shapes: Vec<(String, Vec<(f64, f64)>)>,
    /// Ground height, mm.
    pub ground_mm: f64,
}

/// A strip of robot frames at the given times, each from one of the study's runs
/// (the phases of one run, or one frame from each of several runs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StripSpec {
    /// File stem.
    pub name: String,
    /// Figure title.
    pub title: String,
    /// The frames, in order.
    pub frames: Vec<StripFrame>,
}

/// One frame of a strip.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StripFrame {
    /// Index into the study's runs.
    pub run: usize,
    /// Time, s (the sample nearest to it is drawn).
    pub t_s: f64,
    /// Caption (the CLI puts the sample's time before it).
    pub caption: String,
}

impl StripSpec {
    /// A strip of frames of run `run` at the given (time s, caption).
    pub fn of_run(name: &str, title: String, run: usize, frames: &[(f64, String)]) -> StripSpec {
        StripSpec {
            name: name.to_string(),
            title,
            frames: frames
                .iter()
                .map(|(t_s, caption)| StripFrame {
                    run,
                    t_s: *t_s,
                    caption: caption.clone(),
                })
                .collect(),
        }
    }
}

/// A table written as CSV.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table {
    /// File stem.
    pub name: String,
    /// Column names.
    pub header: Vec<String>,
    /// Rows, as already formatted cells.
    pub rows: Vec<Vec<String>>,
}

impl FigureSpec {
    /// The figure's data in long form: one row per point, `panel,line,x,y`.
    pub fn csv(&self) -> String {
        let mut s = format!(
            "panel,line,{},value\n",
            csv_cell(&self.x_label).replace(',', ";")
        );
        for p in &self.panels {
            for l in &p.lines {
                for (x, y) in &l.points {
                    s.push_str(&format!(
                        "{},{},{x:.9e},{y:.9e}\n",
                        csv_cell(&p.title),
                        csv_cell(&l.label)
                    ));
                }
            }
        }
        s
    }
}

impl Table {
    /// The table as CSV.
    pub fn csv(&self) -> String {
        let mut s = self
            .header
            .iter()
            .map(|h| csv_cell(h))
            .collect::<Vec<_>>()
            .join(",");
        s.push('\n');
        for r in &self.rows {
            s.push_str(&r.iter().map(|c| csv_cell(c)).collect::<Vec<_>>().join(","));
            s.push('\n');
        }
        s
    }
}

/// A CSV cell, quoted when it holds a comma or a quote.
fn csv_cell(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
