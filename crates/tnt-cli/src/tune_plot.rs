//! `tnt tune --plot`: the grid's HOTA, IDF1 and MOTA against the values of its first axis, one
//! line per combination of the other axes' values. With `--ci`, each point carries the paired
//! interval of its difference from the first point, drawn about the first point's value (the
//! dashed line): a bar that does not reach the line is a difference the footage supports.

use std::fmt::Write as _;

use crate::plot::{document, esc, legend_entry, line, panel, COLOURS, PAD, PANEL, TOP};

/// What the picture shows: the grid's first axis, its series and every point's numbers.
pub struct TunePlot<'a> {
    /// The first axis' setting (the x axis), or `None` for a grid without axes.
    pub x_name: Option<&'a str>,
    /// The first axis' values, in the order given.
    pub x_values: &'a [String],
    /// One label per series: the other axes' values (`hold = 15, ...`), or one empty label.
    pub series: &'a [String],
    /// HOTA, IDF1 and MOTA of every point (percentages), in the grid's order: first axis slowest,
    /// so point `i * series.len() + s` is value `i` of series `s`.
    pub values: &'a [[f64; 3]],
    /// With `--ci`: per point and metric, the interval of its value implied by its paired
    /// difference from the first point (the first point's value plus the difference's bounds).
    pub bars: Option<&'a [[(f64, f64); 3]]>,
    /// The caption on top: its first line, and a second one below it if it has one.
    pub caption: &'a str,
}

/// The metrics drawn, one panel each.
const METRICS: [&str; 3] = ["HOTA", "IDF1", "MOTA"];

/// A y range that holds every finite value in `vs`, padded and rounded out to whole units (at
/// least 1 wide).
fn y_range(vs: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vs
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 100.0);
    }
    let pad = ((hi - lo) * 0.1).max(0.25);
    let (lo, hi) = ((lo - pad).floor(), (hi + pad).ceil());
    (lo, hi.max(lo + 1.0))
}

