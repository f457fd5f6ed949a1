//! `tnt tune` end to end: its scores are those of `tnt train`, `tnt track` and `tnt eval` run by
//! hand, leave one sequence out; its best settings file tracks as it scored; its occluded copies
//! score as `tnt synth occlude`'s files track; bad grids are named.

mod common;

use std::path::Path;

use common::{failure_stderr, json_output, shared, success_stdout, tnt};

const SEQS: [&str; 3] = ["MOT17-02-FRCNN", "MOT17-09-FRCNN", "MOT17-11-FRCNN"];

/// HOTA, IDF1, MOTA (percent, two decimals as printed) and IDSW of the table row whose grid
/// values are `values` (the row's leading cells).
fn row(stdout: &str, values: &[&str]) -> [String; 4] {
    let line = stdout
        .lines()
        .find(|l| {
            let cells: Vec<&str> = l.split_whitespace().collect();
            cells.len() == values.len() + 4 && cells[..values.len()] == *values
        })
        .unwrap_or_else(|| panic!("no row {values:?} in\n{stdout}"));
    let cells: Vec<String> = line.split_whitespace().map(String::from).collect();
    let n = cells.len();
    [
        cells[n - 4].clone(),
        cells[n - 3].clone(),
        cells[n - 2].clone(),
        cells[n - 1].clone(),
    ]
}

/// HOTA, IDF1, MOTA (percent, two decimals, as the table prints them) and IDSW from the CSV
/// row starting with `prefix`, its four columns from `from` on.
fn csv_cells(csv: &str, prefix: &str, from: usize) -> [String; 4] {
    let line = csv
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no row {prefix} in\n{csv}"));
    let c: Vec<&str> = line.split(',').collect();
    let pct = |v: &str| format!("{:.2}", 100.0 * v.parse::<f64>().unwrap());
    [
        pct(c[from]),
        pct(c[from + 1]),
        pct(c[from + 2]),
        c[from + 3].to_string(),
    ]
}

/// The same four numbers from `tnt eval --format json` of `trk` on the first halves of SEQS.
fn eval_row(root: &Path, trk: &Path) -> [String; 4] {
    eval_all(root, Some(&SEQS.join(",")), trk)
}

/// The same four numbers for `trk` on the first halves of `seqs` (all under `root` if `None`).
fn eval_all(root: &Path, seqs: Option<&str>, trk: &Path) -> [String; 4] {
    let mut cmd = tnt();
    cmd.args(["eval", "--format", "json", "--frames", "first-half"]);
    if let Some(s) = seqs {
        cmd.args(["--seqs", s]);
    }
    let v = json_output(cmd.arg("--gt").arg(root).arg("--tracker").arg(trk));
    let c = &v["combined"];
    let pct = |k: &str| format!("{:.2}", 100.0 * c[k].as_f64().unwrap());
    [
        pct("HOTA"),
        pct("IDF1"),
        pct("MOTA"),
        c["IDSW"].as_i64().unwrap().to_string(),
    ]
}

#[test]
fn leave_one_sequence_out_scores_what_train_track_and_eval_score_by_hand() {
    let root = shared().join("MOT17/train");
    let dir = tempfile::tempdir().unwrap();
    let out = success_stdout(
        tnt()
            .arg("tune")
            .arg(&root)
            .args(["--seqs", &SEQS.join(","), "--refit"])
            .args(["--train-set", "ego_motion=false", "--grid", "hold=0,15"]),
    );
    assert!(out.contains("leave one sequence out"), "{out}");
    // By hand, for the point hold = 15: fit on two first halves, track the third.
    let trk = dir.path().join("by-hand");
    for held in SEQS {
        let model = dir.path().join(format!("{held}.toml"));
        let mut train = tnt();
        train.arg("train");
        for s in SEQS.iter().filter(|&&s| s != held) {
            train.arg(root.join(s));
        }
        train
            .args(["--arch", "linear", "--edge-rounds", "1", "--seed", "0"])
            .args(["--set", "ego_motion=false", "--set", "hold=15", "--out"])
            .arg(&model)
            .assert()
            .success();
        tnt()
            .arg("track")
            .arg(&root)
            .args(["--seqs", held, "--frames", "first-half", "--set", "hold=15"])
            .arg("--model")
            .arg(&model)
            .arg("--out")
            .arg(&trk)
            .assert()
            .success();
    }
    assert_eq!(row(&out, &["15"]), eval_row(&root, &trk));
    // The CSV holds the same numbers, every sequence's row and each point's COMBINED row.
    let csv = success_stdout(
        tnt()
            .arg("tune")
            .arg(&root)
            .args(["--seqs", &SEQS.join(","), "--refit", "--format", "csv"])
            .args(["--train-set", "ego_motion=false", "--grid", "hold=0,15"]),
    );
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "seq,hold,HOTA,IDF1,MOTA,IDSW");
    assert_eq!(lines.len(), 1 + 2 * (SEQS.len() + 1), "{csv}");
    assert_eq!(csv_cells(&csv, "COMBINED,15,", 2), row(&out, &["15"]));
    // The hold changes the score, so the two rows are two points.
    assert_ne!(row(&out, &["0"]), row(&out, &["15"]));
}

