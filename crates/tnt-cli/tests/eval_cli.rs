//! `tnt eval` end to end: output formats, frame selections with both numberings, and clear errors.

mod common;

use common::{fixture_tracker, json_output, shared, tnt, tracker_dir};
use serde_json::Value;

fn json_of(args: &[&str]) -> Value {
    json_output(tnt().args(args).args(["--format", "json"]))
}

/// `tnt eval --gt <gt> --tracker <tracker>`, to which a test adds options.
fn eval(gt: &std::path::Path, tracker: &std::path::Path) -> assert_cmd::Command {
    let mut c = tnt();
    c.args(["eval", "--gt"])
        .arg(gt)
        .arg("--tracker")
        .arg(tracker);
    c
}

/// Keeps the lines of frames a..=b, renumbered so that a becomes 1.
fn renumber(text: &[u8], a: u32, b: u32) -> String {
    String::from_utf8_lossy(text)
        .lines()
        .filter_map(|l| {
            let (f, rest) = l.split_once(',')?;
            let f: u32 = f.parse().ok()?;
            (f >= a && f <= b).then(|| format!("{},{rest}\n", f - a + 1))
        })
        .collect()
}

#[test]
fn json_shape_and_both_numberings_of_second_half() {
    let seq = shared().join("MOT15/train/PETS09-S2L1");
    let dir = tempfile::tempdir().unwrap();
    let text = fixture_tracker("sort", "PETS09-S2L1");
    let orig = tracker_dir(dir.path(), "orig", "PETS09-S2L1", &text);
    let renum = tracker_dir(
        dir.path(),
        "renum",
        "PETS09-S2L1",
        renumber(&text, 398, 795),
    );

    let s = seq.to_str().unwrap();
    let a = json_of(&[
        "eval",
        "--gt",
        s,
        "--tracker",
        orig.to_str().unwrap(),
        "--frames",
        "second-half",
    ]);
    let b = json_of(&[
        "eval",
        "--gt",
        s,
        "--tracker",
        renum.to_str().unwrap(),
        "--frames",
        "second-half",
    ]);
    assert_eq!(a, b, "original and renumbered files must score the same");
    let c = &a["combined"];
    assert!(c["HOTA"].as_f64().unwrap() > 0.3 && c["HOTA"].as_f64().unwrap() < 1.0);
    assert!(c["IDSW"].is_i64() && c["CLR_TP"].is_i64());
    assert_eq!(c["CLR_Frames"].as_i64().unwrap(), 398);
    assert_eq!(a["sequences"]["PETS09-S2L1"], a["combined"]);
    let all = json_of(&["eval", "--gt", s, "--tracker", orig.to_str().unwrap()]);
    assert_eq!(all["combined"]["CLR_Frames"].as_i64().unwrap(), 795);
    assert_ne!(all["combined"]["CLR_TP"], a["combined"]["CLR_TP"]);
}

#[test]
fn table_csv_and_atomic_out_file() {
    let seq = shared().join("MOT15/train/PETS09-S2L1");
    let dir = tempfile::tempdir().unwrap();
    let t = tracker_dir(
        dir.path(),
        "iou",
        "PETS09-S2L1",
        fixture_tracker("iou", "PETS09-S2L1"),
    );
    let out = eval(&seq, &t).output().unwrap();
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(table.contains("HOTA: iou-pedestrian"), "{table}");
    assert!(table.contains("COMBINED"));
    let csv = dir.path().join("res/metrics.csv");
    tnt()
        .args(["eval", "--format", "csv", "--gt"])
        .arg(&seq)
        .arg("--tracker")
        .arg(&t)
        .arg("--out")
        .arg(&csv)
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("tracker,seq,HOTA,DetA,AssA"));
    assert!(lines.next().unwrap().starts_with("iou,PETS09-S2L1,"));
    assert!(lines.next().unwrap().starts_with("iou,COMBINED,"));
    assert_eq!(std::fs::read_dir(csv.parent().unwrap()).unwrap().count(), 1);

    // --plot: one SVG with three curves (HOTA, DetA, AssA against alpha) and one point per tracker.
    let sort = tracker_dir(
        dir.path(),
        "sort",
        "PETS09-S2L1",
        fixture_tracker("sort", "PETS09-S2L1"),
    );
    let svg = dir.path().join("plots/pets.svg");
    eval(&seq, &t)
        .arg("--tracker")
        .arg(&sort)
        .arg("--plot")
        .arg(&svg)
        .assert()
        .success();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
    assert_eq!(text.matches("<circle").count(), 2);
    // 3 curves per tracker plus the 7 HOTA iso-lines.
    assert_eq!(text.matches("<polyline").count(), 3 * 2 + 7);
    assert!(text.contains(">iou<") && text.contains(">sort<"));
    // The legend carries each tracker's HOTA as `tnt eval` computes it.
    let hota = json_of(&[
        "eval",
        "--gt",
        seq.to_str().unwrap(),
        "--tracker",
        sort.to_str().unwrap(),
    ])["combined"]["HOTA"]
        .as_f64()
        .unwrap();
    assert!(
        text.contains(&format!("HOTA {:.2}", 100.0 * hota)),
        "{hota}"
    );
    // A --plot or --out that names a folder is refused before scoring, and nothing is written.
    for flag in ["--plot", "--out"] {
        let err = common::failure_stderr(eval(&seq, &t).arg(flag).arg(dir.path()));
        assert!(err.contains("is a folder, expected a file name"), "{err}");
    }
}

