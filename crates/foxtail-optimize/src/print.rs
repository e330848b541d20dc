//! Printable 3-D model of a planar foxtail bristle robot: OpenSCAD source and
//! an ASCII STL.
//!
//! The robot is planar (x forward, y up) and extruded in z from the print bed
//! (z = 0). Each body segment is a rectangular plate; each bristle is a
//! slanted prism whose root face lies in the plate's lower or upper face, so
//! bristle and plate meet face to face without overlap. A bristle of length
//! `L`, in-plane thickness `h` and out-of-plane width `b` has volume `L*h*b`
//! whatever its lean angle. Every plate and every bristle is exported as its
//! own closed, outward-oriented shell of 12 triangles.

use std::collections::HashMap;
use std::fmt;
use std::fmt::Write as _;

/// Largest accepted bristle lean `|theta_ref_rad|`: 80 degrees.
pub const MAX_THETA_REF_RAD: f64 = 80.0 * std::f64::consts::PI / 180.0;

/// One triangle: three vertices `[x, y, z]` in mm.
pub type Triangle = [[f64; 3]; 3];

/// Which face of its segment a bristle is rooted on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The face at local y = -height/2; the bristle points down.
    Lower,
    /// The face at local y = +height/2; the bristle points up.
    Upper,
}

impl Side {
    /// -1 for `Lower`, +1 for `Upper`: the sign of the face's local y.
    pub fn sign(self) -> f64 {
        match self {
            Side::Lower => -1.0,
            Side::Upper => 1.0,
        }
    }
}

/// A rectangular body segment, extruded over z in [0, thickness_mm].
#[derive(Clone, Debug, PartialEq)]
pub struct PlateSpec {
    /// Human-readable name (used in comments and error messages).
    pub name: String,
    /// Centre of the rectangle in world xy, mm.
    pub center_mm: [f64; 2],
    /// Counter-clockwise rotation about the centre, rad.
    pub angle_rad: f64,
    /// Extent along the segment's own x, mm.
    pub width_mm: f64,
    /// Extent along the segment's own y, mm.
    pub height_mm: f64,
    /// Extent in z (plate thickness on the bed), mm.
    pub thickness_mm: f64,
}

impl PlateSpec {
    /// Analytic volume `width * height * thickness`, mm^3.
    pub fn volume_mm3(&self) -> f64 {
        self.width_mm * self.height_mm * self.thickness_mm
    }

    fn to_world(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.angle_rad.sin_cos();
        [
            self.center_mm[0] + c * p[0] - s * p[1],
            self.center_mm[1] + s * p[0] + c * p[1],
        ]
    }
}

/// A straight bristle, given in its segment's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct BristleSpec {
    /// Human-readable name (used in comments and error messages).
    pub name: String,
    /// Index of the owning plate in [`PrintModel::plates`].
    pub segment: usize,
    /// Face the bristle is rooted on.
    pub side: Side,
    /// Midpoint of the root on the face, segment frame, mm.
    pub anchor_mm: [f64; 2],
    /// Length along the bristle axis, mm.
    pub length_mm: f64,
    /// Backward lean from the face's outward normal, rad.
    pub theta_ref_rad: f64,
    /// In-plane thickness `h` (perpendicular to the axis), mm.
    pub thickness_mm: f64,
    /// Out-of-plane width `b` (z extent, z in [0, b]), mm.
    pub width_mm: f64,
}

impl BristleSpec {
    /// Analytic volume `L * h * b`, mm^3 (independent of the lean angle).
    pub fn volume_mm3(&self) -> f64 {
        self.length_mm * self.thickness_mm * self.width_mm
    }

    /// Half-length of the root edge along the face, `h / (2 cos theta)`, mm.
    fn root_half_mm(&self) -> f64 {
        self.thickness_mm / (2.0 * self.theta_ref_rad.cos())
    }

    /// Local y of the face this bristle sits on, `+-height/2`, mm.
    fn face_y_mm(&self, plate: &PlateSpec) -> f64 {
        self.side.sign() * plate.height_mm / 2.0
    }

