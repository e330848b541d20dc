//! Report pages of `foxtail reproduce`: `REPORT.md`, a self-contained `index.html`
//! (every figure inline as a base64 PNG, no network), and the README's generated
//! results section, all from the `results.json` the command writes. Every verdict
//! and number on them is read from that file; nothing here decides one.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

/// Where the README's generated section starts and ends.
pub const README_BEGIN: &str =
    "<!-- foxtail reproduce: begin (generated from results/paper/results.json; do not edit) -->";
/// End marker.
pub const README_END: &str = "<!-- foxtail reproduce: end -->";

fn s(v: &Value) -> &str {
    v.as_str().unwrap_or("")
}

fn figures_label(study: &Value) -> String {
    let figs: Vec<String> = study["figures"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|f| f.as_u64())
                .map(|f| f.to_string())
                .collect()
        })
        .unwrap_or_default();
    match figs.len() {
        0 => "(not in the paper)".to_string(),
        1 => format!("Figure {}", figs[0]),
        _ => format!("Figures {}", figs.join(", ")),
    }
}

/// When the results were made: the whole run's wall time, and the last run's when it
/// ran only some studies (`--only`).
fn timing(summary: &Value) -> String {
    let line = |r: &Value| {
        format!(
            "{} studies in {:.1} s wall on {} threads",
            r["studies"].as_array().map(|a| a.len()).unwrap_or(0),
            r["wall_time_s"].as_f64().unwrap_or(f64::NAN),
            r["threads"]
        )
    };
    let full = &summary["full_run"];
    let last = &summary["last_run"];
    let mut t = if full.is_object() {
        format!("Whole run: {}.", line(full))
    } else {
        "No whole run recorded yet.".to_string()
    };
    if last.is_object() && last != full {
        t.push_str(&format!(" Last run (--only): {}.", line(last)));
    }
    t
}

fn studies(summary: &Value) -> Vec<&Value> {
    summary["studies"]
        .as_array()
        .map(|a| a.iter().collect())
        .unwrap_or_default()
}

fn md_cell(t: &str) -> String {
    t.replace('|', "\\|").replace('\n', " ")
}

fn png_files(study: &Value) -> Vec<String> {
    study["files"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|f| f.as_str())
                .filter(|f| f.ends_with(".png"))
                .map(String::from)
                .collect()
        })
        .unwrap_or_default()
}

fn checks_md(study: &Value, out: &mut String) {
    let _ = writeln!(out, "| quantity | ours | paper | rule | holds |");
    let _ = writeln!(out, "|---|---|---|---|---|");
    for c in study["checks"].as_array().into_iter().flatten() {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} |",
            md_cell(s(&c["quantity"])),
            md_cell(s(&c["ours"])),
            md_cell(s(&c["paper"])),
            md_cell(s(&c["rule"])),
            if c["pass"].as_bool() == Some(true) {
                "yes"
            } else {
                "**no**"
            }
        );
    }
    for c in study["checks"].as_array().into_iter().flatten() {
        if c["pass"].as_bool() != Some(true) {
            let _ = write!(
                out,
                "\n- Differs: {}: {}",
                s(&c["quantity"]),
                c["differs_by"].as_str().unwrap_or("")
            );
            if let Some(r) = c["reason"].as_str() {
                let _ = write!(out, ". Known reason: {r}.");
            }
        }
    }
    out.push('\n');
}

