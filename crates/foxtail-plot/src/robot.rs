//! A static figure of robots in their pipes, side by side (the recommended design
//! beside the paper's set): walls, body segments and every bristle's links at t = 0,
//! lower bristles blue, upper red, in mm with y up.

use std::fmt::Write as _;

use super::animation::Frame;

/// One panel: a label and the robot's shape.
pub struct Panel {
    /// Caption above the panel.
    pub label: String,
    /// The robot at one instant.
    pub frame: Frame,
    /// Which bristles are on the upper side.
    pub upper_side: Vec<bool>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Panels side by side, each scaled alike (1 mm = `px_per_mm` px).
pub fn panels_svg(title: &str, panels: &[Panel]) -> String {
    let px_per_mm = 12.0;
    let bounds = |f: &Frame| {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f.lower_mm,
            f.upper_mm.unwrap_or(f.lower_mm),
        );
        for p in f.segments.iter().chain(f.bristles.iter()).flatten() {
            x0 = x0.min(p.0);
            x1 = x1.max(p.0);
            y0 = y0.min(p.1);
            y1 = y1.max(p.1);
        }
        (x0 - 3.0, x1 + 3.0, y0 - 1.0, y1 + 1.0)
    };
    let b: Vec<_> = panels.iter().map(|p| bounds(&p.frame)).collect();
    let h_mm = b.iter().map(|b| b.3 - b.2).fold(0.0, f64::max);
    let widths: Vec<f64> = b.iter().map(|b| b.1 - b.0).collect();
    let gap_px = 40.0;
    let head_px = 70.0;
    let w_px = widths.iter().sum::<f64>() * px_per_mm + gap_px * (panels.len() as f64 + 1.0);
    let h_px = h_mm * px_per_mm + head_px + 30.0;
    let mut out = String::new();
    let _ = writeln!(out, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w_px:.0}\" height=\"{h_px:.0}\" viewBox=\"0 0 {w_px:.1} {h_px:.1}\">");
    let _ = writeln!(out, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let _ = writeln!(
        out,
        "<text x=\"{gap_px}\" y=\"28\" font-family=\"sans-serif\" font-size=\"18\">{}</text>",
        esc(title)
    );
    let mut x_px = gap_px;
    for (p, (bx, w)) in panels.iter().zip(b.iter().zip(&widths)) {
        let (x0, _, _, y1) = *bx;
        let _ = writeln!(out, "<text x=\"{x_px:.1}\" y=\"{:.1}\" font-family=\"sans-serif\" font-size=\"14\">{}</text>", head_px - 14.0, esc(&p.label));
        let tx = |x: f64| x_px + (x - x0) * px_per_mm;
        let ty = |y: f64| head_px + (y1 - y) * px_per_mm;
        let f = &p.frame;
        for wall in [Some(f.lower_mm), f.upper_mm].into_iter().flatten() {
            let _ = writeln!(out, "<line x1=\"{:.1}\" x2=\"{:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#333\" stroke-width=\"3\"/>", tx(bx.0), tx(bx.1), ty(wall), ty(wall));
        }
        for s in &f.segments {
            let pts: Vec<String> = s
                .iter()
                .map(|q| format!("{:.1},{:.1}", tx(q.0), ty(q.1)))
                .collect();
            let _ = writeln!(
                out,
                "<polygon points=\"{}\" fill=\"#ddd\" stroke=\"#555\" stroke-width=\"1\"/>",
                pts.join(" ")
            );
        }
        for (k, br) in f.bristles.iter().enumerate() {
            let color = if p.upper_side.get(k).copied().unwrap_or(false) {
                "#c0392b"
            } else {
                "#1f5fa8"
            };
            let pts: Vec<String> = br
                .iter()
                .map(|q| format!("{:.1},{:.1}", tx(q.0), ty(q.1)))
                .collect();
            let _ = writeln!(out, "<polyline points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"2\" stroke-linejoin=\"round\"/>", pts.join(" "));
        }
        // a 5 mm scale bar
        let sy = head_px + h_mm * px_per_mm + 18.0;
        let _ = writeln!(out, "<line x1=\"{x_px:.1}\" x2=\"{:.1}\" y1=\"{sy:.1}\" y2=\"{sy:.1}\" stroke=\"black\" stroke-width=\"2\"/><text x=\"{:.1}\" y=\"{:.1}\" font-family=\"sans-serif\" font-size=\"12\">5 mm</text>", x_px + 5.0 * px_per_mm, x_px + 5.0 * px_per_mm + 6.0, sy + 4.0);
        x_px += w * px_per_mm + gap_px;
    }
    out.push_str("</svg>\n");
    out
}