#[test]
fn the_best_settings_file_tracks_as_its_point_scored() {
    let root = shared().join("MOT17/train");
    let dir = tempfile::tempdir().unwrap();
    let best = dir.path().join("best.toml");
    let seqs = SEQS.join(",");
    let out = success_stdout(
        tnt()
            .arg("tune")
            .arg(&root)
            .args(["--seqs", &seqs, "--preset", "mot17", "--rank", "idf1"])
            .args(["--set", "extend=3", "--grid", "max_gap=45,90"])
            .arg("--out")
            .arg(&best),
    );
    let text = std::fs::read_to_string(&best).unwrap();
    assert!(
        text.contains("--preset mot17") && text.contains("extend = 3"),
        "{text}"
    );
    let gap = if text.contains("max_gap = 45") {
        "45"
    } else {
        "90"
    };
    assert!(
        out.contains(&format!("best by IDF1: max_gap = {gap}")),
        "{out}"
    );
    // `tnt track` with the file: the same score as the best row.
    let trk = dir.path().join("best");
    tnt()
        .arg("track")
        .arg(&root)
        .args([
            "--seqs",
            &seqs,
            "--frames",
            "first-half",
            "--preset",
            "mot17",
        ])
        .arg("--config")
        .arg(&best)
        .arg("--out")
        .arg(&trk)
        .assert()
        .success();
    assert_eq!(row(&out, &[gap]), eval_row(&root, &trk));
    let rows: Vec<[String; 4]> = ["45", "90"].iter().map(|g| row(&out, &[g])).collect();
    let idf1 = |r: &[String; 4]| r[1].parse::<f64>().unwrap();
    assert!(idf1(&row(&out, &[gap])) >= rows.iter().map(idf1).fold(0.0, f64::max));
}

#[test]
fn occluded_copies_score_as_the_written_copies_track() {
    let root = shared().join("MOT17/train");
    let dir = tempfile::tempdir().unwrap();
    let seqs = SEQS.join(",");
    let out = success_stdout(
        tnt()
            .arg("tune")
            .arg(&root)
            .args(["--seqs", &seqs, "--preset", "mot17", "--grid", "hold=0,15"])
            .args(["--occlude", "2", "--occlude-frames", "10..30"]),
    );
    assert!(out.contains("2 occluded copies of each sequence"), "{out}");
    // The row for hold = 15: the scores on the real detections, then on the copies.
    let line = out
        .lines()
        .find(|l| l.starts_with("15 "))
        .unwrap_or_else(|| panic!("no row for hold = 15 in\n{out}"));
    let cells: Vec<String> = line.split_whitespace().map(String::from).collect();
    assert_eq!(cells.len(), 9, "{line}");
    assert_ne!(
        cells[1..5],
        cells[5..9],
        "the copies lose detections: {line}"
    );
    // The CSV's COMBINED row holds the same occluded scores, as fractions.
    let csv = success_stdout(
        tnt()
            .arg("tune")
            .arg(&root)
            .args(["--seqs", &seqs, "--preset", "mot17", "--grid", "hold=0,15"])
            .args([
                "--occlude",
                "2",
                "--occlude-frames",
                "10..30",
                "--format",
                "csv",
            ]),
    );
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "seq,hold,HOTA,IDF1,MOTA,IDSW,occluded_HOTA,occluded_IDF1,occluded_MOTA,occluded_IDSW"
    );
    assert_eq!(csv_cells(&csv, "COMBINED,15,", 6), cells[5..9]);
    // The same copies as files, tracked and scored by hand.
    let occ = dir.path().join("occ");
    let synth = |to: &Path| {
        tnt()
            .args(["synth", "occlude"])
            .arg(&root)
            .args([
                "--seqs",
                &seqs,
                "--copies",
                "2",
                "--occlude-frames",
                "10..30",
            ])
            .arg("--out")
            .arg(to)
            .assert()
            .success();
    };
    synth(&occ);
    let names: Vec<String> = SEQS
        .iter()
        .flat_map(|s| (1..=2).map(move |k| format!("{s}-occ{k}")))
        .collect();
    for n in &names {
        assert!(occ.join(n).join("det/det.txt").is_file(), "{n}");
    }
    let trk = dir.path().join("trk");
    tnt()
        .arg("track")
        .arg(&occ)
        .args([
            "--frames",
            "first-half",
            "--preset",
            "mot17",
            "--set",
            "hold=15",
        ])
        .arg("--out")
        .arg(&trk)
        .assert()
        .success();
    assert_eq!(cells[5..9], eval_all(&occ, None, &trk));
    // The same seed writes the same files; another seed hides other runs.
    let again = dir.path().join("again");
    synth(&again);
    let det = |d: &Path, n: &str| std::fs::read(d.join(n).join("det/det.txt")).unwrap();
    for n in &names {
        assert_eq!(det(&occ, n), det(&again, n), "{n}");
    }
    let other = dir.path().join("other");
    tnt()
        .args(["synth", "occlude"])
        .arg(root.join(SEQS[0]))
        .args(["--copies", "1", "--occlude-seed", "1", "--out"])
        .arg(&other)
        .assert()
        .success();
    assert_ne!(det(&occ, &names[0]), det(&other, &names[0]));
}