/// `REPORT.md`.
pub fn report_md(summary: &Value) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# The paper, checked: `foxtail reproduce`\n");
    let _ = writeln!(
        out,
        "Lee et al., Biomimetics 2024, regenerated from `{}` by {}. Each verdict is computed \
         from the checks under it (the rule is in the table); figures are in each study's \
         folder as SVG and PNG with their data as CSV.\n",
        s(&summary["configs"]),
        s(&summary["generated_by"])
    );
    let _ = writeln!(
        out,
        "{}
",
        timing(summary)
    );
    let _ = writeln!(out, "| study | figures | title | verdict | wall time (s) |");
    let _ = writeln!(out, "|---|---|---|---|---|");
    for st in studies(summary) {
        let _ = writeln!(
            out,
            "| [{id}](#{id}) | {} | {} | {} | {:.2} |",
            figures_label(st),
            md_cell(s(&st["title"])),
            s(&st["verdict"]),
            st["wall_time_s"].as_f64().unwrap_or(f64::NAN),
            id = s(&st["id"])
        );
    }
    for st in studies(summary) {
        let id = s(&st["id"]);
        let _ = writeln!(
            out,
            "\n<a id=\"{id}\"></a>\n## {id}: {} ({})\n",
            s(&st["title"]),
            figures_label(st)
        );
        let _ = writeln!(out, "**Paper:** {}\n", s(&st["claim"]));
        let _ = writeln!(
            out,
            "**Verdict: {}** ({:.1} s)\n",
            s(&st["verdict"]),
            st["wall_time_s"].as_f64().unwrap_or(f64::NAN)
        );
        if let Some(e) = st["error"].as_str() {
            let _ = writeln!(out, "The study failed to run: {e}\n");
            continue;
        }
        for f in png_files(st) {
            let _ = writeln!(out, "![{f}]({id}/{f})\n");
        }
        checks_md(st, &mut out);
    }
    out
}

