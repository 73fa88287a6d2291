//! The calibration report: one self-contained HTML file (no network, the
//! plots inline SVG, print CSS for A4) a quality engineer can file with a
//! weld procedure — the cell, the method, the tool before and after, σ and
//! the error table (eq. 7), the Fig. 4 verification, the caustics (focus),
//! the history of that tool, and a line for the signature. Written as
//! well-formed XHTML (polyglot HTML5), so tests parse it as XML.

use std::fmt::Write as _;

use serde_json::Value;

use super::history::{HistoryEntry, drift, human_date};
use crate::geometry::Location;
use crate::model::ToolKind;

/// Width and height of a plot (CSS px; printed at 96 per inch).
const PLOT_W: f64 = 330.0;
const PLOT_H: f64 = 190.0;
const COLORS: [&str; 4] = ["#1f5fa8", "#c0392b", "#27864a", "#8e44ad"];

/// Text safe inside XML: the markup escaped, and every code point XML 1.0
/// does not allow (controls other than tab, line feed and carriage return;
/// U+FFFE, U+FFFF; lone surrogates cannot occur in a `str`) replaced by
/// U+FFFD, so that no field a user typed makes the report ill-formed
/// (issue 26: U+0001, ESC, U+FFFF in a cell or method name).
#[must_use]
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c if xml_char(c) => out.push(c),
            _ => out.push('\u{fffd}'),
        }
    }
    out
}

/// XML 1.0's `Char` production.
fn xml_char(c: char) -> bool {
    matches!(c, '\t' | '\n' | '\r' | '\u{20}'..='\u{d7ff}' | '\u{e000}'..='\u{fffd}' | '\u{10000}'..)
}

