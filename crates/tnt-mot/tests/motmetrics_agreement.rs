//! Agreement with py-motmetrics 1.4.0's `eval_motchallenge` (on numpy 1.26): every count and every
//! ratio equal to the last bit, MOTP's summation order included, for the five tracker fixtures on the 7 MOT17 train sequences and PETS09-S2L1 (all
//! frames), per sequence and overall. The expectations come from
//! `scripts/reference/motmetrics_expectations.py` and are checked in.

mod common;

use serde_json::Value as Json;
use tnt_mot::motmetrics::{eval_sequence, MmCounts};
use tnt_mot::records::{load_tracks, read_file};

#[test]
fn matches_py_motmetrics_on_real_trackers() {
    let data = common::shared_data();
    let want: Json = serde_json::from_slice(
        &read_file(&common::fixtures().join("motmetrics_expected.json")).unwrap(),
    )
    .unwrap();
    let mut failures = Vec::new();
    let mut checked = 0;
    for (tracker, benches) in want.as_object().unwrap() {
        for (bench, rows) in benches.as_object().unwrap() {
            let root = match bench.as_str() {
                "MOT17" => data.join("MOT17/train"),
                _ => data.join("MOT15/train"),
            };
            let seqs = tnt_mot::discover(&root, None).unwrap();
            let gts = tnt_mot::eval::load_all_gt(&seqs).unwrap();
            let mut all = Vec::new();
            for g in &gts {
                let name = g.seq.name();
                let Some(expected) = rows.get(name) else {
                    continue;
                };
                let file = common::fixtures()
                    .join("trackers")
                    .join(tracker)
                    .join(format!("{name}.txt.gz"));
                let tracks = load_tracks(&file, Some(g.seq.info.seq_length)).unwrap();
                let c = eval_sequence(&g.records, &tracks);
                compare(&format!("{tracker} {name}"), &c, expected, &mut failures);
                all.push(c);
                checked += 1;
            }
            let overall = MmCounts::combine(&all);
            compare(
                &format!("{tracker} {bench} OVERALL"),
                &overall,
                &rows["OVERALL"],
                &mut failures,
            );
        }
    }
    assert_eq!(checked, 5 * 8, "every fixture sequence checked");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn compare(what: &str, ours: &MmCounts, want: &Json, failures: &mut Vec<String>) {
    let want = want.as_object().unwrap();
    for (name, v, count) in ours.summary() {
        let Some(w) = want.get(name).and_then(Json::as_f64) else {
            failures.push(format!("{what}: {name} missing from the expectations"));
            continue;
        };
        let ok = if count {
            v == w
        } else {
            v == w || (v.is_nan() && w.is_nan())
        };
        if !ok {
            failures.push(format!("{what}: {name} = {v}, py-motmetrics {w}"));
        }
    }
}