#[test]
fn bad_input_is_a_clear_error_not_a_panic() {
    let seq = shared().join("MOT15/train/PETS09-S2L1");
    let dir = tempfile::tempdir().unwrap();
    let t = tracker_dir(
        dir.path(),
        "bad",
        "PETS09-S2L1",
        "1,1,10,10,5,5,1,-1,-1,-1\n2,1,10,10,five,5,1,-1,-1,-1\n",
    );
    let out = eval(&seq, &t).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("PETS09-S2L1.txt:2: column 5 (w): `five` is not a number"),
        "{err}"
    );
    assert!(!err.contains("panicked"));

    std::fs::write(t.join("PETS09-S2L1.txt"), "900,1,10,10,5,5,1,-1,-1,-1\n").unwrap();
    let out = eval(&seq, &t).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("frame 900 is outside 1..=795"));

    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = eval(&seq, &empty).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("no result for sequence PETS09-S2L1"));

    let out = tnt()
        .args(["eval", "--gt", "/nonexistent", "--tracker"])
        .arg(&t)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent"));
}

#[test]
fn empty_tracker_file_scores_zero() {
    let seq = shared().join("MOT15/train/PETS09-S2L1");
    let dir = tempfile::tempdir().unwrap();
    let t = tracker_dir(dir.path(), "none", "PETS09-S2L1", "");
    let v = json_of(&[
        "eval",
        "--gt",
        seq.to_str().unwrap(),
        "--tracker",
        t.to_str().unwrap(),
    ]);
    assert_eq!(v["combined"]["CLR_TP"].as_i64(), Some(0));
    assert_eq!(v["combined"]["HOTA"].as_f64(), Some(0.0));
    assert!(v["combined"]["CLR_FN"].as_i64().unwrap() > 4000);
}

#[test]
fn a_gt_file_and_a_tracker_file_score_one_sequence() {
    let seq = shared().join("MOT15/train/PETS09-S2L1");
    let dir = tempfile::tempdir().unwrap();
    let t = tracker_dir(
        dir.path(),
        "sort",
        "PETS09-S2L1",
        fixture_tracker("sort", "PETS09-S2L1"),
    );
    let file = t.join("PETS09-S2L1.txt");
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let folders = json_of(&["eval", "--gt", &s(&seq), "--tracker", &s(&t)]);
    let files = json_of(&[
        "eval",
        "--gt",
        &s(&seq.join("gt/gt.txt")),
        "--tracker",
        &s(&file),
    ]);
    assert!(folders["combined"]["HOTA"].as_f64().unwrap() > 0.2);
    assert_eq!(files["combined"], folders["combined"]);
    // A file is one sequence's result; a gt file must sit in gt/ of a sequence folder.
    let err = common::failure_stderr(
        eval(&shared().join("MOT17/train"), &file).args(["--format", "json"]),
    );
    assert!(
        err.contains("holds one sequence's result, but 7 sequences"),
        "{err}"
    );
    let err = common::failure_stderr(&mut eval(&seq.join("det/det.txt"), &t));
    assert!(
        err.contains("must be gt/gt.txt in a sequence folder"),
        "{err}"
    );
}

