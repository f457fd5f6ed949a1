//! `tnt eval --plot`: TrackEval-style pictures as one SVG file. HOTA, DetA and AssA against the
//! localisation threshold alpha for every tracker, and DetA against AssA (averaged over alpha)
//! with the HOTA = sqrt(DetA x AssA) iso-lines. The panel helpers also draw `tnt train --plot`
//! (`crate::curve`).

use std::fmt::Write as _;

use tnt_mot::metrics::{alphas, mean, NUM_ALPHAS};
use tnt_mot::{Metrics, TrackerResult};

/// A panel's side, in SVG units.
pub(crate) const PANEL: f64 = 300.0;
/// The space around a panel.
pub(crate) const PAD: f64 = 48.0;

/// Distinct line colours, one per tracker (cycled).
pub(crate) const COLOURS: [&str; 8] = [
    "#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

/// `s` escaped for SVG text.
pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// One square panel at (`ox`, `oy`) with axes from 0 to 1 (x; 0 to 100 when `x_percent`) and 0 to
/// 100 (y, percent).
fn axes(svg: &mut String, ox: f64, oy: f64, labels: [&str; 3], x_percent: bool) {
    let xtick = |t: f64| {
        if x_percent {
            format!("{:.0}", 100.0 * t)
        } else {
            format!("{t:.1}")
        }
    };
    panel(svg, ox, oy, labels, &xtick, &|t| {
        format!("{:.0}", 100.0 * t)
    });
}

/// One square panel at (`ox`, `oy`) with a title and axis labels (`labels`), and six grid lines on
/// each axis, at t = 0, 0.2, .., 1 of its width and height, labelled `xtick(t)` and `ytick(t)`.
pub(crate) fn panel(
    svg: &mut String,
    ox: f64,
    oy: f64,
    labels: [&str; 3],
    xtick: &dyn Fn(f64) -> String,
    ytick: &dyn Fn(f64) -> String,
) {
    let [title, xlabel, ylabel] = labels;
    let _ = write!(
        svg,
        r##"<rect x="{ox}" y="{oy}" width="{PANEL}" height="{PANEL}" fill="white" stroke="#333"/>"##
    );
    for k in 0..=5 {
        let t = k as f64 / 5.0;
        let (x, y) = (ox + t * PANEL, oy + PANEL - t * PANEL);
        let _ = write!(
            svg,
            r##"<line x1="{x}" y1="{oy}" x2="{x}" y2="{}" stroke="#eee"/><line x1="{ox}" y1="{y}" x2="{}" y2="{y}" stroke="#eee"/><text x="{x}" y="{}" font-size="11" text-anchor="middle">{}</text><text x="{}" y="{}" font-size="11" text-anchor="end">{}</text>"##,
            oy + PANEL,
            ox + PANEL,
            oy + PANEL + 14.0,
            xtick(t),
            ox - 4.0,
            y + 4.0,
            ytick(t)
        );
    }
    let _ = write!(
        svg,
        r##"<text x="{}" y="{}" font-size="14" text-anchor="middle" font-weight="bold">{}</text><text x="{}" y="{}" font-size="12" text-anchor="middle">{}</text><text x="{}" y="{}" font-size="12" text-anchor="middle" transform="rotate(-90 {} {})">{}</text>"##,
        ox + PANEL / 2.0,
        oy - 8.0,
        esc(title),
        ox + PANEL / 2.0,
        oy + PANEL + 32.0,
        esc(xlabel),
        ox - 32.0,
        oy + PANEL / 2.0,
        ox - 32.0,
        oy + PANEL / 2.0,
        esc(ylabel)
    );
}

/// A polyline of (x in 0..1, y in 0..1) points inside the panel at (`ox`, `oy`).
pub(crate) fn line(
    svg: &mut String,
    ox: f64,
    oy: f64,
    pts: &[(f64, f64)],
    colour: &str,
    dash: bool,
) {
    let p: Vec<String> = pts
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| {
            format!(
                "{:.1},{:.1}",
                ox + x.clamp(0.0, 1.0) * PANEL,
                oy + PANEL - y.clamp(0.0, 1.0) * PANEL
            )
        })
        .collect();
    let d = if dash {
        r#" stroke-dasharray="3 3""#
    } else {
        ""
    };
    let _ = write!(
        svg,
        r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="{}"{d}/>"#,
        p.join(" "),
        if dash { 1.0 } else { 2.0 }
    );
}