/// The picture as SVG.
pub fn to_svg(p: &TunePlot) -> String {
    let n_x = p.x_values.len().max(1);
    let n_s = p.series.len().max(1);
    let (first, second) = p.caption.split_once('\n').unwrap_or((p.caption, ""));
    let mut svg = document(3, 260.0, first);
    if !second.is_empty() {
        let _ = write!(
            svg,
            r##"<text x="{PAD}" y="38" font-size="12" fill="#555">{}</text>"##,
            esc(second)
        );
    }
    let xs = |i: usize| (i as f64 + 0.5) / n_x as f64;
    // Series side by side at each x value, a few units apart, so that their bars do not overlap.
    let dodge = |s: usize| (s as f64 - (n_s as f64 - 1.0) / 2.0) * 5.0;
    let xlabel = p.x_name.unwrap_or("(no grid axis)");
    for (m, name) in METRICS.iter().enumerate() {
        let ox = PAD + m as f64 * (PANEL + PAD);
        let oy = TOP;
        let mut all: Vec<f64> = p.values.iter().map(|v| v[m]).collect();
        if let Some(b) = p.bars {
            all.extend(b.iter().flat_map(|b| [b[m].0, b[m].1]));
        }
        let (lo, hi) = y_range(all.into_iter());
        let y = |v: f64| (v - lo) / (hi - lo);
        panel(
            &mut svg,
            ox,
            oy,
            [name, xlabel, "percent"],
            &|_| String::new(),
            &|t| format!("{:.1}", lo + t * (hi - lo)),
        );
        for (i, v) in p.x_values.iter().enumerate() {
            let _ = write!(
                svg,
                r#"<text x="{:.1}" y="{}" font-size="11" text-anchor="middle">{}</text>"#,
                ox + xs(i) * PANEL,
                oy + PANEL + 14.0,
                esc(v)
            );
        }
        if p.bars.is_some() {
            if let Some(first) = p.values.first() {
                line(
                    &mut svg,
                    ox,
                    oy,
                    &[(0.0, y(first[m])), (1.0, y(first[m]))],
                    "#777",
                    true,
                );
            }
        }
        for s in 0..n_s {
            let colour = COLOURS[s % COLOURS.len()];
            let idx: Vec<usize> = (0..n_x)
                .map(|i| i * n_s + s)
                .filter(|&k| k < p.values.len())
                .collect();
            let pts: Vec<(f64, f64)> = idx
                .iter()
                .map(|&k| (xs(k / n_s) + dodge(s) / PANEL, y(p.values[k][m])))
                .collect();
            line(&mut svg, ox, oy, &pts, colour, false);
            for (&k, &(px, py)) in idx.iter().zip(&pts) {
                let cx = ox + px * PANEL;
                let cy = oy + PANEL - py.clamp(0.0, 1.0) * PANEL;
                if let Some(b) = p.bars.filter(|_| k > 0) {
                    let (b0, b1) = b[k][m];
                    let (y0, y1) = (
                        oy + PANEL - y(b0).clamp(0.0, 1.0) * PANEL,
                        oy + PANEL - y(b1).clamp(0.0, 1.0) * PANEL,
                    );
                    let _ = write!(
                        svg,
                        r#"<line x1="{cx:.1}" y1="{y0:.1}" x2="{cx:.1}" y2="{y1:.1}" stroke="{colour}" stroke-width="1"/><line x1="{:.1}" y1="{y0:.1}" x2="{:.1}" y2="{y0:.1}" stroke="{colour}"/><line x1="{:.1}" y1="{y1:.1}" x2="{:.1}" y2="{y1:.1}" stroke="{colour}"/>"#,
                        cx - 3.0,
                        cx + 3.0,
                        cx - 3.0,
                        cx + 3.0
                    );
                }
                let _ = write!(
                    svg,
                    r#"<circle cx="{cx:.1}" cy="{cy:.1}" r="3" fill="{colour}"/>"#
                );
            }
        }
    }
    let lx = PAD + 3.0 * (PANEL + PAD) - 20.0;
    for (s, label) in p.series.iter().enumerate() {
        let k_best = (0..n_x)
            .map(|i| i * n_s + s)
            .filter(|&k| k < p.values.len())
            .max_by(|&a, &b| p.values[a][0].total_cmp(&p.values[b][0]));
        let detail = k_best.map_or(String::new(), |k| {
            let v = p.values[k];
            let at = p.x_values.get(k / n_s).map_or("", String::as_str);
            format!("best HOTA at {at}: {:.2} / {:.2} / {:.2}", v[0], v[1], v[2])
        });
        let name = if label.is_empty() { "the grid" } else { label };
        legend_entry(&mut svg, lx, s, COLOURS[s % COLOURS.len()], name, &detail);
    }
    if p.bars.is_some() {
        legend_entry(
            &mut svg,
            lx,
            p.series.len(),
            "#777",
            "the first point (dashed)",
            "bars: intervals of the differences from it",
        );
    }
    svg.push_str("</svg>\n");
    svg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_point_is_drawn_and_the_values_label_the_x_axis() {
        let xv = vec!["60".to_string(), "90".to_string(), "120".to_string()];
        let series = vec!["hold = 0".to_string(), "hold = 15".to_string()];
        let values: Vec<[f64; 3]> = (0..6)
            .map(|k| [58.0 + k as f64 * 0.1, 67.0, 55.0 - k as f64 * 0.2])
            .collect();
        let svg = to_svg(&TunePlot {
            x_name: Some("max_gap"),
            x_values: &xv,
            series: &series,
            values: &values,
            bars: None,
            caption: "tnt tune <test>",
        });
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        // 6 points in each of 3 panels; 2 series lines per panel.
        assert_eq!(svg.matches("<circle").count(), 18);
        assert_eq!(svg.matches("<polyline").count(), 6);
        assert_eq!(svg.matches(">120</text>").count(), 3);
        assert!(svg.contains("max_gap") && svg.contains("hold = 15"));
        // Text is escaped, and the best HOTA of each series is in the legend.
        assert!(svg.contains("tnt tune &lt;test&gt;"));
        assert!(
            svg.contains("best HOTA at 120: 58.50 / 67.00 / 54.00"),
            "{svg}"
        );
    }

    #[test]
    fn intervals_add_a_bar_to_every_point_but_the_first_and_a_reference_line() {
        let xv = vec!["0.5".to_string(), "0.6".to_string()];
        let series = vec![String::new()];
        let values = [[58.0, 67.0, 55.0], [59.0, 68.0, 56.0]];
        let bars = [
            [(58.0, 58.0); 3],
            [(58.5, 59.5), (67.2, 68.9), (55.1, 56.8)],
        ];
        let svg = to_svg(&TunePlot {
            x_name: Some("iou_thresh"),
            x_values: &xv,
            series: &series,
            values: &values,
            bars: Some(&bars),
            caption: "c",
        });
        // One bar of three lines per panel (the second point), a dashed reference per panel.
        assert_eq!(svg.matches(r#"stroke-width="1"/><line"#).count(), 3);
        assert_eq!(svg.matches("stroke-dasharray").count(), 3);
        assert!(svg.contains("the first point (dashed)"));
        assert!(svg.contains(">the grid<"));
    }

    #[test]
    fn the_y_range_holds_the_values_and_is_at_least_one_wide() {
        assert_eq!(y_range([58.3, 58.4].into_iter()), (58.0, 59.0));
        let (lo, hi) = y_range([50.0, 60.0].into_iter());
        assert!(lo <= 49.0 && hi >= 61.0);
        assert_eq!(y_range([f64::NAN].into_iter()), (0.0, 100.0));
    }
}