#[test]
fn trackeval_files_are_written_as_trackeval_writes_them() {
    // The fixtures are TrackEval 1.3.0's own files (scripts/reference/trackeval_files.py).
    let want = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tnt-mot/tests/data/trackeval_files");
    let fixtures =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tnt-mot/tests/data/trackers");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    for (gt, frames, tracker, name) in [
        ("MOT17/train", "all", "sort", "MOT17-all-sort"),
        (
            "MOT15/train/PETS09-S2L1",
            "second-half",
            "bytetrack",
            "MOT15-second-half-bytetrack",
        ),
    ] {
        eval(&shared().join(gt), &fixtures.join(tracker))
            .args(["--frames", frames, "--format", "csv", "--trackeval-out"])
            .arg(&out)
            .assert()
            .success();
        let read = |p: std::path::PathBuf| std::fs::read_to_string(&p).unwrap();
        // Both files are TrackEval's byte for byte, every float's last bit included.
        for file in ["pedestrian_summary.txt", "pedestrian_detailed.csv"] {
            assert_eq!(
                read(out.join(tracker).join(file)),
                read(want.join(name).join(file)),
                "{name} {file}"
            );
        }
    }
    // One tracker given twice is refused, naming both arguments.
    let err = common::failure_stderr(
        eval(&shared().join("MOT17/train"), &fixtures.join("sort"))
            .arg("--tracker")
            .arg(fixtures.join("../trackers/sort/"))
            .arg("--trackeval-out")
            .arg(&out),
    );
    assert!(
        err.contains("are one tracker; give each result once"),
        "{err}"
    );
    assert!(err.contains("trackers/sort/"), "{err}");
}

#[test]
fn trackers_of_one_folder_name_are_told_apart_by_their_parents() {
    // Two runs that both wrote `out/`: every report names them by their parent folders, and their
    // files go to two folders, where the table once showed two rows named `out` and JSON kept one.
    let fixtures =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tnt-mot/tests/data/trackers");
    let dir = tempfile::tempdir().unwrap();
    let copy = |from: &str, to: &std::path::Path| {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(fixtures.join(from)).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    };
    let (a, b) = (dir.path().join("runA/out"), dir.path().join("runB/out"));
    copy("sort", &a);
    copy("bytetrack", &b);
    let gt = shared().join("MOT15/train/PETS09-S2L1");
    let json = |t: &[&std::path::Path]| -> Value {
        let mut c = eval(&gt, t[0]);
        for u in &t[1..] {
            c.arg("--tracker").arg(u);
        }
        serde_json::from_slice(
            &c.args(["--format", "json"])
                .assert()
                .success()
                .get_output()
                .stdout,
        )
        .unwrap()
    };
    let both = json(&[&a, &b]);
    let sort = json(&[&fixtures.join("sort")]);
    let byte = json(&[&fixtures.join("bytetrack")]);
    assert_eq!(both["trackers"]["runA/out"], sort, "{both}");
    assert_eq!(both["trackers"]["runB/out"], byte, "{both}");
    assert_ne!(sort, byte);
    // Names grow only as far as they must: a third tracker named `x` stays `x`.
    let c = dir.path().join("x");
    copy("sort", &c);
    let three = json(&[&a, &b, &c])["trackers"].clone();
    assert!(
        three.get("runA/out").is_some() && three.get("x").is_some(),
        "{three}"
    );
    // The table's rows, TrackEval's files and the timelines take the names too.
    let out = dir.path().join("files");
    let pics = dir.path().join("pics");
    let table = eval(&gt, &a)
        .arg("--tracker")
        .arg(&b)
        .arg("--trackeval-out")
        .arg(&out)
        .arg("--timeline")
        .arg(&pics)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let table = String::from_utf8(table).unwrap();
    assert!(
        table.contains("runA/out") && table.contains("runB/out"),
        "{table}"
    );
    for t in ["runA_out", "runB_out"] {
        assert!(out.join(t).join("pedestrian_summary.txt").is_file(), "{t}");
        assert!(pics.join(t).join("PETS09-S2L1.svg").is_file(), "{t}");
    }
    assert!(pics.join("runB_out-vs-runA_out/PETS09-S2L1.svg").is_file());
    let index = std::fs::read_to_string(pics.join("index.html")).unwrap();
    assert!(index.contains("runB/out against runA/out"), "{index}");
}

