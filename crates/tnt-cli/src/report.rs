//! Rendering evaluation results as a TrackEval-style table, JSON or CSV.

use std::fmt::Write as _;

use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{json, Map, Value as Json};
use tnt_mot::eval::MmTrackerResult;
use tnt_mot::motmetrics::MmCounts;
use tnt_mot::{Metrics, TrackerResult, Value};

/// Output formats of `tnt eval`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// TrackEval-style summary tables (scores x100).
    Table,
    /// `{"sequences": {SEQ: {metric: value}}, "combined": {...}}`, ratios as fractions.
    Json,
    /// One row per tracker and sequence, metric names as columns, ratios as fractions.
    Csv,
}

/// A progress bar of `len` steps with `template`, drawn only when stderr is a terminal.
pub fn progress(len: u64, template: &str) -> ProgressBar {
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b
}

/// numpy/Python `'{:1.5g}'` formatting.
pub fn g5(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v.is_finite() {
            "0".into()
        } else {
            format!("{v}")
        };
    }
    let e = v.abs().log10().floor() as i32;
    if !(-4..5).contains(&e) {
        let s = format!("{v:.4e}");
        let (m, x) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        let x: i32 = x.parse().unwrap_or(0);
        return format!("{m}e{}{:02}", if x < 0 { '-' } else { '+' }, x.abs());
    }
    let dec = (4 - e).max(0) as usize;
    let s = format!("{v:.dec$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn metric_json(m: &Metrics, per_alpha: bool) -> Json {
    let mut o = Map::new();
    for (k, v) in m.summary() {
        o.insert(k.to_string(), value_json(v));
    }
    if per_alpha {
        for (k, v) in m.per_alpha() {
            o.insert(k, value_json(v));
        }
    }
    Json::Object(o)
}

fn value_json(v: Value) -> Json {
    match v {
        Value::Int(i) => json!(i),
        Value::Float(f) => json!(f),
    }
}

fn tracker_json(r: &TrackerResult, per_alpha: bool) -> Json {
    let mut seqs = Map::new();
    for s in &r.sequences {
        seqs.insert(s.name.clone(), metric_json(&s.metrics, per_alpha));
    }
    let mut v =
        json!({ "sequences": Json::Object(seqs), "combined": metric_json(&r.combined, per_alpha) });
    if let (Some(b), Some(o)) = (crate::breakdown_report::json(r), v.as_object_mut()) {
        o.insert("breakdown".into(), b);
    }
    v
}