    /// Parallelogram corners in the segment frame: root edge (on the face,
    /// anchor y snapped to it), then tip edge.
    fn local_outline_mm(&self, plate: &PlateSpec) -> [[f64; 2]; 4] {
        let half = self.root_half_mm();
        let (s, c) = self.theta_ref_rad.sin_cos();
        let v = [-self.length_mm * s, self.side.sign() * self.length_mm * c];
        let (ax, ay) = (self.anchor_mm[0], self.face_y_mm(plate));
        [
            [ax - half, ay],
            [ax + half, ay],
            [ax + half + v[0], ay + v[1]],
            [ax - half + v[0], ay + v[1]],
        ]
    }
}

/// The whole robot to print.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PrintModel {
    /// Body segments.
    pub plates: Vec<PlateSpec>,
    /// Bristles, each referring to a plate by index.
    pub bristles: Vec<BristleSpec>,
}

/// Why a [`PrintModel`] cannot be exported; each variant names the item.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PrintError {
    /// A plate is invalid.
    Plate {
        /// Plate index in [`PrintModel::plates`].
        index: usize,
        /// Plate name.
        name: String,
        /// What is wrong, e.g. `height_mm = 0 must be finite and > 0`.
        problem: String,
    },
    /// A bristle is invalid (bad field, off its face, or unknown segment).
    Bristle {
        /// Bristle index in [`PrintModel::bristles`].
        index: usize,
        /// Bristle name.
        name: String,
        /// What is wrong, e.g. `length_mm = -1 must be finite and > 0`.
        problem: String,
    },
}

impl fmt::Display for PrintError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (kind, index, name, problem) = match self {
            PrintError::Plate {
                index,
                name,
                problem,
            } => ("plate", index, name, problem),
            PrintError::Bristle {
                index,
                name,
                problem,
            } => ("bristle", index, name, problem),
        };
        write!(f, "{kind} {index} ({name:?}): {problem}")
    }
}

impl std::error::Error for PrintError {}

/// `(field, value, must_be_positive)` -> problem text if `value` violates it.
fn bad_field((field, value, positive): (&str, f64, bool)) -> Option<String> {
    if positive && !(value.is_finite() && value > 0.0) {
        Some(format!("{field} = {value} must be finite and > 0"))
    } else if !value.is_finite() {
        Some(format!("{field} = {value} must be finite"))
    } else {
        None
    }
}

impl PrintModel {
    /// Checks every plate and bristle; the error names the first bad item.
    pub fn validate(&self) -> Result<(), PrintError> {
        for (index, p) in self.plates.iter().enumerate() {
            let checks = [
                ("center_mm[0]", p.center_mm[0], false),
                ("center_mm[1]", p.center_mm[1], false),
                ("angle_rad", p.angle_rad, false),
                ("width_mm", p.width_mm, true),
                ("height_mm", p.height_mm, true),
                ("thickness_mm", p.thickness_mm, true),
            ];
            if let Some(problem) = checks.into_iter().find_map(bad_field) {
                let name = p.name.clone();
                return Err(PrintError::Plate {
                    index,
                    name,
                    problem,
                });
            }
        }
        for (index, b) in self.bristles.iter().enumerate() {
            let err = |problem| PrintError::Bristle {
                index,
                name: b.name.clone(),
                problem,
            };
            let checks = [
                ("length_mm", b.length_mm, true),
                ("thickness_mm", b.thickness_mm, true),
                ("width_mm", b.width_mm, true),
                ("theta_ref_rad", b.theta_ref_rad, false),
                ("anchor_mm[0]", b.anchor_mm[0], false),
                ("anchor_mm[1]", b.anchor_mm[1], false),
            ];
            if let Some(problem) = checks.into_iter().find_map(bad_field) {
                return Err(err(problem));
            }
            // All values below are finite (checked above), so plain comparisons reject.
            let theta = b.theta_ref_rad;
            if theta.abs() >= MAX_THETA_REF_RAD {
                let max = MAX_THETA_REF_RAD;
                return Err(err(format!(
                    "theta_ref_rad = {theta} must satisfy |theta_ref_rad| < {max} (80 deg)"
                )));
            }
            let Some(plate) = self.plates.get(b.segment) else {
                let (seg, n) = (b.segment, self.plates.len());
                return Err(err(format!(
                    "segment = {seg} is out of range (the model has {n} plates)"
                )));
            };
            let [ax, ay] = b.anchor_mm;
            let face_y_mm = b.face_y_mm(plate);
            if (ay - face_y_mm).abs() > 1e-9 * plate.height_mm.max(1.0) {
                return Err(err(format!(
                    "anchor_mm[1] = {ay} must lie on the {:?} face of plate {} (y = {face_y_mm})",
                    b.side, b.segment
                )));
            }
            let (half_root, half_face) = (b.root_half_mm(), plate.width_mm / 2.0);
            if ax.abs() + half_root > half_face + 1e-9 * plate.width_mm.max(1.0) {
                return Err(err(format!(
                    "anchor_mm[0] = {ax} puts the root edge [{}, {}] outside the face \
                     x extent [{}, {half_face}] of plate {}",
                    ax - half_root,
                    ax + half_root,
                    -half_face,
                    b.segment
                )));
            }
        }
        Ok(())
    }