#[test]
fn the_motmetrics_protocol_gives_py_motmetrics_numbers() {
    // The expectations are py-motmetrics 1.4.0's own (scripts/reference/motmetrics_expectations.py).
    let want: Value = serde_json::from_slice(
        &std::fs::read(
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../tnt-mot/tests/data/motmetrics_expected.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let fixtures = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tnt-mot/tests/data/trackers/bytetrack");
    let gt = shared().join("MOT15/train/PETS09-S2L1");
    let ours =
        json_output(eval(&gt, &fixtures).args(["--protocol", "motmetrics", "--format", "json"]));
    let expected = &want["bytetrack"]["MOT15"]["OVERALL"];
    for key in [
        "num_switches",
        "num_fragmentations",
        "num_misses",
        "idtp",
        "mostly_tracked",
    ] {
        assert_eq!(ours["combined"][key], expected[key], "{key}");
    }
    for key in ["idf1", "mota", "motp"] {
        let (a, b) = (
            ours["combined"][key].as_f64().unwrap(),
            expected[key].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-9, "{key}: {a} against {b}");
    }
    // The table has motmetrics' MOTChallenge headers and an OVERALL row.
    let table = eval(&gt, &fixtures)
        .args(["--protocol", "motmetrics"])
        .output()
        .unwrap();
    let table = String::from_utf8_lossy(&table.stdout);
    assert!(
        table.contains("IDF1") && table.contains("IDt") && table.contains("OVERALL"),
        "{table}"
    );
    // A frame selection works as for TrackEval's protocol; HOTA's options are refused.
    let half = json_output(eval(&gt, &fixtures).args([
        "--protocol",
        "motmetrics",
        "--format",
        "json",
        "--frames",
        "second-half",
    ]));
    assert!(
        half["combined"]["num_objects"].as_i64().unwrap()
            < ours["combined"]["num_objects"].as_i64().unwrap()
    );
    // An empty result: precision is 0 / 0, shown as py-motmetrics shows it (NaN, JSON null).
    let dir = tempfile::tempdir().unwrap();
    let empty = tracker_dir(dir.path(), "empty", "PETS09-S2L1", "");
    let table = common::success_stdout(eval(&gt, &empty).args(["--protocol", "motmetrics"]));
    assert!(table.contains(" 0.0% NaN 0.0%"), "{table}");
    let err = common::failure_stderr(eval(&gt, &fixtures).args([
        "--protocol",
        "motmetrics",
        "--per-alpha",
    ]));
    assert!(err.contains("belong to the TrackEval protocol"), "{err}");
}

#[test]
fn the_motmetrics_table_is_the_one_eval_motchallenge_prints() {
    // The tables were printed by py-motmetrics 1.4.0 itself (render_summary with its formatters and
    // MOTChallenge names: scripts/reference/motmetrics_expectations.py); `tnt` adds one title line
    // per tracker and a blank line after each table.
    let data = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tnt-mot/tests/data");
    for tracker in ["iou", "sort", "bytetrack", "gt", "noisy"] {
        for (bench, gt) in [
            ("MOT17", shared().join("MOT17/train")),
            ("MOT15", shared().join("MOT15/train/PETS09-S2L1")),
        ] {
            let want = std::fs::read_to_string(
                data.join("motmetrics_tables")
                    .join(format!("{tracker}-{bench}.txt")),
            )
            .unwrap();
            let out = eval(&gt, &data.join("trackers").join(tracker))
                .args(["--protocol", "motmetrics"])
                .output()
                .unwrap();
            assert!(out.status.success(), "{tracker} {bench}");
            let got = String::from_utf8(out.stdout).unwrap();
            let title = format!("motmetrics: {tracker}\n");
            let table = got
                .strip_prefix(&title)
                .and_then(|t| t.strip_suffix('\n'))
                .unwrap_or_else(|| panic!("{tracker} {bench}: {got}"));
            assert_eq!(table, want, "{tracker} {bench}");
        }
    }
}

#[test]
fn bootstrap_intervals_are_paired_in_json_and_table() {
    let seq = shared().join("MOT15/train/PETS09-S2L1");
    let dir = tempfile::tempdir().unwrap();
    let sort = fixture_tracker("sort", "PETS09-S2L1");
    let a = tracker_dir(dir.path(), "a", "PETS09-S2L1", &sort);
    let b = tracker_dir(dir.path(), "b", "PETS09-S2L1", &sort);
    let byte = tracker_dir(
        dir.path(),
        "byte",
        "PETS09-S2L1",
        fixture_tracker("bytetrack", "PETS09-S2L1"),
    );
    let run = |format: &str| {
        let mut c = eval(&seq, &a);
        c.arg("--tracker").arg(&b).arg("--tracker").arg(&byte);
        c.args([
            "--bootstrap",
            "300",
            "--block-frames",
            "80",
            "--format",
            format,
        ]);
        c
    };
    let j = json_output(&mut run("json"));
    let bs = &j["bootstrap"];
    assert_eq!(bs["resamples"], 300);
    assert_eq!(bs["block_frames"], 80);
    assert_eq!(bs["blocks"], 10, "795 frames in blocks of 80: {bs}");
    assert_eq!(bs["reference"], "a");
    for m in ["HOTA", "IDF1", "MOTA"] {
        let (ta, tb, tc) = (
            &bs["trackers"]["a"][m],
            &bs["trackers"]["b"][m],
            &bs["trackers"]["byte"][m],
        );
        assert_eq!(ta["value"], j["trackers"]["a"]["combined"][m], "{m}");
        let f = |v: &Value, k: &str| v[k].as_f64().unwrap();
        assert!(
            f(ta, "lo") < f(ta, "value") && f(ta, "value") < f(ta, "hi"),
            "{m}: {ta}"
        );
        // The same result twice differs by exactly zero in every resample.
        assert_eq!((f(tb, "diff_lo"), f(tb, "diff_hi")), (0.0, 0.0), "{m}");
        let d = f(tc, "value") - f(ta, "value");
        assert!((f(tc, "diff") - d).abs() < 1e-12, "{m}");
        assert!(f(tc, "diff_lo") <= d && d <= f(tc, "diff_hi"), "{m}: {tc}");
    }
    let t = String::from_utf8(run("table").assert().success().get_output().stdout.clone()).unwrap();
    assert!(
        t.contains("bootstrap: 300 resamples of 80-frame blocks"),
        "{t}"
    );
    assert!(t.contains("difference from a (share of resamples"), "{t}");
    // CSV: the intervals' columns, filled on each tracker's COMBINED row only.
    let csv = String::from_utf8(run("csv").assert().success().get_output().stdout.clone()).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let col = |name: &str| rows[0].iter().position(|c| *c == name).unwrap();
    assert_eq!(rows[0].len(), col("Frames") + 1 + 18, "{:?}", rows[0]);
    for r in &rows[1..] {
        let lo = r[col("IDF1_lo")];
        assert_eq!(lo.is_empty(), r[1] != "COMBINED", "{r:?}");
        if r[0] == "byte" && r[1] == "COMBINED" {
            let f = |c: &str| r[col(c)].parse::<f64>().unwrap();
            assert_eq!(
                f("IDF1_lo"),
                bs["trackers"]["byte"]["IDF1"]["lo"].as_f64().unwrap()
            );
            assert!(
                (f("dIDF1") - (f("IDF1") - bs["trackers"]["a"]["IDF1"]["value"].as_f64().unwrap()))
                    .abs()
                    < 1e-12
            );
        }
    }
    let e = |args: &[&str]| {
        let out = eval(&seq, &a).args(args).assert().failure();
        String::from_utf8_lossy(&out.get_output().stderr).into_owned()
    };
    assert!(e(&["--block-frames", "50"]).contains("belong to --bootstrap"));
    assert!(e(&["--resample", "sequences"]).contains("belong to --bootstrap"));
    let whole = ["--bootstrap", "10", "--resample", "sequences"];
    assert!(e(&[&whole[..], &["--block-frames", "50"]].concat()).contains("--resample blocks"));
    // One sequence redrawn whole is always itself: the intervals close on the values.
    let j = json_output(eval(&seq, &a).args(whole).args(["--format", "json"]));
    let h = &j["bootstrap"]["trackers"]["a"]["HOTA"];
    assert_eq!(j["bootstrap"]["resample"], "sequences");
    assert_eq!((&h["lo"], &h["hi"]), (&h["value"], &h["value"]), "{h}");
    assert!(e(&["--bootstrap", "10", "--protocol", "motmetrics"]).contains("TrackEval protocol"));
    assert!(e(&["--bootstrap", "0"]).contains("in 1..=100000"));
    assert!(e(&["--bootstrap", "100001"]).contains("in 1..=100000"));
    assert!(e(&["--bootstrap", "10", "--level", "1"]).contains("(0, 1)"));
}

#[test]
fn identity_timelines_count_what_the_metrics_count() {
    let fixtures =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tnt-mot/tests/data/trackers");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("timelines");
    let v = json_output(
        eval(&shared().join("MOT17/train"), &fixtures.join("sort"))
            .arg("--tracker")
            .arg(fixtures.join("bytetrack"))
            .args([
                "--seqs",
                "MOT17-09-FRCNN,MOT17-13-FRCNN",
                "--frames",
                "second-half",
            ])
            .args(["--format", "json", "--timeline"])
            .arg(&out),
    );
    // The number after `label` in a picture's legend.
    fn count(svg: &str, label: &str) -> i64 {
        let at = svg.find(label).unwrap_or_else(|| panic!("{label}: {svg}")) + label.len();
        svg[at..].split('<').next().unwrap().trim().parse().unwrap()
    }
    for seq in ["MOT17-09-FRCNN", "MOT17-13-FRCNN"] {
        let m = |tracker: &str, metric: &str| -> i64 {
            v["trackers"][tracker]["sequences"][seq][metric]
                .as_i64()
                .unwrap()
        };
        for tracker in ["sort", "bytetrack"] {
            let svg =
                std::fs::read_to_string(out.join(tracker).join(format!("{seq}.svg"))).unwrap();
            assert!(
                svg.starts_with("<svg") && svg.ends_with("</svg>\n"),
                "{svg}"
            );
            let count = |label| count(&svg, label);
            assert_eq!(count("identity kept (IDTP):"), m(tracker, "IDTP"), "{seq}");
            assert_eq!(count("identity switch:"), m(tracker, "IDSW"), "{seq}");
            let boxes = count("identity kept (IDTP):")
                + count("covered under another identity:")
                + count("missed:");
            assert_eq!(boxes, m(tracker, "IDTP") + m(tracker, "IDFN"));
            let idf1 = v["trackers"][tracker]["sequences"][seq]["IDF1"]
                .as_f64()
                .unwrap();
            let idf1 = format!("IDF1 {:.2}", 100.0 * idf1);
            assert!(svg.contains(&idf1), "{idf1}: {svg}");
            // The axis is in the sequence's own frame numbers: MOT17-09 has 525 frames, its
            // second half starts at 263.
            if seq == "MOT17-09-FRCNN" {
                assert!(
                    svg.contains(">263</text>") && svg.contains(">525</text>"),
                    "{svg}"
                );
            }
        }
        // The second tracker against the first: what it gains less what it loses is its IDTP
        // less the first's, and likewise for the switches.
        let svg = std::fs::read_to_string(out.join("bytetrack-vs-sort").join(format!("{seq}.svg")))
            .unwrap();
        let count = |label| count(&svg, label);
        assert_eq!(
            count("kept by bytetrack only:") - count("kept by sort only:"),
            m("bytetrack", "IDTP") - m("sort", "IDTP"),
            "{seq}"
        );
        assert_eq!(
            count("kept by both:") + count("kept by sort only:"),
            m("sort", "IDTP")
        );
        assert_eq!(
            count("kept by both:")
                + count("kept by sort only:")
                + count("kept by bytetrack only:")
                + count("kept by neither:"),
            m("sort", "IDTP") + m("sort", "IDFN")
        );
        assert_eq!(
            count("switch in bytetrack only:") - count("switch in sort only:"),
            m("bytetrack", "IDSW") - m("sort", "IDSW"),
            "{seq}"
        );
        assert!(count("kept by bytetrack only:") > 0 && count("kept by sort only:") > 0);
    }
    // The index page links every picture.
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    for seq in ["MOT17-09-FRCNN", "MOT17-13-FRCNN"] {
        for sub in ["sort", "bytetrack", "bytetrack-vs-sort"] {
            assert!(
                index.contains(&format!(r#"<img src="{sub}/{seq}.svg""#)),
                "{sub}/{seq}: {index}"
            );
        }
    }
    // A tracker named like a comparison's folder is refused before anything is written.
    let clash = dir.path().join("bytetrack-vs-sort");
    std::fs::create_dir(&clash).unwrap();
    for f in std::fs::read_dir(fixtures.join("sort")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, clash.join(f.file_name().unwrap())).unwrap();
    }
    let pics = dir.path().join("clash");
    let err = common::failure_stderr(
        eval(&shared().join("MOT17/train"), &fixtures.join("sort"))
            .arg("--tracker")
            .arg(fixtures.join("bytetrack"))
            .arg("--tracker")
            .arg(&clash)
            .args(["--seqs", "MOT17-09-FRCNN", "--timeline"])
            .arg(&pics),
    );
    assert!(
        err.contains("a tracker is named bytetrack-vs-sort"),
        "{err}"
    );
    assert!(!pics.exists());
    // py-motmetrics' protocol has no such matching: refused.
    let err = common::failure_stderr(
        eval(&shared().join("MOT17/train"), &fixtures.join("sort"))
            .args(["--protocol", "motmetrics", "--timeline"])
            .arg(&out),
    );
    assert!(err.contains("--timeline"), "{err}");
}

#[test]
fn breakdown_classes_add_up_to_the_metrics() {
    let fixtures =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tnt-mot/tests/data/trackers");
    let run = |format: &str| {
        let mut c = eval(&shared().join("MOT17/train"), &fixtures.join("sort"));
        c.arg("--tracker")
            .arg(fixtures.join("bytetrack"))
            .args(["--seqs", "MOT17-09-FRCNN,MOT17-13-FRCNN"])
            .args([
                "--frames",
                "second-half",
                "--breakdown",
                "--det",
                "det/det.txt",
            ])
            .args(["--format", format]);
        c
    };
    let v = json_output(&mut run("json"));
    for tracker in ["sort", "bytetrack"] {
        let t = &v["trackers"][tracker];
        let b = &t["breakdown"];
        assert_eq!(b["near_frames"], 15);
        let mut seqs: Vec<&str> = t["sequences"]
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        seqs.push("COMBINED");
        for seq in seqs {
            let (m, b) = if seq == "COMBINED" {
                (&t["combined"], &b["combined"])
            } else {
                (&t["sequences"][seq], &b["sequences"][seq])
            };
            let sum = |side: &str| -> i64 {
                b[side]
                    .as_object()
                    .unwrap()
                    .values()
                    .map(|x| x.as_i64().unwrap())
                    .sum()
            };
            let int = |k: &str| m[k].as_i64().unwrap();
            assert_eq!(sum("gt"), int("GT_Dets"), "{tracker} {seq}");
            assert_eq!(sum("tracker"), int("Dets"), "{tracker} {seq}");
            assert_eq!(b["gt"]["identity_true"].as_i64(), Some(int("IDTP")));
            assert_eq!(b["tracker"]["identity_true"].as_i64(), Some(int("IDTP")));
            // The missed classes hold boxes that CLEAR leaves unmatched: at most its FN (an
            // identity-true box can be unmatched too, where CLEAR gives its tracker box to
            // another gt box).
            let missed = sum("gt")
                - b["gt"]["identity_true"].as_i64().unwrap()
                - b["gt"]["other_identity"].as_i64().unwrap();
            assert!(missed > 0 && missed <= int("CLR_FN"), "{tracker} {seq}");
            for (k, n) in b["gt_detected"].as_object().unwrap() {
                let d = n.as_i64().unwrap();
                assert!(d <= b["gt"][k].as_i64().unwrap(), "{k}");
            }
            assert!(b["gt_detected"]["identity_true"].as_i64().unwrap() > 0);
        }
    }
    // The table: both trackers, with the detections' column and the IDF1 on the IDTP rows.
    let text =
        String::from_utf8(run("table").assert().success().get_output().stdout.clone()).unwrap();
    for tracker in ["sort", "bytetrack"] {
        assert!(
            text.contains(&format!("Where IDF1 is lost: {tracker} (2 sequences)")),
            "{text}"
        );
    }
    let idf1 = v["trackers"]["sort"]["combined"]["IDF1"].as_f64().unwrap();
    assert!(text.contains(&format!("{:.2}", 100.0 * idf1)), "{text}");
    assert!(
        text.contains("with a detection") && text.contains("missed, its identity never tracked")
    );
    // CSV has no place for it, and --det needs --breakdown.
    let err = common::failure_stderr(&mut run("csv"));
    assert!(err.contains("--breakdown") && err.contains("CSV"), "{err}");
    let err = common::failure_stderr(
        eval(&shared().join("MOT17/train"), &fixtures.join("sort")).args(["--det", "det/det.txt"]),
    );
    assert!(err.contains("--breakdown"), "{err}");
}
