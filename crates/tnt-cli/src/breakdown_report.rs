//! `tnt eval --breakdown`: where each tracker's IDF1 is lost, as a table (all sequences summed)
//! and as JSON (also per sequence), from [`tnt_mot::metrics::breakdown`].

use std::fmt::Write as _;

use serde_json::{json, Map, Value as Json};
use tnt_mot::metrics::breakdown::{Breakdown, GtClass, TrackerClass, NEAR_FRAMES};
use tnt_mot::TrackerResult;

/// The row label of a gt class.
fn gt_label(c: GtClass) -> String {
    match c {
        GtClass::IdTrue => "identity-true (IDTP)".into(),
        GtClass::OtherIdentity => "covered under another tracker identity".into(),
        GtClass::NeverTracked => "missed, its identity never tracked".into(),
        GtClass::BeforeStartNear => {
            format!("missed, up to {NEAR_FRAMES} frames before its track starts")
        }
        GtClass::BeforeStartFar => "missed, further before its track starts".into(),
        GtClass::AfterEndNear => format!("missed, up to {NEAR_FRAMES} frames after its track ends"),
        GtClass::AfterEndFar => "missed, further after its track ends".into(),
        GtClass::InsideSpan => "missed, inside its track's span".into(),
    }
}

/// The row label of a tracker class.
fn tracker_label(c: TrackerClass) -> &'static str {
    match c {
        TrackerClass::IdTrue => "identity-true (IDTP)",
        TrackerClass::UnmatchedOnPerson => "of an identity matched to no one, on a person",
        TrackerClass::UnmatchedOnNoOne => "of an identity matched to no one, on no one",
        TrackerClass::MatchedOnOther => "of a matched identity, on another person",
        TrackerClass::MatchedOnNoOne => "of a matched identity, on no one",
    }
}

/// A tracker's sequences summed, `None` if it has no breakdown.
fn combined(r: &TrackerResult) -> Option<Breakdown> {
    let all: Vec<&Breakdown> = r
        .sequences
        .iter()
        .map(|s| s.breakdown.as_ref())
        .collect::<Option<_>>()?;
    Some(Breakdown::combine(all))
}

/// The tables of every tracker that has a breakdown.
pub fn table(results: &[TrackerResult]) -> String {
    let mut out = String::new();
    let label_w = 58;
    for r in results {
        let Some(b) = combined(r) else { continue };
        let det = b.detected.is_some();
        let gt_total: u64 = b.gt.iter().sum();
        let trk_total: u64 = b.tracker.iter().sum();
        let _ = write!(
            out,
            "{:<label_w$}{:>8}{:>9}{:>15}",
            format!(
                "Where IDF1 is lost: {} ({} sequence{})",
                r.tracker,
                r.sequences.len(),
                if r.sequences.len() == 1 { "" } else { "s" }
            ),
            "boxes",
            "share",
            "IDF1 if fixed"
        );
        if det {
            let _ = write!(out, "{:>18}", "with a detection");
        }
        out.push('\n');
        let idf1 = 100.0 * b.idf1();
        let row = |out: &mut String,
                   label: &str,
                   n: u64,
                   total: u64,
                   fixed: Option<f64>,
                   d: Option<u64>| {
            let share = 100.0 * n as f64 / total.max(1) as f64;
            let fixed = match fixed {
                Some(v) => format!("{:+.2}", 100.0 * v - idf1),
                None => format!("{idf1:.2}"),
            };
            let _ = write!(
                out,
                "  {label:<w$}{n:>8}{share:>8.2}%{fixed:>15}",
                w = label_w - 2
            );
            if let Some(d) = d {
                let _ = write!(out, "{d:>18}");
            }
            out.push('\n');
        };
        let _ = writeln!(out, "gt boxes ({gt_total})");
        for c in GtClass::ALL {
            let fixed = (c != GtClass::IdTrue).then(|| b.idf1_if_fixed(c));
            let d = b.detected.map(|d| d[c as usize]);
            row(&mut out, &gt_label(c), b.gt_count(c), gt_total, fixed, d);
        }
        let _ = writeln!(out, "tracker boxes ({trk_total})");
        for c in TrackerClass::ALL {
            let fixed = (c != TrackerClass::IdTrue).then(|| b.idf1_if_removed(c));
            row(
                &mut out,
                tracker_label(c),
                b.tracker_count(c),
                trk_total,
                fixed,
                None,
            );
        }
        out.push_str(
            "(IDF1 if fixed: the change in IDF1, x100, had every box of the row been identity-true\n\
             (gt rows; a missed box given a tracker box) or removed (tracker rows), all else kept.\n",
        );
        if det {
            out.push_str(
                "With a detection: the row's gt boxes that CLEAR's one-to-one matching gives a\n\
                 detection at IoU 0.5.)\n\n",
            );
        } else {
            out.push_str("Add --det det/det.txt to see which of them a detection covers.)\n\n");
        }
    }
    out
}

/// One breakdown as JSON: `{"gt": {class: boxes}, "tracker": {...}}`, and `"gt_detected"` when
/// detections were given.
fn one_json(b: &Breakdown) -> Json {
    let gt: Map<String, Json> = GtClass::ALL
        .iter()
        .map(|&c| (c.key().to_string(), json!(b.gt_count(c))))
        .collect();
    let tracker: Map<String, Json> = TrackerClass::ALL
        .iter()
        .map(|&c| (c.key().to_string(), json!(b.tracker_count(c))))
        .collect();
    let mut o = json!({ "gt": gt, "tracker": tracker });
    if let (Some(d), Some(m)) = (b.detected, o.as_object_mut()) {
        let det: Map<String, Json> = GtClass::ALL
            .iter()
            .map(|&c| (c.key().to_string(), json!(d[c as usize])))
            .collect();
        m.insert("gt_detected".into(), Json::Object(det));
    }
    o
}

/// A tracker's breakdown as JSON (per sequence and combined), `None` if it has none.
pub fn json(r: &TrackerResult) -> Option<Json> {
    let all = combined(r)?;
    let mut seqs = Map::new();
    for s in &r.sequences {
        seqs.insert(s.name.clone(), one_json(s.breakdown.as_ref()?));
    }
    Some(json!({
        "near_frames": NEAR_FRAMES,
        "sequences": Json::Object(seqs),
        "combined": one_json(&all),
    }))
}