/// Standard base64 (RFC 4648) of `bytes`: twenty lines here against a dependency
/// for the one place that encodes.
fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(T[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `index.html`: the report as one self-contained page; figures are read from
/// `out_dir` and inlined.
pub fn index_html(summary: &Value, out_dir: &Path) -> String {
    let mut h = String::new();
    h.push_str(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>foxtail reproduce: the paper, checked</title>\n<style>\
         body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
         table{border-collapse:collapse;margin:0.6em 0;font-size:0.92em}td,th{border:1px solid #ccc;padding:4px 8px;vertical-align:top}\
         th{background:#f2f2f2;text-align:left}.v{font-weight:bold;padding:2px 8px;border-radius:4px;color:#fff}\
         .reproduced{background:#2e7d32}.differs{background:#c62828}.failed{background:#555}\
         .no{color:#c62828;font-weight:bold}img{max-width:100%;border:1px solid #ddd;margin:0.4em 0}\
         section{border-top:2px solid #ddd;margin-top:2em;padding-top:0.5em}.claim{background:#f7f7f0;padding:0.5em 0.8em;border-left:4px solid #bba}\
         </style></head><body>\n",
    );
    let _ = writeln!(
        h,
        "<h1>The paper, checked: <code>foxtail reproduce</code></h1>\
         <p>Lee et al., Biomimetics 2024, regenerated from <code>{}</code> by {}. \
         Each verdict is computed from the checks under it. {}</p>",
        esc(s(&summary["configs"])),
        esc(s(&summary["generated_by"])),
        esc(&timing(summary))
    );
    h.push_str("<table><tr><th>study</th><th>figures</th><th>title</th><th>verdict</th><th>where it differs</th><th>wall time (s)</th></tr>\n");
    for st in studies(summary) {
        let v = s(&st["verdict"]);
        let differs: Vec<String> = st["checks"]
            .as_array()
            .into_iter()
            .flatten()
            .filter(|c| c["pass"].as_bool() != Some(true))
            .map(|c| {
                format!(
                    "{}: {} against {} ({})",
                    esc(s(&c["quantity"])),
                    esc(s(&c["ours"])),
                    esc(s(&c["paper"])),
                    esc(c["differs_by"].as_str().unwrap_or(""))
                )
            })
            .chain(st["error"].as_str().map(esc))
            .collect();
        let _ = writeln!(
            h,
            "<tr><td><a href=\"#{id}\">{id}</a></td><td>{}</td><td>{}</td><td><span class=\"v {v}\">{v}</span></td><td>{}</td><td>{:.2}</td></tr>",
            esc(&figures_label(st)),
            esc(s(&st["title"])),
            differs.join("<br>"),
            st["wall_time_s"].as_f64().unwrap_or(f64::NAN),
            id = esc(s(&st["id"]))
        );
    }
    h.push_str("</table>\n");
    for st in studies(summary) {
        let id = s(&st["id"]);
        let v = s(&st["verdict"]);
        let _ = writeln!(
            h,
            "<section id=\"{}\"><h2>{}: {} ({})</h2><p class=\"claim\"><b>Paper:</b> {}</p>\
             <p>Verdict: <span class=\"v {v}\">{v}</span> ({:.1} s)</p>",
            esc(id),
            esc(id),
            esc(s(&st["title"])),
            esc(&figures_label(st)),
            esc(s(&st["claim"])),
            st["wall_time_s"].as_f64().unwrap_or(f64::NAN)
        );
        if let Some(e) = st["error"].as_str() {
            let _ = writeln!(h, "<p>The study failed to run: {}</p></section>", esc(e));
            continue;
        }
        for f in png_files(st) {
            match std::fs::read(out_dir.join(id).join(&f)) {
                Ok(bytes) => {
                    let _ = writeln!(
                        h,
                        "<div><img alt=\"{}\" src=\"data:image/png;base64,{}\"></div>",
                        esc(&f),
                        base64(&bytes)
                    );
                }
                Err(_) => {
                    let _ = writeln!(h, "<p>(figure {} missing)</p>", esc(&f));
                }
            }
        }
        h.push_str("<table><tr><th>quantity</th><th>ours</th><th>paper</th><th>rule</th><th>holds</th><th>differs by</th></tr>\n");
        for c in st["checks"].as_array().into_iter().flatten() {
            let pass = c["pass"].as_bool() == Some(true);
            let mut by = c["differs_by"].as_str().map(esc).unwrap_or_default();
            if let Some(r) = c["reason"].as_str() {
                let _ = write!(by, "<br><i>Known reason:</i> {}", esc(r));
            }
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td{}>{}</td><td>{}</td></tr>",
                esc(s(&c["quantity"])),
                esc(s(&c["ours"])),
                esc(s(&c["paper"])),
                esc(s(&c["rule"])),
                if pass { "" } else { " class=\"no\"" },
                if pass { "yes" } else { "no" },
                by
            );
        }
        h.push_str("</table></section>\n");
    }
    h.push_str("</body></html>\n");
    h
}

fn study<'a>(summary: &'a Value, id: &str) -> Option<&'a Value> {
    studies(summary).into_iter().find(|st| st["id"] == id)
}

fn num(v: &Value, digits: usize) -> String {
    v.as_f64()
        .map(|x| format!("{x:.digits$}"))
        .unwrap_or_else(|| "n/a".into())
}

/// The README's generated section: the verdicts, the landmarks table and the
/// section 4 travel table, each citing the result file it quotes.
pub fn readme_section(summary: &Value, out_dir: &str) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "{README_BEGIN}");
    let _ = writeln!(
        o,
        "Generated by `foxtail reproduce` from `{out_dir}/results.json` (the page: \
         `{out_dir}/index.html`, the report: `{out_dir}/REPORT.md`). {}
",
        timing(summary)
    );
    let _ = writeln!(
        o,
        "| study | paper | verdict | checks (ours, the paper's in brackets; every check in REPORT.md) | wall time (s) |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|");
    for st in studies(summary) {
        // a differing study shows the checks that fail, a reproduced one its first two
        let all: Vec<&Value> = st["checks"].as_array().into_iter().flatten().collect();
        let failing: Vec<&Value> = all
            .iter()
            .copied()
            .filter(|c| c["pass"].as_bool() != Some(true))
            .collect();
        let shown = if failing.is_empty() {
            all.iter().copied().take(2).collect()
        } else {
            failing
        };
        let checks: Vec<String> = shown
            .iter()
            .map(|c| {
                format!(
                    "{}: {} ({}{})",
                    s(&c["quantity"]),
                    s(&c["ours"]),
                    s(&c["paper"]),
                    if c["pass"].as_bool() == Some(true) {
                        ""
                    } else {
                        "; differs"
                    }
                )
            })
            .collect();
        let _ = writeln!(
            o,
            "| `{}` {} | {} | {} | {} | {:.2} |",
            s(&st["id"]),
            md_cell(s(&st["title"])),
            figures_label(st),
            s(&st["verdict"]),
            md_cell(&checks.join("; ")),
            st["wall_time_s"].as_f64().unwrap_or(f64::NAN)
        );
    }
    if let Some(lm) = study(summary, "landmarks") {
        let _ = writeln!(
            o,
            "\nLandmarks of Table 1 (10 links) on both grounds (`{out_dir}/landmarks/landmarks.csv`):\n"
        );
        let _ = writeln!(
            o,
            "| quantity | rigid ground | compliant ground (K_G = 1e4 N/m) | paper |"
        );
        let _ = writeln!(o, "|---|---|---|---|");
        for row in lm["numbers"]["table"].as_array().into_iter().flatten() {
            let cells: Vec<String> = row
                .as_array()
                .into_iter()
                .flatten()
                .map(|c| md_cell(s(c)))
                .collect();
            let _ = writeln!(o, "| {} |", cells.join(" | "));
        }
    }
    let _ = writeln!(
        o,
        "\nSection 4 robots, three 2 s cycles each, with Table 1's contact law as written (eq. 1 \
         and 2, its touch-downs, lift-offs and stick-slip switches located as integrator \
         events) and, beside, the steady travel at the regularised law these runs used before \
         (`{out_dir}/fig*/result.json`, `numbers`; wall times with the other studies running on \
         the other core):\n"
    );
    let _ = writeln!(o, "| study | run | scenario | travel per cycle (mm) | steady (mm per cycle) | steady at the law it replaced | steps | events | wall time (s) |");
    let _ = writeln!(o, "|---|---|---|---|---|---|---|---|---|");
    for st in studies(summary) {
        for (label, v) in st["numbers"].as_object().into_iter().flatten() {
            if v.get("travel_per_cycle_mm").is_none() || v.get("scenario").is_none() {
                continue;
            }
            let per: Vec<String> = v["travel_per_cycle_mm"]
                .as_array()
                .into_iter()
                .flatten()
                .map(|x| num(x, 3))
                .collect();
            let c = &v["compare_law"];
            let replaced = if c.is_object() {
                format!(
                    "{} ({})",
                    num(&c["steady_travel_per_cycle_mm"], 3),
                    s(&c["label"])
                )
            } else {
                "-".into()
            };
            let _ = writeln!(
                o,
                "| `{}` | {label} | `{}` | {} | {} | {replaced} | {} | {} | {} |",
                s(&st["id"]),
                s(&v["scenario"]),
                per.join(", "),
                num(&v["steady_travel_per_cycle_mm"], 3),
                v["steps"],
                v["contact_events"],
                num(&v["wall_time_s"], 1)
            );
        }
    }
    let _ = writeln!(o, "{README_END}");
    o
}

/// Replace the README's generated section (between the markers) with a new one.
pub fn rewrite_readme(text: &str, summary: &Value, out_dir: &Path) -> Result<String, String> {
    let (Some(a), Some(b)) = (text.find(README_BEGIN), text.find(README_END)) else {
        return Err(format!(
            "no generated section: add the lines `{README_BEGIN}` and `{README_END}` where it should go"
        ));
    };
    if b < a {
        return Err("the generated section's end marker comes before its start".into());
    }
    let end = b + README_END.len();
    let end = if text[end..].starts_with('\n') {
        end + 1
    } else {
        end
    };
    Ok(format!(
        "{}{}{}",
        &text[..a],
        readme_section(summary, &out_dir.display().to_string()),
        &text[end..]
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn the_readme_section_is_replaced_between_its_markers_only() {
        let summary =
            serde_json::json!({"studies": [], "last_run": {"wall_time_s": 1.0, "threads": 2}});
        let text = format!("intro\n{README_BEGIN}\nold\n{README_END}\ntail\n");
        let new = rewrite_readme(&text, &summary, Path::new("results/paper")).unwrap();
        assert!(new.starts_with("intro\n"));
        assert!(new.ends_with("tail\n"));
        assert!(!new.contains("old"));
        // rewriting twice changes nothing
        assert_eq!(
            rewrite_readme(&new, &summary, Path::new("results/paper")).unwrap(),
            new
        );
        assert!(rewrite_readme("no markers", &summary, Path::new("x")).is_err());
    }
}