    /// Sum of the plates' and bristles' analytic volumes, mm^3.
    pub fn analytic_volume_mm3(&self) -> f64 {
        let plates: f64 = self.plates.iter().map(PlateSpec::volume_mm3).sum();
        let bristles: f64 = self.bristles.iter().map(BristleSpec::volume_mm3).sum();
        plates + bristles
    }

    /// Closed triangle mesh: each plate and each bristle is its own closed
    /// shell of 12 triangles (outward normals, counter-clockwise seen from
    /// outside). Plates come first, then bristles, in model order.
    pub fn triangles(&self) -> Result<Vec<Triangle>, PrintError> {
        self.validate()?;
        let mut tris = Vec::with_capacity(12 * (self.plates.len() + self.bristles.len()));
        for p in &self.plates {
            let (w, h) = (p.width_mm / 2.0, p.height_mm / 2.0);
            let local = [[-w, -h], [w, -h], [w, h], [-w, h]];
            extrude_quad(local.map(|q| p.to_world(q)), p.thickness_mm, &mut tris);
        }
        for b in &self.bristles {
            let plate = &self.plates[b.segment];
            let outline = b.local_outline_mm(plate).map(|q| plate.to_world(q));
            extrude_quad(outline, b.width_mm, &mut tris);
        }
        Ok(tris)
    }

    /// ASCII STL (`solid NAME` ... `endsolid NAME`), mm, facet normals
    /// computed from the vertices. Whitespace and non-printable characters in
    /// `solid_name` are replaced by `_` (an empty name becomes `foxtail`).
    pub fn to_stl(&self, solid_name: &str) -> Result<String, PrintError> {
        let tris = self.triangles()?;
        let mut name: String = solid_name
            .chars()
            .map(|c| if c.is_ascii_graphic() { c } else { '_' })
            .collect();
        if name.is_empty() {
            name = "foxtail".to_string();
        }
        let mut out = String::with_capacity(256 * tris.len() + 64);
        let _ = writeln!(out, "solid {name}");
        for t in &tris {
            let n = unit_normal(t);
            let _ = writeln!(out, "  facet normal {:.9} {:.9} {:.9}", n[0], n[1], n[2]);
            out.push_str("    outer loop\n");
            for v in t {
                let _ = writeln!(out, "      vertex {:.9} {:.9} {:.9}", v[0], v[1], v[2]);
            }
            out.push_str("    endloop\n  endfacet\n");
        }
        let _ = writeln!(out, "endsolid {name}");
        Ok(out)
    }

