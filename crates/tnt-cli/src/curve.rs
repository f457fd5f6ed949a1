//! `tnt train --curve` and `--plot`: TrackletNet's training curve, one point per validation, as
//! CSV and as an SVG picture (losses in one panel, accuracies and ROC AUCs in the other, against
//! the step).

use std::fmt::Write as _;

use crate::plot::{document, legend_entry, line, panel, COLOURS, PAD, PANEL, TOP};

/// The training and validation numbers at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    /// Optimiser steps done.
    pub step: usize,
    /// Learning rate of the last step.
    pub lr: f64,
    /// Mean training loss of the steps since the previous point (dropout on, before each update).
    pub train_loss: f64,
    /// Mean training accuracy of those steps.
    pub train_acc: f64,
    /// Validation pairs (gt-cut, from `--val-frames`): loss.
    pub val_loss: f64,
    /// Validation pairs: accuracy.
    pub val_acc: f64,
    /// Validation pairs: ROC AUC.
    pub val_auc: f64,
    /// The tracker's own graph edges of `--val-frames`: loss.
    pub edge_loss: f64,
    /// Those edges: accuracy.
    pub edge_acc: f64,
    /// Those edges: ROC AUC (NaN when they hold one class only).
    pub edge_auc: f64,
    /// Seconds since training began.
    pub seconds: f64,
}

/// The CSV header.
const HEADER: &str = "step,lr,train_loss,train_acc,val_pairs_loss,val_pairs_acc,val_pairs_auc,val_edges_loss,val_edges_acc,val_edges_auc,seconds";

/// The curve as CSV: a header and one row per point.
pub fn to_csv(points: &[CurvePoint]) -> String {
    let mut s = format!("{HEADER}\n");
    for p in points {
        let _ = writeln!(
            s,
            "{},{:.3e},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.3}",
            p.step,
            p.lr,
            p.train_loss,
            p.train_acc,
            p.val_loss,
            p.val_acc,
            p.val_auc,
            p.edge_loss,
            p.edge_acc,
            p.edge_auc,
            p.seconds
        );
    }
    s
}

/// The curve as an SVG picture of `steps` steps in all (the x axis), `caption` on top.
pub fn to_svg(points: &[CurvePoint], steps: usize, caption: &str) -> String {
    let mut svg = document(2, 260.0, caption);
    let oy = TOP;
    let steps = steps.max(1) as f64;
    let xtick = |t: f64| format!("{:.0}", t * steps);
    let x = |p: &CurvePoint| p.step as f64 / steps;
    // Losses: the y axis reaches the largest finite loss, rounded up to a tenth.
    let top = points
        .iter()
        .flat_map(|p| [p.train_loss, p.val_loss, p.edge_loss])
        .filter(|v| v.is_finite())
        .fold(0.1f64, f64::max);
    let top = (top * 10.0).ceil() / 10.0;
    type Get = fn(&CurvePoint) -> f64;
    let (train, pairs, edges) = (COLOURS[0], COLOURS[1], COLOURS[2]);
    let losses: [(Get, &str, bool); 3] = [
        (|p| p.train_loss, train, false),
        (|p| p.val_loss, pairs, false),
        (|p| p.edge_loss, edges, false),
    ];
    let scores: [(Get, &str, bool); 5] = [
        (|p| p.train_acc, train, true),
        (|p| p.val_acc, pairs, true),
        (|p| p.val_auc, pairs, false),
        (|p| p.edge_acc, edges, true),
        (|p| p.edge_auc, edges, false),
    ];
    let ox = PAD;
    panel(
        &mut svg,
        ox,
        oy,
        ["Loss", "step", "cross-entropy"],
        &xtick,
        &|t| format!("{:.2}", t * top),
    );
    for (get, colour, dash) in losses {
        series(&mut svg, ox, oy, points, x, |p| get(p) / top, colour, dash);
    }
    let ox = PAD + PANEL + PAD;
    panel(
        &mut svg,
        ox,
        oy,
        ["Accuracy (dashed) and ROC AUC", "step", "fraction"],
        &xtick,
        &|t| format!("{t:.1}"),
    );
    for (get, colour, dash) in scores {
        series(&mut svg, ox, oy, points, x, get, colour, dash);
    }
    // Legend, with the last point's numbers.
    let lx = PAD + 2.0 * (PANEL + PAD) - 20.0;
    let numbers = |loss: f64, acc: f64, auc: Option<f64>| {
        let auc = auc.map_or(String::new(), |a| format!(" AUC {a:.3}"));
        format!("loss {loss:.3} acc {acc:.3}{auc}")
    };
    let last = points.last();
    let legend: [(&str, &str, Option<String>); 3] = [
        (
            train,
            "training batches",
            last.map(|p| numbers(p.train_loss, p.train_acc, None)),
        ),
        (
            pairs,
            "validation pairs",
            last.map(|p| numbers(p.val_loss, p.val_acc, Some(p.val_auc))),
        ),
        (
            edges,
            "validation edges",
            last.map(|p| numbers(p.edge_loss, p.edge_acc, Some(p.edge_auc))),
        ),
    ];
    for (i, (colour, name, detail)) in legend.iter().enumerate() {
        legend_entry(
            &mut svg,
            lx,
            i,
            colour,
            name,
            detail.as_deref().unwrap_or(""),
        );
    }
    svg.push_str("</svg>\n");
    svg
}