/// JSON for one tracker, or `{"trackers": {NAME: ...}}` for several.
/// `bootstrap`, when given, is added under that key at the top level.
pub fn to_json(results: &[TrackerResult], per_alpha: bool, bootstrap: Option<Json>) -> String {
    let mut v = if results.len() == 1 {
        tracker_json(&results[0], per_alpha)
    } else {
        let mut t = Map::new();
        for r in results {
            t.insert(r.tracker.clone(), tracker_json(r, per_alpha));
        }
        json!({ "trackers": Json::Object(t) })
    };
    if let (Some(b), Some(o)) = (bootstrap, v.as_object_mut()) {
        o.insert("bootstrap".into(), b);
    }
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

/// CSV with a header of metric names; with `intervals`, their columns on each tracker's
/// `COMBINED` row ([`crate::intervals::Intervals::csv_header`]).
pub fn to_csv(
    results: &[TrackerResult],
    per_alpha: bool,
    intervals: Option<&crate::intervals::Intervals>,
) -> String {
    use crate::intervals::Intervals;
    let mut out = String::new();
    let Some(first) = results.first() else {
        return out;
    };
    let mut names: Vec<String> = first
        .combined
        .summary()
        .iter()
        .map(|(k, _)| k.to_string())
        .collect();
    if per_alpha {
        names.extend(first.combined.per_alpha().into_iter().map(|(k, _)| k));
    }
    let extra = intervals.map_or(String::new(), |_| Intervals::csv_header());
    let _ = writeln!(out, "tracker,seq,{}{extra}", names.join(","));
    for (t, r) in results.iter().enumerate() {
        let rows = r
            .sequences
            .iter()
            .map(|s| (s.name.as_str(), &s.metrics, None));
        let all = std::iter::once(("COMBINED", &r.combined, Some(t)));
        for (name, m, at) in rows.chain(all) {
            let mut vals: Vec<Value> = m.summary().into_iter().map(|(_, v)| v).collect();
            if per_alpha {
                vals.extend(m.per_alpha().into_iter().map(|(_, v)| v));
            }
            let cells: Vec<String> = vals
                .into_iter()
                .map(|v| match v {
                    Value::Int(i) => i.to_string(),
                    Value::Float(f) => format!("{f}"),
                })
                .collect();
            let extra = intervals.map_or(String::new(), |i| i.csv_cells(at));
            let _ = writeln!(out, "{},{},{}{extra}", r.tracker, name, cells.join(","));
        }
    }
    out
}

const GROUPS: [(&str, &[&str]); 4] = [
    (
        "HOTA",
        &[
            "HOTA",
            "DetA",
            "AssA",
            "DetRe",
            "DetPr",
            "AssRe",
            "AssPr",
            "LocA",
            "OWTA",
            "HOTA(0)",
            "LocA(0)",
            "HOTALocA(0)",
        ],
    ),
    (
        "CLEAR",
        &[
            "MOTA", "MOTP", "MODA", "CLR_Re", "CLR_Pr", "MTR", "PTR", "MLR", "sMOTA", "CLR_TP",
            "CLR_FN", "CLR_FP", "IDSW", "MT", "PT", "ML", "Frag",
        ],
    ),
    ("Identity", &["IDF1", "IDR", "IDP", "IDTP", "IDFN", "IDFP"]),
    ("Count", &["Dets", "GT_Dets", "IDs", "GT_IDs"]),
];

/// TrackEval-style summary tables: scores x100 with 5 significant digits, counts as integers.
pub fn to_table(results: &[TrackerResult]) -> String {
    let mut out = String::new();
    for r in results {
        for (group, fields) in GROUPS {
            let title = format!("{group}: {}-pedestrian", r.tracker);
            let width = r
                .sequences
                .iter()
                .map(|s| s.name.len())
                .max()
                .unwrap_or(8)
                .max(title.len())
                .max(12)
                + 1;
            let _ = write!(out, "{title:<width$}");
            for f in fields {
                let _ = write!(out, "{f:<10}");
            }
            out.push('\n');
            let rows = r.sequences.iter().map(|s| (s.name.as_str(), &s.metrics));
            for (name, m) in rows.chain(std::iter::once(("COMBINED", &r.combined))) {
                let _ = write!(out, "{name:<width$}");
                for f in fields {
                    let cell = match m.get(f) {
                        Some(Value::Int(i)) => i.to_string(),
                        Some(Value::Float(v)) => g5(100.0 * v),
                        None => "-".into(),
                    };
                    let _ = write!(out, "{cell:<10}");
                }
                out.push('\n');
            }
            out.push('\n');
        }
    }
    out
}

/// The columns of py-motmetrics' `eval_motchallenge` summary: (its metric name, its MOTChallenge
/// header, how it formats the value: a percentage with one decimal, three decimals, a count, or a
/// count that motmetrics gives no formatter, so that pandas prints it with a sign space).
const MM_COLUMNS: [(&str, &str, char); 18] = [
    ("idf1", "IDF1", '%'),
    ("idp", "IDP", '%'),
    ("idr", "IDR", '%'),
    ("recall", "Rcll", '%'),
    ("precision", "Prcn", '%'),
    ("num_unique_objects", "GT", 'i'),
    ("mostly_tracked", "MT", 'i'),
    ("partially_tracked", "PT", 'i'),
    ("mostly_lost", "ML", 'i'),
    ("num_false_positives", "FP", 'i'),
    ("num_misses", "FN", 'i'),
    ("num_switches", "IDs", 'i'),
    ("num_fragmentations", "FM", 'p'),
    ("mota", "MOTA", '%'),
    ("motp", "MOTP", 'f'),
    ("num_transfer", "IDt", 'i'),
    ("num_ascend", "IDa", 'i'),
    ("num_migrate", "IDm", 'i'),
];

/// The rows of one tracker: its sequences, then `OVERALL`.
fn mm_rows(r: &MmTrackerResult) -> impl Iterator<Item = (&str, &MmCounts)> {
    r.sequences
        .iter()
        .map(|(n, c)| (n.as_str(), c))
        .chain(std::iter::once(("OVERALL", &r.combined)))
}

/// py-motmetrics' summary table (its MOTChallenge headers and formats: `34.8%`, MOTP `0.164`),
/// one per tracker.
pub fn mm_table(results: &[MmTrackerResult]) -> String {
    let mut out = String::new();
    for r in results {
        let rows: Vec<(&str, Vec<String>)> = mm_rows(r)
            .map(|(name, c)| {
                let vals = c.summary();
                let cells = MM_COLUMNS
                    .iter()
                    .map(|(key, _, kind)| {
                        let v = vals.iter().find(|x| x.0 == *key).map_or(f64::NAN, |x| x.1);
                        match kind {
                            _ if v.is_nan() => "NaN".into(),
                            '%' => format!("{:.1}%", 100.0 * v),
                            'f' => format!("{v:.3}"),
                            // pandas' own integer format, `{x: d}`.
                            'p' if v >= 0.0 => format!(" {v}"),
                            _ => format!("{v}"),
                        }
                    })
                    .collect();
                (name, cells)
            })
            .collect();
        // pandas' `to_string`: a numeric column without a formatter gets a space before its
        // header too.
        let headers: Vec<String> = MM_COLUMNS
            .iter()
            .map(|(_, h, kind)| match kind {
                'p' => format!(" {h}"),
                _ => h.to_string(),
            })
            .collect();
        let first = rows.iter().map(|(n, _)| n.len()).max().unwrap_or(7);
        let widths: Vec<usize> = headers
            .iter()
            .enumerate()
            .map(|(k, h)| {
                rows.iter()
                    .map(|(_, c)| c[k].len())
                    .fold(h.len(), usize::max)
            })
            .collect();
        let _ = writeln!(out, "motmetrics: {}", r.tracker);
        let _ = write!(out, "{:first$}", "");
        for (h, w) in headers.iter().zip(&widths) {
            let _ = write!(out, " {h:>w$}");
        }
        out.push('\n');
        for (name, cells) in &rows {
            let _ = write!(out, "{name:<first$}");
            for (c, w) in cells.iter().zip(&widths) {
                let _ = write!(out, " {c:>w$}");
            }
            out.push('\n');
        }
        out.push('\n');
    }
    out
}

fn mm_json_row(c: &MmCounts) -> Json {
    let mut o = Map::new();
    for (k, v, count) in c.summary() {
        o.insert(
            k.to_string(),
            if count { json!(v as i64) } else { json!(v) },
        );
    }
    Json::Object(o)
}

/// `{"sequences": {SEQ: {metric: value}}, "combined": {...}}` in motmetrics' metric names (several
/// trackers: `{"trackers": {NAME: ...}}`); ratios as fractions, counts as integers.
pub fn mm_json(results: &[MmTrackerResult]) -> String {
    let one = |r: &MmTrackerResult| {
        let mut seqs = Map::new();
        for (n, c) in &r.sequences {
            seqs.insert(n.clone(), mm_json_row(c));
        }
        json!({ "sequences": Json::Object(seqs), "combined": mm_json_row(&r.combined) })
    };
    let v = if results.len() == 1 {
        one(&results[0])
    } else {
        let mut t = Map::new();
        for r in results {
            t.insert(r.tracker.clone(), one(r));
        }
        json!({ "trackers": Json::Object(t) })
    };
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

/// One CSV row per tracker and sequence (`OVERALL` last), motmetrics' metric names as columns.
pub fn mm_csv(results: &[MmTrackerResult]) -> String {
    let names: Vec<&str> = MmCounts::default()
        .summary()
        .into_iter()
        .map(|x| x.0)
        .collect();
    let mut out = format!("tracker,seq,{}\n", names.join(","));
    for r in results {
        for (name, c) in mm_rows(r) {
            let cells: Vec<String> = c
                .summary()
                .into_iter()
                .map(|(_, v, count)| {
                    if count {
                        format!("{}", v as i64)
                    } else {
                        format!("{v}")
                    }
                })
                .collect();
            let _ = writeln!(out, "{},{},{}", r.tracker, name, cells.join(","));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::g5;

    #[test]
    fn python_g_format() {
        assert_eq!(g5(45.123456), "45.123");
        assert_eq!(g5(100.0), "100");
        assert_eq!(g5(0.0012345678), "0.0012346");
        assert_eq!(g5(0.0), "0");
        assert_eq!(g5(-3.5), "-3.5");
        assert_eq!(g5(123456.0), "1.2346e+05");
    }
}