/// The top of the panels (below the caption).
pub(crate) const TOP: f64 = PAD + 24.0;

/// The start of an SVG picture with room for `panels` panels side by side and a legend column
/// `legend` wide, `caption` on top (close it with `</svg>`).
pub(crate) fn document(panels: usize, legend: f64, caption: &str) -> String {
    let width = panels as f64 * (PANEL + PAD) + PAD + legend;
    let height = PANEL + 2.0 * PAD + 40.0;
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif"><rect width="100%" height="100%" fill="white"/><text x="{PAD}" y="20" font-size="14">{}</text>"#,
        esc(caption)
    )
}

/// Legend entry `i` of the column at `lx`: a bar of `colour`, `name`, and `detail` below it.
pub(crate) fn legend_entry(
    svg: &mut String,
    lx: f64,
    i: usize,
    colour: &str,
    name: &str,
    detail: &str,
) {
    let y = TOP + 16.0 + 36.0 * i as f64;
    let _ = write!(
        svg,
        r##"<rect x="{lx}" y="{}" width="14" height="4" fill="{colour}"/><text x="{}" y="{}" font-size="12">{}</text><text x="{}" y="{}" font-size="11" fill="#555">{}</text>"##,
        y - 4.0,
        lx + 20.0,
        y,
        esc(name),
        lx + 20.0,
        y + 14.0,
        esc(detail)
    );
}

/// The SVG picture of `results` (combined over their sequences); `caption` goes on top.
pub fn to_svg(results: &[TrackerResult], caption: &str) -> String {
    let a = alphas();
    let mut svg = document(4, 240.0, caption);
    let oy = TOP;
    type Curve = fn(&Metrics) -> &[f64; NUM_ALPHAS];
    let panels: [(&str, Curve); 3] = [
        ("HOTA", |m| &m.hota.hota),
        ("DetA", |m| &m.hota.det_a),
        ("AssA", |m| &m.hota.ass_a),
    ];
    for (k, (name, get)) in panels.iter().enumerate() {
        let ox = PAD + k as f64 * (PANEL + PAD);
        axes(
            &mut svg,
            ox,
            oy,
            [&format!("{name} vs alpha"), "alpha", name],
            false,
        );
        for (i, r) in results.iter().enumerate() {
            let v = get(&r.combined);
            let pts: Vec<(f64, f64)> = a.iter().zip(v.iter()).map(|(&x, &y)| (x, y)).collect();
            line(&mut svg, ox, oy, &pts, COLOURS[i % COLOURS.len()], false);
        }
    }
    // DetA against AssA with HOTA iso-lines.
    let ox = PAD + 3.0 * (PANEL + PAD);
    axes(&mut svg, ox, oy, ["DetA vs AssA", "DetA", "AssA"], true);
    for h in [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8] {
        let pts: Vec<(f64, f64)> = (0..=60)
            .map(|k| {
                let x = h * h + (1.0 - h * h) * k as f64 / 60.0;
                (x, h * h / x)
            })
            .collect();
        line(&mut svg, ox, oy, &pts, "#bbb", true);
        let _ = write!(
            svg,
            r##"<text x="{}" y="{}" font-size="10" fill="#999">{:.0}</text>"##,
            ox + PANEL - 16.0,
            oy + PANEL - h * h * PANEL - 2.0,
            100.0 * h
        );
    }
    for (i, r) in results.iter().enumerate() {
        let (x, y) = (mean(&r.combined.hota.det_a), mean(&r.combined.hota.ass_a));
        let (cx, cy) = (ox + x * PANEL, oy + PANEL - y * PANEL);
        let _ = write!(
            svg,
            r#"<circle cx="{cx:.1}" cy="{cy:.1}" r="5" fill="{}"/>"#,
            COLOURS[i % COLOURS.len()]
        );
    }
    // Legend: tracker and its HOTA / DetA / AssA (means over alpha, x100).
    let lx = PAD + 4.0 * (PANEL + PAD) - 20.0;
    for (i, r) in results.iter().enumerate() {
        let h = &r.combined.hota;
        let detail = format!(
            "HOTA {:.2} DetA {:.2} AssA {:.2}",
            100.0 * mean(&h.hota),
            100.0 * mean(&h.det_a),
            100.0 * mean(&h.ass_a)
        );
        legend_entry(
            &mut svg,
            lx,
            i,
            COLOURS[i % COLOURS.len()],
            &r.tracker,
            &detail,
        );
    }
    svg.push_str("</svg>\n");
    svg
}