/// One data series of a plot.
enum Series<'a> {
    /// Dots.
    Points(&'a str, Vec<[f64; 2]>),
    /// A polyline.
    Line(&'a str, Vec<[f64; 2]>),
    /// Vertical bars `[x, low, high]` with a dot at the middle.
    Bars(&'a str, Vec<[f64; 3]>),
    /// A horizontal dashed line at y.
    Level(f64),
}

/// A small SVG plot with axes, ticks at the ends and the middle, and labels.
fn plot(title: &str, x_label: &str, y_label: &str, series: &[Series<'_>]) -> String {
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for s in series {
        match s {
            Series::Points(_, p) | Series::Line(_, p) => {
                xs.extend(p.iter().map(|v| v[0]));
                ys.extend(p.iter().map(|v| v[1]));
            }
            Series::Bars(_, b) => {
                xs.extend(b.iter().map(|v| v[0]));
                ys.extend(b.iter().flat_map(|v| [v[1], v[2]]));
            }
            Series::Level(y) => ys.push(*y),
        }
    }
    let range = |v: &[f64]| {
        let lo = v
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(f64::INFINITY, f64::min);
        let hi = v
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo < 1e-12 {
            (lo - 0.5, hi + 0.5)
        } else {
            let pad = 0.06 * (hi - lo);
            (lo - pad, hi + pad)
        }
    };
    let ((x0, x1), (y0, y1)) = (range(&xs), range(&ys));
    let (left, right, top, bottom) = (62.0, 8.0, 20.0, 30.0);
    let (w, h) = (PLOT_W - left - right, PLOT_H - top - bottom);
    let px = |x: f64| left + (x - x0) / (x1 - x0) * w;
    let py = |y: f64| top + (y1 - y) / (y1 - y0) * h;
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" class="plot" width="{PLOT_W}" height="{PLOT_H}" viewBox="0 0 {PLOT_W} {PLOT_H}" role="img"><title>{}</title>"#,
        esc(title)
    );
    let _ = write!(
        s,
        r##"<text x="{left}" y="13" class="pt">{}</text><rect x="{left}" y="{top}" width="{w}" height="{h}" fill="none" stroke="#888" stroke-width="0.8"/>"##,
        esc(title)
    );
    for (i, f) in [0.0, 0.5, 1.0].iter().enumerate() {
        let (xv, yv) = (x0 + f * (x1 - x0), y0 + f * (y1 - y0));
        let anchor = ["start", "middle", "end"][i];
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" class="tk" text-anchor="{anchor}">{}</text><text x="{:.1}" y="{:.1}" class="tk" text-anchor="end">{}</text>"#,
            px(xv),
            top + h + 11.0,
            tick(xv, x1 - x0),
            left - 3.0,
            py(yv) + 3.0,
            tick(yv, y1 - y0)
        );
    }
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{:.1}" class="al" text-anchor="middle">{}</text><text x="10" y="{:.1}" class="al" text-anchor="middle" transform="rotate(-90 10 {:.1})">{}</text>"#,
        left + w / 2.0,
        PLOT_H - 3.0,
        esc(x_label),
        top + h / 2.0,
        top + h / 2.0,
        esc(y_label)
    );
    let mut legend = 0;
    for (k, series) in series.iter().enumerate() {
        let c = COLORS[k % COLORS.len()];
        let mut name = None;
        match series {
            Series::Points(n, p) => {
                name = Some(*n);
                for v in p {
                    let _ = write!(
                        s,
                        r#"<circle cx="{:.1}" cy="{:.1}" r="2.2" fill="{c}"/>"#,
                        px(v[0]),
                        py(v[1])
                    );
                }
            }
            Series::Line(n, p) => {
                name = Some(*n);
                let pts: Vec<String> = p
                    .iter()
                    .map(|v| format!("{:.1},{:.1}", px(v[0]), py(v[1])))
                    .collect();
                let _ = write!(
                    s,
                    r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="1.3"/>"#,
                    pts.join(" ")
                );
            }
            Series::Bars(n, b) => {
                name = Some(*n);
                for v in b {
                    let (x, lo, hi) = (px(v[0]), py(v[1]), py(v[2]));
                    let _ = write!(
                        s,
                        r#"<line x1="{x:.1}" y1="{lo:.1}" x2="{x:.1}" y2="{hi:.1}" stroke="{c}" stroke-width="1.2"/><circle cx="{x:.1}" cy="{:.1}" r="2.4" fill="{c}"/>"#,
                        0.5 * (lo + hi)
                    );
                }
            }
            Series::Level(y) => {
                let _ = write!(
                    s,
                    r##"<line x1="{left}" y1="{0:.1}" x2="{1:.1}" y2="{0:.1}" stroke="#999" stroke-dasharray="4 3" stroke-width="0.8"/>"##,
                    py(*y),
                    left + w
                );
            }
        }
        if let Some(n) = name.filter(|n| !n.is_empty()) {
            let _ = write!(
                s,
                r#"<text x="{:.1}" y="{:.1}" class="lg" fill="{c}" text-anchor="end">{}</text>"#,
                left + w - 4.0,
                top + 11.0 + 10.0 * f64::from(legend),
                esc(n)
            );
            legend += 1;
        }
    }
    s.push_str("</svg>");
    s
}

/// A tick label with as many decimals as the span needs.
fn tick(v: f64, span: f64) -> String {
    let decimals = if span >= 100.0 {
        0
    } else if span >= 1.0 {
        2
    } else {
        4
    };
    format!("{v:.decimals$}")
}

fn row(cells: &[String]) -> String {
    let mut s = String::from("<tr>");
    for c in cells {
        let _ = write!(s, "<td>{}</td>", esc(c));
    }
    s.push_str("</tr>");
    s
}

fn head(cells: &[&str]) -> String {
    let mut s = String::from("<tr>");
    for c in cells {
        let _ = write!(s, "<th>{}</th>", esc(c));
    }
    s.push_str("</tr>");
    s
}

fn trans_cells(t: &[f64; 6]) -> Vec<String> {
    t.iter().map(|v| format!("{v:.4}")).collect()
}