/// One series of `points` in the panel at (`ox`, `oy`): a line through (x(p), y(p)), both in
/// 0..1, and a dot at each point (so a single point shows too).
#[allow(clippy::too_many_arguments)]
fn series(
    svg: &mut String,
    ox: f64,
    oy: f64,
    points: &[CurvePoint],
    x: impl Fn(&CurvePoint) -> f64,
    y: impl Fn(&CurvePoint) -> f64,
    colour: &str,
    dash: bool,
) {
    let pts: Vec<(f64, f64)> = points.iter().map(|p| (x(p), y(p))).collect();
    line(svg, ox, oy, &pts, colour, dash);
    for (px, py) in pts.iter().filter(|(a, b)| a.is_finite() && b.is_finite()) {
        let _ = write!(
            svg,
            r#"<circle cx="{:.1}" cy="{:.1}" r="2" fill="{colour}"/>"#,
            ox + px.clamp(0.0, 1.0) * PANEL,
            oy + PANEL - py.clamp(0.0, 1.0) * PANEL
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(step: usize, loss: f64, auc: f64) -> CurvePoint {
        CurvePoint {
            step,
            lr: 1e-3,
            train_loss: loss,
            train_acc: 0.5,
            val_loss: loss + 0.1,
            val_acc: 0.6,
            val_auc: auc,
            edge_loss: 2.5,
            edge_acc: 0.7,
            edge_auc: f64::NAN,
            seconds: 1.25,
        }
    }

    #[test]
    fn csv_has_a_row_per_point_in_the_header_order() {
        let csv = to_csv(&[point(10, 0.69, 0.5), point(20, 0.4, 0.9)]);
        let rows: Vec<&str> = csv.lines().collect();
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[0].split(',').count(), 11);
        assert_eq!(
            rows[2],
            "20,1.000e-3,0.400000,0.500000,0.500000,0.600000,0.900000,2.500000,0.700000,NaN,1.250"
        );
    }

    #[test]
    fn the_loss_axis_reaches_the_largest_loss_and_every_point_is_drawn() {
        let pts = [point(10, 0.69, 0.5), point(20, 0.4, 0.9)];
        let svg = to_svg(&pts, 20, "a <caption>");
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert!(svg.contains("a &lt;caption&gt;"));
        // The largest loss is the edges' 2.5: the top tick says so.
        assert!(svg.contains(">2.50</text>"), "{svg}");
        // 3 loss series and 5 score series; the edge AUC is NaN and has no dots.
        assert_eq!(svg.matches("<polyline").count(), 8);
        assert_eq!(svg.matches("<circle").count(), 2 * 7);
        // The last step sits at the panels' right edge.
        assert!(svg.contains(&format!("cx=\"{:.1}\"", PAD + PANEL)));
    }
}