#[test]
fn bad_grids_and_options_are_refused_with_what_is_wrong() {
    let root = shared().join("MOT17/train");
    let seqs = ["--seqs", "MOT17-09-FRCNN"];
    for (args, says) in [
        (vec!["--grid", "hold"], "--grid hold: expected KEY=V1,V2"),
        (
            vec!["--grid", "nope=1,2"],
            "--grid nope=1: unknown setting `nope`",
        ),
        (vec!["--grid", "hold=0,-1"], "--grid hold=-1"),
        (
            vec!["--grid", "hold=0", "--grid", "hold=15"],
            "already an axis",
        ),
        (vec!["--train-set", "ego_motion=false"], "belong to --refit"),
        (
            vec!["--refit", "--set", "cost=\"motion\""],
            "--refit fits the linear edge model",
        ),
        (vec!["--refit"], "at least two sequences"),
        (
            vec!["--occlude", "1", "--occlude-frames", "40..5"],
            "expected A..B, two whole numbers with 1 <= A <= B, got `40..5`",
        ),
        (
            vec!["--occlude-rate", "-1"],
            "expected a number from 0 to 100",
        ),
        (
            vec!["--occlude-rate", "1e9"],
            "expected a number from 0 to 100",
        ),
        (
            vec!["--frames", "500..600"],
            "MOT17-09-FRCNN: --frames 500..=600: frames 500..=600 do not fit a sequence of 525",
        ),
    ] {
        let e = failure_stderr(tnt().arg("tune").arg(&root).args(seqs).args(&args));
        assert!(e.contains(says), "{args:?}: {e}");
    }
    // Outputs that cannot be written stop the run before any point is tracked.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("file"), "").unwrap();
    for (flag, path, says) in [
        ("--out", "file/best.toml", "file: a file, not a folder"),
        ("--plot", "", "is a folder, expected a file name"),
    ] {
        let o = tnt()
            .arg("tune")
            .arg(&root)
            .args(seqs)
            .args(["--grid", "hold=0,15", flag])
            .arg(dir.path().join(path))
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(says), "{flag}: {e}");
        assert!(o.stdout.is_empty(), "{flag}: tracked before failing");
    }
}