const CSS: &str = "
@page { size: A4; margin: 14mm 14mm 16mm 14mm; }
body { font-family: 'DejaVu Sans', Arial, sans-serif; font-size: 9.5pt; color: #111; max-width: 182mm; margin: 0 auto; }
h1 { font-size: 15pt; margin: 0 0 2mm 0; } h2 { font-size: 11pt; margin: 5mm 0 1.5mm 0; border-bottom: 0.6pt solid #999; }
table { border-collapse: collapse; margin: 1mm 0; } td, th { border: 0.5pt solid #bbb; padding: 0.6mm 1.6mm; text-align: right; }
th { background: #eef1f5; } td:first-child, th:first-child { text-align: left; }
.meta td { border: none; text-align: left; padding: 0.3mm 3mm 0.3mm 0; }
.plots { display: flex; flex-wrap: wrap; gap: 2mm; } .plot { border: 0.5pt solid #ddd; }
.pt { font-size: 10px; font-weight: bold; } .tk { font-size: 8px; fill: #444; } .al { font-size: 9px; } .lg { font-size: 8.5px; }
.pass { color: #1d7a3a; font-weight: bold; } .fail { color: #b3261e; font-weight: bold; }
.note { color: #555; } section { break-inside: avoid; page-break-inside: avoid; }
.sign td { border: none; padding: 6mm 6mm 0 0; } .line { display: inline-block; width: 55mm; border-bottom: 0.6pt solid #000; }
@media screen { body { padding: 8mm; } }
";

/// The report of `entry`, with `history` (the archived calibrations of the
/// same tool on the same cell, oldest first; `entry` among them or not).
#[must_use]
pub fn report_html(entry: &HistoryEntry, history: &[&HistoryEntry]) -> String {
    let c = &entry.calibration;
    let what = match entry.kind {
        ToolKind::Sensor => "sensor TCP",
        ToolKind::Laser => "laser focus",
    };
    let mut b = String::new();
    let _ = write!(
        b,
        r#"<!DOCTYPE html>
<html xmlns="http://www.w3.org/1999/xhtml" lang="en"><head><meta charset="utf-8"/><title>Calibration report: {what}, {}</title><style>{CSS}</style></head><body>"#,
        esc(&human_date(&c.date))
    );
    let _ = write!(
        b,
        "<h1>Calibration report — {what}</h1><table class=\"meta\">{}{}{}{}{}</table>",
        row(&["Tool".into(), entry.name.clone()]),
        row(&["Cell".into(), c.cell.clone()]),
        row(&["Method".into(), c.method.clone()]),
        row(&["Date".into(), c.date.clone()]),
        row(&[
            "Convention".into(),
            "TCP = flange : trans(x, y, z, yaw, pitch, roll), V+ Z-Y-Z, mm and degrees".into()
        ]),
    );
    // The tool before and after.
    let correction = Location::from_array(c.assumed).inverse() * Location::from_array(entry.trans);
    let p = correction.position() * 1e3;
    let _ = write!(
        b,
        "<section><h2>The tool before and after</h2><table>{}{}{}</table>",
        head(&[
            "",
            "x (mm)",
            "y (mm)",
            "z (mm)",
            "yaw (°)",
            "pitch (°)",
            "roll (°)"
        ]),
        row(&[vec!["assumed (before)".into()], trans_cells(&c.assumed)].concat()),
        row(&[vec!["calibrated (after)".into()], trans_cells(&entry.trans)].concat()),
    );
    let _ = write!(
        b,
        "<table>{}{}{}</table>",
        head(&["along the tool's", "x", "y", "z"]),
        row(&[
            "correction (µm)".into(),
            format!("{:.1}", p.x),
            format!("{:.1}", p.y),
            format!("{:.1}", p.z)
        ]),
        row(&[
            "predicted 1σ (µm)".into(),
            format!("{:.1}", c.sigma_um[0]),
            format!("{:.1}", c.sigma_um[1]),
            format!("{:.1}", c.sigma_um[2])
        ]),
    );
    if let Some([ex, ey, ez]) = entry
        .raw
        .get("error_um")
        .and_then(|v| serde_json::from_value::<[f64; 3]>(v.clone()).ok())
    {
        let _ = write!(
            b,
            "<p class=\"note\">Against the simulator's true tool: error {ex:.1}, {ey:.1}, {ez:.1} µm (flange axes).</p>"
        );
    }
    b.push_str("</section>");
    error_table(&mut b, &entry.raw);
    verification(&mut b, &entry.raw);
    caustics(&mut b, entry);
    history_section(&mut b, entry, history);
    if entry.raw.is_null() {
        b.push_str("<p class=\"note\">The run's raw data (poses, readings, the error table and the verification) was not archived with this record; the sections that need it are left out.</p>");
    }
    b.push_str(
        "<section><h2>Sign-off</h2><table class=\"sign\"><tr><td>Checked by <span class=\"line\"></span></td><td>Date <span class=\"line\"></span></td></tr><tr><td>Signature <span class=\"line\"></span></td><td></td></tr></table></section>",
    );
    let _ = writeln!(
        b,
        "<p class=\"note\">seampilot {} — every number above is from the calibration record; the plots are drawn from the same data.</p></body></html>",
        env!("CARGO_PKG_VERSION")
    );
    b
}

fn num(v: &Value) -> String {
    v.as_f64()
        .map_or_else(|| "—".to_owned(), |x| format!("{x:.1}"))
}

/// Eq. 7's errors by axis and method, as the run computed them.
fn error_table(b: &mut String, raw: &Value) {
    let Some(rows) = raw.get("error_table").and_then(Value::as_array) else {
        return;
    };
    let _ = write!(
        b,
        "<section><h2>Error table (eq. 7: predicted errors of V by rotation axis and method)</h2><table>{}",
        head(&[
            "axis",
            "method",
            "θ (°)",
            "ΔVx (µm)",
            "ΔVy (µm)",
            "ΔVz (µm)"
        ])
    );
    for r in rows {
        b.push_str(&row(&[
            r["axis"].as_str().unwrap_or("").to_owned(),
            r["method"].as_str().unwrap_or("").to_owned(),
            num(&r["theta_deg"]),
            num(&r["dVx_um"]),
            num(&r["dVy_um"]),
            num(&r["dVz_um"]),
        ]));
    }
    b.push_str("</table></section>");
}

/// Fig. 4: xs, ys, zs over the rotations about each axis, within ±ε.
fn verification(b: &mut String, raw: &Value) {
    let Some(v) = raw.get("verification").filter(|v| v.is_object()) else {
        return;
    };
    let band = v["band_um"].as_f64().unwrap_or(0.0);
    let pass = v["pass"].as_bool().unwrap_or(false);
    let _ = write!(
        b,
        "<section><h2>Verification (Fig. 4)</h2><p>Rotations about the calibrated TCP's axes; the readings must stay within ±ε = {band:.0} µm: <span class=\"{}\">{}</span></p><div class=\"plots\">",
        if pass { "pass" } else { "fail" },
        if pass { "PASS" } else { "FAIL" }
    );
    let samples = v["samples"].as_array().cloned().unwrap_or_default();
    for axis in ["x", "y", "z"] {
        let of_axis: Vec<&Value> = samples.iter().filter(|s| s["axis"] == axis).collect();
        if of_axis.is_empty() {
            continue;
        }
        let series_of = |k: &str| -> Vec<[f64; 2]> {
            of_axis
                .iter()
                .filter_map(|s| Some([s["angle_deg"].as_f64()?, s[k].as_f64()?]))
                .collect()
        };
        b.push_str(&plot(
            &format!("rotation about {axis}s"),
            "angle (°)",
            "reading (µm)",
            &[
                Series::Line("xs", series_of("xs_um")),
                Series::Line("ys", series_of("ys_um")),
                Series::Line("zs", series_of("zs_um")),
                Series::Level(band),
                Series::Level(-band),
            ],
        ));
    }
    b.push_str("</div></section>");
}

/// Every caustic: measured planes and the fit, and the fits' numbers.
fn caustics(b: &mut String, entry: &HistoryEntry) {
    let cs = &entry.calibration.caustics;
    if cs.is_empty() {
        return;
    }
    let _ = write!(
        b,
        "<section><h2>Caustics (ISO 11146: d² = d0² + Θ²·(z − z0)²)</h2><table>{}",
        head(&[
            "orientation",
            "planes",
            "d0 (µm)",
            "z0 (mm)",
            "zR (mm)",
            "M²",
            "M² x / y",
            "z0x − z0y (mm)"
        ])
    );
    for c in cs {
        let f = &c.fit;
        let (axes_m2, astig) = c.axes.map_or_else(
            || ("—".to_owned(), "—".to_owned()),
            |a| {
                (
                    format!("{:.2} / {:.2}", a.x.m2, a.y.m2),
                    format!("{:+.3}", a.astigmatism_mm()),
                )
            },
        );
        b.push_str(&row(&[
            c.orientation.clone(),
            format!("{} ({} within zR)", f.planes, f.within_rayleigh),
            format!("{:.1}", f.d0_um),
            format!("{:.4}", f.z0_mm),
            format!("{:.3}", f.rayleigh_mm),
            format!("{:.2}", f.m2),
            axes_m2,
            astig,
        ]));
    }
    b.push_str("</table><div class=\"plots\">");
    for c in cs {
        let measured: Vec<[f64; 2]> = c.planes.iter().map(|p| [p.z_mm, p.d_um]).collect();
        let fitted: Vec<[f64; 2]> = c.planes.iter().map(|p| [p.z_mm, p.fit_d_um]).collect();
        b.push_str(&plot(
            &format!("caustic {}", c.orientation),
            "z of the commanded focus (mm)",
            "d (µm)",
            &[
                Series::Points("measured", measured),
                Series::Line("fit", fitted),
            ],
        ));
    }
    b.push_str("</div></section>");
}

/// The tool's components over time with ±2σ, and the drift table.
fn history_section(b: &mut String, entry: &HistoryEntry, history: &[&HistoryEntry]) {
    let mut all: Vec<&HistoryEntry> = history.to_vec();
    if !all.contains(&entry) {
        all.push(entry);
        all.sort_by(|a, b| a.calibration.date.cmp(&b.calibration.date));
    }
    let _ = write!(
        b,
        "<section><h2>History of this tool on {}</h2>",
        esc(&entry.calibration.cell)
    );
    if all.len() < 2 {
        b.push_str("<p class=\"note\">This is the first calibration of this tool archived on this cell.</p></section>");
        return;
    }
    b.push_str("<div class=\"plots\">");
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        let bars: Vec<[f64; 3]> = all
            .iter()
            .enumerate()
            .map(|(k, e)| {
                let s2 = 2.0 * e.calibration.sigma_um[i] * 1e-3;
                #[allow(clippy::cast_precision_loss)] // a count of calibrations
                let x = (k + 1) as f64;
                [x, e.trans[i] - s2, e.trans[i] + s2]
            })
            .collect();
        b.push_str(&plot(
            &format!("tool {name}, ±2σ"),
            "calibration (oldest first)",
            &format!("{name} (mm)"),
            &[Series::Bars("", bars)],
        ));
    }
    let _ = write!(
        b,
        "</div><table>{}",
        head(&[
            "#",
            "date",
            "method",
            "x (mm)",
            "y (mm)",
            "z (mm)",
            "since the one before"
        ])
    );
    for (k, e) in all.iter().enumerate() {
        let since = if k == 0 {
            "—".to_owned()
        } else {
            let d = drift(&e.trans, &e.calibration.sigma_um, all[k - 1]);
            if d.flagged {
                format!("DRIFT: {}", d.message(e.kind))
            } else {
                d.message(e.kind)
            }
        };
        let mark = if *e == entry { " (this one)" } else { "" };
        b.push_str(&row(&[
            format!("{}{mark}", k + 1),
            human_date(&e.calibration.date),
            e.calibration.method.clone(),
            format!("{:.4}", e.trans[0]),
            format!("{:.4}", e.trans[1]),
            format!("{:.4}", e.trans[2]),
            since,
        ]));
    }
    b.push_str("</table></section>");
}
