//! Exact agreement with TrackEval 1.3.0 (on numpy 2): every count and every ratio equal to the last
//! bit (the checked-in floats are Python's repr, parsed exactly), for five
//! trackers (gt fed back, a noisy gt, IoU, SORT, ByteTrack) on the 7 MOT17 train sequences and
//! PETS09-S2L1, over all frames and each half. The expectations were produced by
//! `scripts/reference/make_expectations.py` and are checked in, so this test needs no Python.

mod common;

use std::path::Path;

use serde_json::Value as Json;
use tnt_mot::eval::eval_records;
use tnt_mot::records::parse_tracks;
use tnt_mot::{Benchmark, EvalOptions, FrameSel, Metrics, Numbering, Value};

fn compare(
    what: &str,
    ours: &Metrics,
    want: &serde_json::Map<String, Json>,
    failures: &mut Vec<String>,
) {
    let summary = ours.summary();
    let arrays = ours.hota.arrays();
    for (key, expected) in want {
        if let Json::Array(list) = expected {
            let Some((_, arr)) = arrays.iter().find(|(n, _)| n == key) else {
                failures.push(format!("{what}: unknown array metric {key}"));
                continue;
            };
            for (a, e) in list.iter().enumerate() {
                let e = e.as_f64().unwrap_or(f64::NAN);
                let ok = arr[a] == e;
                if !ok {
                    failures.push(format!("{what}: {key}[{a}] = {} but TrackEval {e}", arr[a]));
                }
            }
            continue;
        }
        let Some((_, v)) = summary.iter().find(|(n, _)| n == key) else {
            failures.push(format!("{what}: metric {key} missing"));
            continue;
        };
        let e = expected.as_f64().unwrap_or(f64::NAN);
        let ok = match v {
            Value::Int(i) => *i as f64 == e,
            Value::Float(f) => *f == e,
        };
        if !ok {
            failures.push(format!("{what}: {key} = {} but TrackEval {e}", v.as_f64()));
        }
    }
}

#[test]
fn matches_trackeval_on_real_trackers() {
    let data = common::shared_data();
    let fx = common::fixtures();
    let expected: Json = serde_json::from_slice(
        &std::fs::read(fx.join("trackeval_expected.json"))
            .expect("trackeval_expected.json fixture"),
    )
    .expect("valid JSON");
    let roots = [
        ("MOT17", data.join("MOT17/train"), Benchmark::Mot17),
        ("MOT15", data.join("MOT15/train"), Benchmark::Mot15),
    ];
    let mut failures = Vec::new();
    let mut checked = 0usize;
    for (tracker, per_bench) in expected.as_object().expect("object") {
        for (bench_name, root, bench) in &roots {
            let Some(splits) = per_bench.get(*bench_name) else {
                continue;
            };
            let seqs = tnt_mot::discover(root, None).expect("sequences");
            let gts = tnt_mot::eval::load_all_gt(&seqs).expect("gt");
            let tracks: Vec<_> = gts
                .iter()
                .map(|g| {
                    let f = fx
                        .join("trackers")
                        .join(tracker)
                        .join(format!("{}.txt.gz", g.seq.name()));
                    parse_tracks(
                        &tnt_mot::records::read_file(&f).unwrap(),
                        &f,
                        Some(g.seq.info.seq_length),
                    )
                    .expect("tracker file parses")
                })
                .collect();
            for (split, want) in splits.as_object().expect("splits") {
                let sel = FrameSel::parse(split).expect("split name");
                let opts = EvalOptions {
                    benchmark: Some(*bench),
                    frames: sel,
                    numbering: Numbering::Original,
                    block_frames: None,
                    timeline: false,
                    breakdown: false,
                };
                let mut all = Vec::new();
                for (g, t) in gts.iter().zip(&tracks) {
                    let (a, b) = sel.resolve(g.seq.info.seq_length).unwrap();
                    let r = eval_records(g, t, Path::new("fixture"), &opts, a, b).expect("eval");
                    let w = &want["sequences"][g.seq.name()];
                    compare(
                        &format!("{tracker}/{split}/{}", g.seq.name()),
                        &r.metrics,
                        w.as_object().expect("seq metrics"),
                        &mut failures,
                    );
                    all.push(r.metrics);
                    checked += 1;
                }
                let combined = Metrics::combine(&all);
                compare(
                    &format!("{tracker}/{split}/COMBINED"),
                    &combined,
                    want["combined"].as_object().expect("combined"),
                    &mut failures,
                );
            }
        }
    }
    assert!(
        checked >= 5 * 3 * 8,
        "only {checked} sequence evaluations were checked"
    );
    assert!(
        failures.is_empty(),
        "{} disagreements with TrackEval:\n{}",
        failures.len(),
        failures
            .iter()
            .take(60)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// Hand-made sequences for the paths real trackers never take: ground truth that preprocessing
/// empties (consider=0 and a distractor-matched box), an empty tracker file, frames with gt but no
/// tracker boxes and the reverse (TrackEval keeps the previous-frame state across them), identity
/// switches, fragmentations and a non-pedestrian gt class. Expectations from TrackEval 1.3.0.
#[test]
fn matches_trackeval_on_edge_cases() {
    let dir = common::fixtures().join("edge");
    let want: Json =
        serde_json::from_slice(&std::fs::read(dir.join("expected.json")).unwrap()).unwrap();
    let seqs = tnt_mot::discover(&dir.join("gt"), None).unwrap();
    let gts = tnt_mot::eval::load_all_gt(&seqs).unwrap();
    let res = tnt_mot::evaluate(
        &gts,
        &[dir.join("trk/edge")],
        &EvalOptions::default(),
        &|| {},
    )
    .unwrap();
    let mut failures = Vec::new();
    for s in &res[0].sequences {
        compare(
            &s.name,
            &s.metrics,
            want["sequences"][&s.name].as_object().unwrap(),
            &mut failures,
        );
    }
    compare(
        "COMBINED",
        &res[0].combined,
        want["combined"].as_object().unwrap(),
        &mut failures,
    );
    assert_eq!(res[0].sequences.len(), 3);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