    /// OpenSCAD source, parameterised: the plate and bristle lists as
    /// vectors of numbers (one entry per line, commented with its name),
    /// named scalars, `module plate(...)`, `module bristle(...)` (the same
    /// slanted prism as [`PrintModel::triangles`]) and a top-level union that
    /// places everything with translate/rotate. Numbers are written in
    /// shortest round-trip form, so they are exact; anchor y is written
    /// snapped to its face, as in the mesh.
    pub fn to_openscad(&self, title: &str) -> Result<String, PrintError> {
        self.validate()?;
        let (np, nb) = (self.plates.len(), self.bristles.len());
        // No trailing comma after the last entry (older OpenSCAD parsers).
        let sep = |i: usize, n: usize| if i + 1 < n { "," } else { "" };
        let mut s = String::new();
        let _ = writeln!(s, "// {}", comment_safe(title));
        s.push_str(
            "// Foxtail bristle robot, printable model (generated by foxtail-optimize print.rs).\n\
             // Units: mm. Angles in the data vectors are in rad; rotate() takes degrees.\n\
             // Planar robot: x forward, y up, extruded in z from the print bed (z = 0).\n\
             // Each bristle is a slanted prism whose root face lies in its plate's face,\n\
             // so bristles meet the plate face to face (no overlap, no gap).\n\n",
        );
        let _ = writeln!(s, "plate_count = {np};");
        let _ = writeln!(s, "bristle_count = {nb};");
        let _ = writeln!(s, "max_theta_ref_rad = {MAX_THETA_REF_RAD};");
        let _ = writeln!(s, "analytic_volume_mm3 = {};\n", self.analytic_volume_mm3());
        s.push_str(
            "// plates: [center_x_mm, center_y_mm, angle_rad, width_mm, height_mm, thickness_mm]\n\
             plates = [\n",
        );
        for (i, p) in self.plates.iter().enumerate() {
            let [x, y] = p.center_mm;
            let v = [x, y, p.angle_rad, p.width_mm, p.height_mm, p.thickness_mm];
            let name = comment_safe(&p.name);
            let _ = writeln!(
                s,
                "  [{}]{} // plate {i}: {name}",
                scad_numbers(&v),
                sep(i, np)
            );
        }
        s.push_str(
            "];\n\n// bristles: [segment, side (-1 lower, +1 upper), anchor_x_mm, anchor_y_mm,\n\
             //            length_mm, theta_ref_rad, thickness_mm (h), width_mm (b)]\n\
             bristles = [\n",
        );
        for (i, b) in self.bristles.iter().enumerate() {
            let (ax, ay) = (b.anchor_mm[0], b.face_y_mm(&self.plates[b.segment]));
            let (seg, side) = (b.segment as f64, b.side.sign());
            let (l, th, h, w) = (b.length_mm, b.theta_ref_rad, b.thickness_mm, b.width_mm);
            let v = [seg, side, ax, ay, l, th, h, w];
            let name = comment_safe(&b.name);
            let _ = writeln!(
                s,
                "  [{}]{} // bristle {i}: {name}",
                scad_numbers(&v),
                sep(i, nb)
            );
        }
        s.push_str(SCAD_MODULES);
        Ok(s)
    }
}

const SCAD_MODULES: &str = "];

function rad2deg(a_rad) = a_rad * 180 / PI;

// Rectangle w x h centred at the origin, extruded over z in [0, t].
module plate(w, h, t) {
  translate([-w / 2, -h / 2, 0]) cube([w, h, t]);
}

// Slanted prism in the segment frame: root edge anchor +- (h / (2 cos theta), 0)
// on the face, axis length * (-sin theta, side * cos theta); volume length * h * b.
module bristle(anchor, side, length, theta, h, b) {
  half = h / (2 * cos(rad2deg(theta)));
  vx = -length * sin(rad2deg(theta));
  vy = side * length * cos(rad2deg(theta));
  linear_extrude(height = b) polygon([
    [anchor[0] - half, anchor[1]],
    [anchor[0] + half, anchor[1]],
    [anchor[0] + half + vx, anchor[1] + vy],
    [anchor[0] - half + vx, anchor[1] + vy]
  ]);
}

union() {
  for (p = plates)
    translate([p[0], p[1], 0]) rotate([0, 0, rad2deg(p[2])]) plate(p[3], p[4], p[5]);
  for (q = bristles)
    translate([plates[q[0]][0], plates[q[0]][1], 0])
      rotate([0, 0, rad2deg(plates[q[0]][2])])
        bristle([q[2], q[3]], q[1], q[4], q[5], q[6], q[7]);
}
";

/// Shortest round-trip decimal form (exact), comma separated.
fn scad_numbers(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| v.to_string()).collect();
    parts.join(", ")
}