#[test]
fn intervals_name_their_draws_and_differences_are_taken_from_the_first_point() {
    let root = shared().join("MOT17/train");
    // MOT17-02 has a static camera, where `hold` acts.
    let seqs = ["--seqs", "MOT17-02-FRCNN,MOT17-09-FRCNN"];
    let tune = || {
        let mut c = tnt();
        c.arg("tune").arg(&root).args(seqs);
        c
    };
    let out = success_stdout(tune().args(["--grid", "hold=0,15", "--ci", "200"]));
    assert!(
        out.contains(
            "bootstrap: 200 resamples of 100-frame blocks redrawn within each of 2 sequences"
        ),
        "{out}"
    );
    // The table's HOTA of a point, and the cells of the interval rows (`hold = V  cells...`).
    let hota = |v: &str| -> f64 {
        let l = out
            .lines()
            .find(|l| l.split_whitespace().next() == Some(v))
            .unwrap();
        l.split_whitespace().nth(1).unwrap().parse().unwrap()
    };
    let rows: Vec<Vec<&str>> = out
        .lines()
        .filter(|l| l.starts_with("hold = "))
        .map(|l| l.split_whitespace().skip(3).collect())
        .collect();
    assert_eq!(rows.len(), 3, "two values, one difference: {out}");
    let num = |c: &str| -> f64 { c.trim_matches(|c| "[],()%".contains(c)).parse().unwrap() };
    for (row, v) in rows.iter().zip(["0", "15"]) {
        assert!((num(row[0]) - hota(v)).abs() < 0.006, "{out}");
        assert!(
            num(row[1]) <= num(row[0]) && num(row[0]) <= num(row[2]),
            "{out}"
        );
    }
    let d = &rows[2];
    assert!(
        (num(d[0]) - (hota("15") - hota("0"))).abs() < 0.011,
        "{out}"
    );
    assert!(
        num(d[0]) > 0.0 && num(d[1]) <= num(d[0]) && num(d[0]) <= num(d[2]),
        "{out}"
    );
    // The CSV's COMBINED rows carry the same intervals (as fractions), the sequences' rows none.
    let csv =
        success_stdout(tune().args(["--grid", "hold=0,15", "--ci", "200", "--format", "csv"]));
    let lines: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let col = |name: &str| lines[0].iter().position(|c| *c == name).unwrap();
    let last = lines.iter().rfind(|r| r[0] == "COMBINED").unwrap();
    let cell = |c: &str| 100.0 * last[col(c)].parse::<f64>().unwrap();
    assert!((cell("dHOTA") - num(d[0])).abs() < 0.006, "{csv}");
    assert!((cell("dHOTA_lo") - num(d[1])).abs() < 0.006, "{csv}");
    let seq_rows = lines[1..].iter().filter(|r| r[0] != "COMBINED");
    assert!(
        seq_rows.clone().count() == 4 && seq_rows.into_iter().all(|r| r[col("dHOTA")].is_empty())
    );
    for (args, says) in [
        (vec!["--level", "0.9"], "belong to --ci"),
        (vec!["--ci", "10", "--level", "1.5"], "(0, 1)"),
    ] {
        let e = failure_stderr(tune().args(["--grid", "hold=0"]).args(&args));
        assert!(e.contains(says), "{args:?}: {e}");
    }
}

#[test]
fn the_plot_draws_every_point_with_its_interval() {
    let root = shared().join("MOT17/train");
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("pics/tune.svg");
    let out = success_stdout(
        tnt()
            .arg("tune")
            .arg(&root)
            .args(["--seqs", "MOT17-02-FRCNN,MOT17-09-FRCNN"])
            .args([
                "--grid",
                "max_gap=45,90",
                "--grid",
                "hold=0,15",
                "--ci",
                "100",
            ])
            .arg("--plot")
            .arg(&svg),
    );
    let pic = std::fs::read_to_string(&svg).unwrap();
    assert!(
        pic.starts_with("<svg") && pic.ends_with("</svg>\n"),
        "{pic}"
    );
    // Four points in each of the three panels, a line per value of `hold`, and a bar (three
    // lines) at each point but the first.
    assert_eq!(pic.matches("<circle").count(), 12, "{pic}");
    assert!(
        pic.contains(">hold = 0<") && pic.contains(">hold = 15<"),
        "{pic}"
    );
    assert_eq!(
        pic.matches(r#"stroke-width="1"/><line"#).count(),
        9,
        "{pic}"
    );
    assert!(pic.contains("bootstrap: 100 resamples"), "{pic}");
    // The legend's best point of `hold = 15` is the table's.
    let hota = |mg: &str| -> String {
        let l = out
            .lines()
            .find(|l| l.split_whitespace().take(2).eq([mg, "15"]))
            .unwrap_or_else(|| panic!("{out}"));
        l.split_whitespace().nth(2).unwrap().to_string()
    };
    let (h45, h90) = (hota("45"), hota("90"));
    let (at, best) = if h90.parse::<f64>().unwrap() > h45.parse::<f64>().unwrap() {
        ("90", h90)
    } else {
        ("45", h45)
    };
    assert!(
        pic.contains(&format!("best HOTA at {at}: {best} /")),
        "{out}\n{pic}"
    );
}