/// Keeps user text on one comment line.
fn comment_safe(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

/// Appends the 12 triangles of the quad `poly` (world xy) extruded over
/// z in [0, height_mm], oriented outward whatever the winding of `poly`.
fn extrude_quad(mut poly: [[f64; 2]; 4], height_mm: f64, out: &mut Vec<Triangle>) {
    let twice_area: f64 = (0..4)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % 4]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    if twice_area < 0.0 {
        poly.reverse();
    }
    let lo = poly.map(|p| [p[0], p[1], 0.0]);
    let hi = poly.map(|p| [p[0], p[1], height_mm]);
    out.push([lo[0], lo[2], lo[1]]);
    out.push([lo[0], lo[3], lo[2]]);
    out.push([hi[0], hi[1], hi[2]]);
    out.push([hi[0], hi[2], hi[3]]);
    for i in 0..4 {
        let j = (i + 1) % 4;
        out.push([lo[i], lo[j], hi[j]]);
        out.push([lo[i], hi[j], hi[i]]);
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Unit normal from the vertex order (right-hand rule); zero if degenerate.
fn unit_normal(t: &Triangle) -> [f64; 3] {
    let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 && len.is_finite() {
        n.map(|c| c / len)
    } else {
        [0.0; 3]
    }
}

/// Signed volume of a closed mesh (divergence theorem), mm^3; positive for
/// outward-oriented shells.
pub fn mesh_volume_mm3(tris: &[Triangle]) -> f64 {
    tris.iter()
        .map(|t| {
            let c = cross(t[1], t[2]);
            t[0][0] * c[0] + t[0][1] * c[1] + t[0][2] * c[2]
        })
        .sum::<f64>()
        / 6.0
}

/// Checks that every edge is shared by exactly two triangles and that the two
/// traverse it in opposite directions (consistent orientation); vertices are
/// matched after rounding to 1e-9 mm. Returns `Err` describing the first bad
/// edge (or a degenerate / non-finite triangle).
pub fn check_closed_oriented(tris: &[Triangle]) -> Result<(), String> {
    type Key = [i64; 3];
    let key = |v: [f64; 3]| -> Option<Key> {
        let k = v.map(|c| (c * 1e9).round());
        k.iter()
            .all(|c| c.abs() < 9.0e18)
            .then(|| k.map(|c| c as i64))
    };
    // Undirected edge (smaller key first) -> (uses low->high, uses high->low, first triangle).
    let mut edges: HashMap<(Key, Key), (usize, usize, usize)> = HashMap::new();
    let mut order: Vec<(Key, Key)> = Vec::new();
    for (ti, t) in tris.iter().enumerate() {
        let mut k = [[0i64; 3]; 3];
        for (slot, v) in k.iter_mut().zip(t) {
            *slot = key(*v)
                .ok_or_else(|| format!("triangle {ti}: vertex {v:?} is not finite or too large"))?;
        }
        if k[0] == k[1] || k[1] == k[2] || k[0] == k[2] {
            return Err(format!("triangle {ti}: degenerate (repeated vertex) {t:?}"));
        }
        for e in 0..3 {
            let (a, b) = (k[e], k[(e + 1) % 3]);
            let undirected = if a < b { (a, b) } else { (b, a) };
            let entry = edges.entry(undirected).or_insert_with(|| {
                order.push(undirected);
                (0, 0, ti)
            });
            if a < b {
                entry.0 += 1;
            } else {
                entry.1 += 1;
            }
        }
    }
    for e in &order {
        let (fwd, back, first) = edges[e];
        if fwd != 1 || back != 1 {
            let mm = |k: Key| k.map(|c| c as f64 * 1e-9);
            return Err(format!(
                "edge {:?} -> {:?} (first used by triangle {first}): traversed {fwd} time(s) \
                 one way and {back} time(s) the other; expected once each",
                mm(e.0),
                mm(e.1)
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    fn bristle(name: &str, segment: usize, side: Side, anchor_mm: [f64; 2]) -> BristleSpec {
        BristleSpec {
            name: name.to_string(),
            segment,
            side,
            anchor_mm,
            length_mm: 15.0,
            theta_ref_rad: deg(20.0),
            thickness_mm: 0.4,
            width_mm: 0.4,
        }
    }

    fn plate(name: &str, center_mm: [f64; 2], angle_rad: f64, w: f64, h: f64) -> PlateSpec {
        let (width_mm, height_mm, thickness_mm) = (w, h, 2.0);
        let name = name.to_string();
        PlateSpec {
            name,
            center_mm,
            angle_rad,
            width_mm,
            height_mm,
            thickness_mm,
        }
    }

    fn sample_model() -> PrintModel {
        let body = plate("body", [0.0, 0.0], 0.0, 31.5, 8.5);
        let tail = plate("tail", [-30.0, 2.0], 0.3, 12.0, 6.0);
        let mut bristles = Vec::new();
        for (side, y) in [(Side::Lower, -4.25), (Side::Upper, 4.25)] {
            for i in 0..8 {
                let f = i as f64 / 7.0;
                let x = -14.0 + 4.0 * i as f64;
                let mut b = bristle(&format!("{side:?}_{i}"), 0, side, [x, y]);
                b.length_mm = 15.0 + side.sign() * (2.0 - 4.0 * f);
                b.theta_ref_rad = deg(5.0 + 25.0 * f);
                bristles.push(b);
            }
        }
        bristles.push(bristle("tail_lower", 1, Side::Lower, [2.0, -3.0]));
        bristles.push(bristle("tail_upper", 1, Side::Upper, [-2.0, 3.0]));
        PrintModel {
            plates: vec![body, tail],
            bristles,
        }
    }

    fn parse_stl_vertices(text: &str) -> Vec<Triangle> {
        let nums: Vec<f64> = (text.lines())
            .filter_map(|l| l.trim().strip_prefix("vertex "))
            .flat_map(|rest| rest.split_whitespace().map(|x| x.parse().unwrap()))
            .collect();
        assert_eq!(nums.len() % 9, 0);
        let v = |c: &[f64], k: usize| [c[3 * k], c[3 * k + 1], c[3 * k + 2]];
        nums.chunks(9)
            .map(|c| [v(c, 0), v(c, 1), v(c, 2)])
            .collect()
    }

    #[test]
    fn sample_mesh_is_closed_and_stl_volume_matches() {
        let model = sample_model();
        model.validate().unwrap();
        let tris = model.triangles().unwrap();
        assert_eq!(tris.len(), 12 * (2 + 18));
        check_closed_oriented(&tris).unwrap();
        let analytic = model.analytic_volume_mm3();
        assert!((mesh_volume_mm3(&tris) - analytic).abs() <= 1e-9 * analytic);

        let stl = model.to_stl("foxtail robot").unwrap();
        assert!(stl.starts_with("solid foxtail_robot\n"));
        assert!(stl.trim_end().ends_with("endsolid foxtail_robot"));
        assert_eq!(stl.matches("facet normal").count(), tris.len());
        let parsed = parse_stl_vertices(&stl);
        assert_eq!(parsed.len(), tris.len());
        check_closed_oriented(&parsed).unwrap();
        let vol = mesh_volume_mm3(&parsed);
        assert!(vol > 0.0, "outward orientation gives positive volume");
        assert!(
            (vol - analytic).abs() <= 1e-6 * analytic,
            "{vol} vs {analytic}"
        );
    }

    #[test]
    fn bristle_volume_is_independent_of_theta() {
        for theta_deg in [0.0, 40.0] {
            // Rotated 10 x 4 x 2 plate (80 mm^3) with a 15 x 0.4 x 0.4 mm bristle.
            let mut b = bristle("b", 0, Side::Lower, [0.0, -2.0]);
            b.theta_ref_rad = deg(theta_deg);
            let model = PrintModel {
                plates: vec![plate("p", [1.0, -2.0], 0.7, 10.0, 4.0)],
                bristles: vec![b],
            };
            let hand_mm3 = 15.0 * 0.4 * 0.4;
            assert!((model.analytic_volume_mm3() - 80.0 - hand_mm3).abs() < 1e-12);
            let tris = model.triangles().unwrap();
            check_closed_oriented(&tris).unwrap();
            let bristle_mesh = mesh_volume_mm3(&tris[12..]);
            assert!(
                (bristle_mesh - hand_mm3).abs() < 1e-9,
                "theta {theta_deg}: {bristle_mesh}"
            );
        }
    }

    #[test]
    fn bristle_root_lies_on_face_and_tip_leans_back() {
        for (side, y) in [(Side::Lower, -4.25), (Side::Upper, 4.25)] {
            let model = PrintModel {
                plates: vec![plate("p", [0.0, 0.0], 0.0, 31.5, 8.5)],
                bristles: vec![bristle("b", 0, side, [1.0, y])],
            };
            let tris = model.triangles().unwrap();
            let (s, c) = deg(20.0).sin_cos();
            let half = 0.2 / c;
            let (tip_x, tip_y) = (1.0 - 15.0 * s, y + side.sign() * 15.0 * c);
            for p in tris[12..].iter().flatten() {
                let root = p[1] == y && ((p[0] - 1.0).abs() - half).abs() < 1e-12;
                let tip =
                    (p[1] - tip_y).abs() < 1e-12 && ((p[0] - tip_x).abs() - half).abs() < 1e-12;
                assert!(
                    (root || tip) && (p[2] == 0.0 || p[2] == 0.4),
                    "{side:?}: {p:?}"
                );
            }
        }
    }

    #[test]
    fn broken_meshes_are_detected() {
        let tris = sample_model().triangles().unwrap();
        let mut flipped = tris.clone();
        flipped[5].swap(1, 2);
        assert!(check_closed_oriented(&flipped).is_err());
        let mut removed = tris.clone();
        removed.remove(17);
        let msg = check_closed_oriented(&removed).unwrap_err();
        assert!(msg.contains("edge"), "{msg}");
        let mut degenerate = tris;
        degenerate[0][1] = degenerate[0][0];
        assert!(check_closed_oriented(&degenerate).is_err());
    }

    fn expect_err(model: &PrintModel, needles: &[&str]) {
        let err = model.validate().unwrap_err();
        let msg = err.to_string();
        for n in needles {
            assert!(msg.contains(n), "{msg:?} lacks {n:?}");
        }
        assert_eq!(model.triangles().unwrap_err(), err);
        assert!(model.to_stl("x").is_err() && model.to_openscad("x").is_err());
    }

    #[test]
    fn bad_input_names_the_bristle() {
        type Edit = fn(&mut BristleSpec);
        let cases: [(Edit, &str); 6] = [
            (|b| b.length_mm = -1.0, "length_mm = -1 must be"),
            (|b| b.theta_ref_rad = deg(85.0), "theta_ref_rad ="),
            (|b| b.anchor_mm[1] = -4.0, "on the Lower face"),
            (|b| b.anchor_mm[0] = 15.7, "outside the face"),
            (|b| b.segment = 2, "segment = 2 is out of range"),
            (|b| b.width_mm = f64::NAN, "width_mm = NaN"),
        ];
        for (edit, needle) in cases {
            let mut m = sample_model();
            edit(&mut m.bristles[3]);
            expect_err(&m, &["bristle 3 (\"Lower_3\")", needle]);
        }
        let mut m = sample_model();
        m.bristles[11].anchor_mm[1] = -4.25;
        expect_err(&m, &["bristle 11", "on the Upper face"]);
        let mut m = sample_model();
        m.plates[1].height_mm = 0.0;
        expect_err(&m, &["plate 1 (\"tail\")", "height_mm = 0"]);
    }

    #[test]
    fn openscad_lists_every_item_and_defines_modules() {
        let mut model = sample_model();
        model.bristles[0].name = "evil\nname".to_string();
        let scad = model.to_openscad("test robot").unwrap();
        let n = model.bristles.len();
        assert_eq!(scad.matches("// bristle ").count(), n);
        assert_eq!(scad.matches("// plate ").count(), model.plates.len());
        assert!(scad.contains(&format!("bristle_count = {n};")));
        assert!(scad.contains("// bristle 0: evil name\n"));
        for needle in [
            "module bristle(anchor, side, length, theta, h, b)",
            "module plate(w, h, t)",
            "linear_extrude(height = b) polygon(",
            "union()",
            "rotate([0, 0, rad2deg(",
            "Units: mm",
            "face to face",
        ] {
            assert!(scad.contains(needle), "missing {needle:?}");
        }
        let depth = |open: char, close: char| {
            scad.chars().filter(|&c| c == open).count()
                == scad.chars().filter(|&c| c == close).count()
        };
        assert!(depth('[', ']') && depth('(', ')') && depth('{', '}'));
    }
}
