//! `tnt track` and `tnt demo` end to end: a real-sequence regression floor, determinism, edge cases.

mod common;

use std::path::{Path, PathBuf};

use common::{failure_stderr, json_output, shared, success_stdout, tnt};
use serde_json::Value;

fn eval_json(gt: &Path, trk: &Path, frames: &str) -> Value {
    json_output(
        tnt()
            .args(["eval", "--format", "json", "--frames", frames, "--gt"])
            .arg(gt)
            .arg("--tracker")
            .arg(trk),
    )
}

#[test]
fn real_sequences_stay_above_a_floor_and_runs_are_deterministic() {
    let root = shared().join("MOT17/train");
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for out in [&a, &b] {
        let run = tnt()
            .arg("track")
            .arg(&root)
            .args([
                "--seqs",
                "MOT17-09-FRCNN,MOT17-11-FRCNN",
                "--frames",
                "second-half",
                "--out",
            ])
            .arg(out)
            .assert()
            .success();
        // No frames here: the moving camera of MOT17-11 is estimated from the tracklets.
        let err = String::from_utf8_lossy(&run.get_output().stderr).into_owned();
        let line = err
            .lines()
            .find(|l| l.starts_with("MOT17-11"))
            .unwrap_or("");
        assert!(line.ends_with("tracklets"), "{line}");
    }
    for s in ["MOT17-09-FRCNN.txt", "MOT17-11-FRCNN.txt"] {
        let x = std::fs::read(a.join(s)).unwrap();
        assert!(!x.is_empty());
        assert_eq!(
            x,
            std::fs::read(b.join(s)).unwrap(),
            "same settings, same output"
        );
        // Output keeps the original frame numbers: nothing before the second half.
        let first: u32 = String::from_utf8_lossy(&x)
            .lines()
            .next()
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(first > 262, "{s} starts at frame {first}");
    }
    let v = eval_json(&root.join("MOT17-09-FRCNN"), &a, "second-half");
    let c = &v["combined"];
    let (hota, idf1, mota) = (
        c["HOTA"].as_f64().unwrap(),
        c["IDF1"].as_f64().unwrap(),
        c["MOTA"].as_f64().unwrap(),
    );
    // Measured 2026-12: HOTA 0.59, IDF1 0.67, MOTA 0.58 on MOT17-09 second half (linear cost; motion: 0.59/0.66/0.62).
    assert!(
        hota > 0.52 && idf1 > 0.58 && mota > 0.50,
        "HOTA {hota} IDF1 {idf1} MOTA {mota}"
    );
}

#[test]
fn eval_breakdown_scores_the_run_with_its_own_detections() {
    let seq = shared().join("MOT17/train/MOT17-09-FRCNN");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let text = success_stdout(track(&seq, &out).args([
        "--frames",
        "second-half",
        "--eval",
        "--breakdown",
    ]));
    // The metrics table, then where the IDF1 is lost, with the detections' column.
    assert!(text.contains("IDF1"), "{text}");
    let at = text
        .find("Where IDF1 is lost: out (1 sequence)")
        .expect(&text);
    assert!(text[at..].contains("with a detection"), "{text}");
    // The same as scoring the written files with tnt eval.
    let scored = success_stdout(
        tnt()
            .args([
                "eval",
                "--frames",
                "second-half",
                "--breakdown",
                "--det",
                "det/det.txt",
            ])
            .arg("--gt")
            .arg(&seq)
            .arg("--tracker")
            .arg(&out),
    );
    assert_eq!(text[at..], scored[scored.find("Where IDF1").unwrap()..]);
    let err = failure_stderr(track(&seq, &dir.path().join("x")).arg("--breakdown"));
    assert!(err.contains("--eval"), "{err}");
}

/// `tnt track <seq> --out <out>`, to which a test adds options.
fn track(seq: &Path, out: &Path) -> assert_cmd::Command {
    track_on(None, seq, out)
}

/// `tnt [--device D] track SEQ --out OUT`, the device given before the subcommand as users write it.
fn track_on(device: Option<&str>, seq: &Path, out: &Path) -> assert_cmd::Command {
    let mut c = tnt();
    if let Some(d) = device {
        c.args(["--device", d]);
    }
    c.arg("track").arg(seq).arg("--out").arg(out);
    c
}

fn write_seq(dir: &Path, len: u32, det: &str) -> PathBuf {
    let s = dir.join("SEQ");
    std::fs::create_dir_all(s.join("det")).unwrap();
    std::fs::write(
        s.join("seqinfo.ini"),
        format!("[Sequence]\nname=SEQ\nseqLength={len}\nimWidth=640\nimHeight=480\nframeRate=25\n"),
    )
    .unwrap();
    std::fs::write(s.join("det/det.txt"), det).unwrap();
    s
}

/// A 40-frame sequence of one walking object, unseen in frames 15..=24.
fn gapped_seq(dir: &Path) -> PathBuf {
    let mut det = String::new();
    for f in (1..=40).filter(|f| !(15..25).contains(f)) {
        det.push_str(&format!("{f},-1,{},100,20,40,0.9\n", 10 + 2 * f));
    }
    write_seq(dir, 40, &det)
}

#[test]
fn graph_output_holds_the_tracklets_their_edge_and_the_chosen_link() {
    // One object, unseen in frames 15..=24 (original numbering; frames 9..=40 are tracked).
    let dir = tempfile::tempdir().unwrap();
    let s = gapped_seq(dir.path());
    let (out, graph) = (dir.path().join("o"), dir.path().join("g"));
    track(&s, &out)
        .args(["--frames", "9..40", "--graph"])
        .arg(&graph)
        .assert()
        .success();
    let text = std::fs::read_to_string(graph.join("SEQ.txt")).unwrap();
    let lines = |tag: &str| -> Vec<Vec<String>> {
        text.lines()
            .filter(|l| l.split(' ').next() == Some(tag))
            .map(|l| l.split(' ').skip(1).map(str::to_string).collect())
            .collect()
    };
    let frames: Vec<(String, u32)> = lines("T")
        .iter()
        .map(|t| (t[0].clone(), t[1].parse().unwrap()))
        .collect();
    let expected: Vec<(String, u32)> = (9..=14)
        .map(|f| ("0".to_string(), f))
        .chain((25..=40).map(|f| ("1".to_string(), f)))
        .collect();
    assert_eq!(frames, expected, "boxes in the original frame numbering");
    let edges = lines("E");
    assert_eq!(edges.len(), 1, "{text}");
    assert_eq!((edges[0][0].as_str(), edges[0][1].as_str()), ("0", "1"));
    assert!(edges[0][2].parse::<f64>().unwrap() < 0.0, "a likely link");
    assert_eq!(
        lines("C"),
        vec![vec!["0", "0", "1"]],
        "one trajectory of both"
    );
}

#[test]
fn a_trackletnet_files_link_prior_shifts_every_edge_cost() {
    // The built-in network stores link_prior 1.0; copies that differ only there (same-length
    // header edits) score the one edge of a gapped track, and the costs differ by the priors.
    let dir = tempfile::tempdir().unwrap();
    let s = gapped_seq(dir.path());
    let shipped = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/trackletnet-fast.safetensors"),
    )
    .unwrap();
    // The config is a JSON string inside the JSON header, so its quotes are escaped.
    let tag = br#"link_prior\":1.0"#;
    let at = shipped
        .windows(tag.len())
        .position(|w| w == tag)
        .expect("the built-in model stores its link prior");
    let cost = |prior: &str| -> f64 {
        let mut bytes = shipped.clone();
        bytes[at + tag.len() - 3..at + tag.len()].copy_from_slice(prior.as_bytes());
        let model = dir.path().join(format!("m{prior}.safetensors"));
        std::fs::write(&model, bytes).unwrap();
        let graph = dir.path().join(format!("g{prior}"));
        track(&s, &dir.path().join(format!("o{prior}")))
            .arg("--model")
            .arg(&model)
            .arg("--graph")
            .arg(&graph)
            .assert()
            .success();
        let text = std::fs::read_to_string(graph.join("SEQ.txt")).unwrap();
        let edge: Vec<&str> = text.lines().filter(|l| l.starts_with("E ")).collect();
        assert_eq!(edge.len(), 1, "{text}");
        edge[0].split(' ').nth(3).unwrap().parse().unwrap()
    };
    let (c0, c1, c25) = (cost("0.0"), cost("1.0"), cost("2.5"));
    assert!((c0 - c1 - 1.0).abs() < 1e-5, "{c0} {c1}");
    assert!((c0 - c25 - 2.5).abs() < 1e-5, "{c0} {c25}");
}

#[test]
fn edge_cases_end_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    // Empty detection file.
    let s = write_seq(&dir.path().join("empty"), 10, "");
    let out = dir.path().join("o1");
    track(&s, &out).assert().success();
    assert_eq!(std::fs::read_to_string(out.join("SEQ.txt")).unwrap(), "");
    // One-frame sequence.
    let s = write_seq(&dir.path().join("one"), 1, "1,-1,10,10,20,40,0.9\n");
    let out = dir.path().join("o2");
    track(&s, &out)
        .args(["--set", "min_len=1"])
        .assert()
        .success();
    assert_eq!(
        std::fs::read_to_string(out.join("SEQ.txt"))
            .unwrap()
            .lines()
            .count(),
        1
    );
    // Frames with no detections in the middle.
    let mut det = String::new();
    for f in (1..=40).filter(|f| !(15..25).contains(f)) {
        det.push_str(&format!("{f},-1,{},100,20,40,0.9\n", 10 + 2 * f));
    }
    let s = write_seq(&dir.path().join("gap"), 40, &det);
    let out = dir.path().join("o3");
    track(&s, &out).assert().success();
    let text = std::fs::read_to_string(out.join("SEQ.txt")).unwrap();
    let ids: std::collections::BTreeSet<&str> =
        text.lines().map(|l| l.split(',').nth(1).unwrap()).collect();
    assert_eq!(
        ids.len(),
        1,
        "the two tracklets across the empty frames are one identity"
    );
    assert_eq!(text.lines().count(), 40, "the gap is interpolated");
    // A 100,000-frame sequence with sparse detections: work and memory follow the detections.
    let mut det = String::new();
    for f in (1..=100_000u32).step_by(97) {
        for k in 0..3u32 {
            det.push_str(&format!("{f},-1,{},{},20,40,0.9\n", 50 + 100 * k, 100));
            det.push_str(&format!(
                "{},-1,{},{},20,40,0.9\n",
                f + 1,
                50 + 100 * k,
                100
            ));
        }
    }
    let s = write_seq(&dir.path().join("long"), 100_001, &det);
    let out = dir.path().join("o6");
    let t = std::time::Instant::now();
    track(&s, &out)
        .args(["--set", "min_len=1"])
        .assert()
        .success();
    assert!(t.elapsed().as_secs_f64() < 20.0);
    assert!(
        std::fs::read_to_string(out.join("SEQ.txt"))
            .unwrap()
            .lines()
            .count()
            >= 6000
    );
    // Bad detections: a clear error.
    let s = write_seq(&dir.path().join("bad"), 5, "1,-1,10,10,0,40,0.9\n");
    let o = track(&s, &dir.path().join("o4")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("det.txt:1: box width and height must be > 0")
    );
    // Unknown setting: a clear error.
    let o = track(&s, &dir.path().join("o5"))
        .args(["--set", "bogus=1"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown setting `bogus`"));
}

#[test]
fn device_option_runs_on_the_cpu_and_names_what_a_gpu_needs() {
    let dir = tempfile::tempdir().unwrap();
    let mut det = String::new();
    for f in 1..=30 {
        det.push_str(&format!("{f},-1,{},100,20,40,0.9\n", 10 + 2 * f));
        det.push_str(&format!("{f},-1,{},300,20,40,0.9\n", 400 - 3 * f));
    }
    let s = write_seq(&dir.path().join("dev"), 30, &det);
    // TrackletNet scoring on the explicit CPU device writes what the default device writes.
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    track(&s, &a)
        .args(["--set", "cost=\"trackletnet\""])
        .assert()
        .success();
    track_on(Some("cpu"), &s, &b)
        .args(["--set", "cost=\"trackletnet\""])
        .assert()
        .success();
    let ta = std::fs::read_to_string(a.join("SEQ.txt")).unwrap();
    assert_eq!(ta, std::fs::read_to_string(b.join("SEQ.txt")).unwrap());
    assert_eq!(ta.lines().count(), 60);
    // An unknown device name is refused with the accepted forms.
    let o = track_on(Some("tpu"), &s, &dir.path().join("c"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected `cpu`, `cuda` or `cuda:N`"));
    // Without the `cuda` feature a GPU is refused up front, whatever the command, and nothing is
    // written.
    if !cfg!(feature = "cuda") {
        let out = dir.path().join("d");
        let o = track_on(Some("cuda:1"), &s, &out).output().unwrap();
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("cuda:1") && err.contains("--features cuda"),
            "{err}"
        );
        assert!(!out.exists());
    }
}

#[test]
fn demo_prints_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let text = success_stdout(
        tnt()
            .args(["demo", "--frames", "300", "--objects", "20", "--out"])
            .arg(dir.path()),
    );
    let line = text
        .lines()
        .find(|l| l.starts_with("tnt "))
        .expect("tnt row");
    let hota: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    let base: f64 = text
        .lines()
        .find(|l| l.starts_with("tracklets-only"))
        .unwrap()
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert!(hota > 60.0 && hota > base + 20.0, "{text}");
    // The commands it suggests run as printed.
    for prefix in ["  tnt eval ", "  tnt render "] {
        let line = text
            .lines()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("{prefix}: {text}"));
        let args: Vec<&str> = line.split('#').next().unwrap().split_whitespace().collect();
        success_stdout(tnt().args(&args[1..]));
    }
    assert!(dir.path().join("pics/index.html").exists());
    assert!(dir
        .path()
        .join("pics/tnt-vs-tnt-motion-cost/SYNTH-01.svg")
        .exists());
    assert!(dir.path().join("frames/000300.jpg").exists());
}

#[test]
fn the_mot17_preset_is_its_settings_and_model_and_both_linear_models_reproduce() {
    let mot17 = shared().join("MOT17/train");
    // MOT17-02 has a static camera, so the preset's `hold` acts there.
    let seq = mot17.join("MOT17-02-FRCNN");
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, args: &[&str]| {
        let out = dir.path().join(name);
        tnt()
            .arg("track")
            .arg(&seq)
            .args(["--frames", "first-half"])
            .args(args)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        std::fs::read(out.join("MOT17-02-FRCNN.txt")).unwrap()
    };
    let model = models.join("edge-linear-mot17.toml");
    let model = model.to_str().unwrap();
    let preset = run("p", &["--preset", "mot17"]);
    let settings = [
        "--set",
        "iou_thresh=0.6",
        "--set",
        "hold=15",
        "--model",
        model,
    ];
    assert_eq!(preset, run("s", &settings));
    assert_ne!(preset, run("d", &[]));
    // The hold adds boxes beyond standing people's trajectory ends.
    let unheld = run(
        "u",
        &settings[..2]
            .iter()
            .chain(&settings[4..])
            .copied()
            .collect::<Vec<_>>(),
    );
    let lines = |b: &[u8]| b.iter().filter(|&&c| c == b'\n').count();
    assert!(
        lines(&preset) > lines(&unheld),
        "{} vs {}",
        lines(&preset),
        lines(&unheld)
    );
    // --set and --config come after the preset.
    assert_eq!(
        run(
            "o",
            &[
                "--preset",
                "mot17",
                "--set",
                "iou_thresh=0.5",
                "--set",
                "hold=0"
            ]
        ),
        run("m", &["--model", model])
    );
    let text = success_stdout(tnt().args(["track", "--print-config", "--preset", "mot17"]));
    assert!(text.contains("iou_thresh = 0.6"), "{text}");
    assert!(text.contains("hold = 15"), "{text}");
    // `tnt train` reproduces both shipped linear models byte for byte (the commands in nn.rs).
    for (file, extra) in [
        ("edge-linear.toml", vec![]),
        ("edge-linear-mot17.toml", vec!["--jitter-power", "0.5"]),
    ] {
        let out = dir.path().join(file);
        tnt()
            .arg("train")
            .arg(&mot17)
            .args(["--arch", "linear", "--edge-rounds", "1", "--seed", "0"])
            .args(["--set", "ego_motion=false"])
            .args(&extra)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            std::fs::read_to_string(models.join(file)).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn linear_edge_model_trains_on_tracker_edges_and_bad_files_are_named() {
    let root = shared().join("MOT17/train/MOT17-09-FRCNN");
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("lin.toml");
    let o = tnt()
        .arg("train")
        .arg(&root)
        .args(["--arch", "linear", "--edge-rounds", "2", "--out"])
        .arg(&model)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("val edges"), "{err}");
    let text = std::fs::read_to_string(&model).unwrap();
    assert!(text.contains("tnt-linear-edge-model/1"));
    let out = dir.path().join("res");
    tnt()
        .arg("track")
        .arg(&root)
        .args(["--frames", "second-half", "--model"])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    assert!(out.join("MOT17-09-FRCNN.txt").exists());
    // `tnt bench track --model` picks the cost from the file, as `tnt track` does.
    let net =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/trackletnet-fast.safetensors");
    for (file, kind) in [(&model, "cost Linear"), (&net, "cost Trackletnet")] {
        let text = success_stdout(
            tnt()
                .args(["bench", "track"])
                .arg(&root)
                .args(["--repeat", "1", "--frames", "second-half", "--model"])
                .arg(file),
        );
        assert!(text.contains(kind), "{text}");
    }
    // A model whose feature list does not match is refused, naming the file.
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text.replace("\"gap\"", "\"gap_frames\"")).unwrap();
    let err = failure_stderr(
        tnt()
            .arg("track")
            .arg(&root)
            .arg("--model")
            .arg(&bad)
            .arg("--out")
            .arg(dir.path().join("x")),
    );
    assert!(
        err.contains("bad.toml") && err.contains("features"),
        "{err}"
    );
}

#[test]
fn training_curve_rows_held_out_validation_and_unwritable_outputs() {
    let root = shared().join("MOT17/train/MOT17-09-FRCNN");
    let dir = tempfile::tempdir().unwrap();
    let train = |out: &Path, extra: &[&str]| {
        let o = tnt()
            .arg("train")
            .arg(&root)
            .args([
                "--steps",
                "40",
                "--checkpoint-every",
                "20",
                "--edges",
                "0.5",
            ])
            .args(["--edge-rounds", "1", "--val-pairs", "200", "--seed", "3"])
            .args(extra)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let (csv, svg) = (dir.path().join("curve.csv"), dir.path().join("curve.svg"));
    let with = dir.path().join("with.safetensors");
    train(
        &with,
        &[
            "--eval-every",
            "10",
            "--curve",
            csv.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
        ],
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let steps: Vec<&str> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(steps, ["10", "20", "30", "40"], "{text}");
    for r in &rows {
        let v: Vec<f64> = r.iter().map(|x| x.parse().unwrap()).collect();
        assert!(v[2] > 0.0 && v[4] > 0.0 && v[7] > 0.0, "losses: {r:?}");
        for k in [3, 5, 6, 8] {
            assert!((0.0..=1.0).contains(&v[k]), "column {k}: {r:?}");
        }
    }
    let picture = std::fs::read_to_string(&svg).unwrap();
    assert!(
        picture.starts_with("<svg") && picture.contains("<polyline"),
        "{picture}"
    );
    assert!(
        picture.contains("40 steps of 32 pairs, seed 3"),
        "{picture}"
    );
    // Validating more often reads the network without changing it.
    let without = dir.path().join("without.safetensors");
    train(&without, &[]);
    assert_eq!(
        std::fs::read(&with).unwrap(),
        std::fs::read(&without).unwrap()
    );
    // The linear model has no curve to draw.
    let err = failure_stderr(
        tnt()
            .arg("train")
            .arg(&root)
            .args(["--arch", "linear", "--curve"])
            .arg(&csv)
            .arg("--out")
            .arg(dir.path().join("lin.toml")),
    );
    assert!(err.contains("--arch linear is fitted in one go"), "{err}");
    // --val-data validates on other sequences: their edges, as if they were the training data.
    let other = shared().join("MOT17/train/MOT17-02-FRCNN");
    let val_edges = |data: &Path, extra: &[&str]| {
        let o = tnt()
            .arg("train")
            .arg(data)
            .args(["--steps", "2", "--val-pairs", "20", "--edges", "0"])
            .args(extra)
            .arg("--out")
            .arg(dir.path().join("v.safetensors"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{err}");
        // The number of validation edges: `val edges (N) loss ...` from TrackletNet,
        // `val edges (FRAMES): N edges, ...` from the linear model.
        let line = err
            .lines()
            .find(|l| l.contains("val edges ("))
            .expect("a validation line");
        let after = &line[line.find("val edges (").unwrap() + 11..];
        match after.split_once("): ") {
            Some((_, rest)) => rest.split(' ').next().unwrap().to_string(),
            None => after.split(')').next().unwrap().to_string(),
        }
    };
    let own = val_edges(&other, &[]);
    let held_out = val_edges(&root, &["--val-data", other.to_str().unwrap()]);
    assert_eq!(held_out, own);
    assert_ne!(val_edges(&root, &[]), own);
    // The linear model reports its fit on them too.
    let lin = ["--arch", "linear", "--edge-rounds", "1"];
    let own = val_edges(&other, &lin);
    let with = [&lin[..], &["--val-data", other.to_str().unwrap()]].concat();
    assert_eq!(val_edges(&root, &with), own);
    assert_ne!(val_edges(&root, &lin), own);
    // An output that cannot be written stops the run before any training, naming it.
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, "").unwrap();
    let err = failure_stderr(
        tnt()
            .arg("train")
            .arg(&root)
            .arg("--out")
            .arg(blocker.join("m.safetensors")),
    );
    assert!(
        err.contains("a-file/m.safetensors: cannot create its folder"),
        "{err}"
    );
    assert!(!err.contains("training TrackletNet"), "{err}");
    // A learning rate that blows the weights up stops the run at once and writes no model.
    let diverged = dir.path().join("diverged.safetensors");
    let err = failure_stderr(
        tnt()
            .arg("train")
            .arg(&other)
            .args(["--steps", "20", "--lr", "1e8", "--val-pairs", "20", "--out"])
            .arg(&diverged),
    );
    assert!(
        err.contains("training diverged at step") && err.contains("lower --lr"),
        "{err}"
    );
    assert!(!diverged.exists());
}

#[test]
fn out_of_range_options_and_settings_stop_before_any_work() {
    let root = shared().join("MOT17/train/MOT17-09-FRCNN");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.safetensors");
    for (args, says) in [
        (
            vec!["--batch", "0"],
            "--batch 0: expected a whole number >= 2",
        ),
        (vec!["--lr=NaN"], "--lr NaN: expected a learning rate > 0"),
        (
            vec!["--edges", "2"],
            "--edges 2: expected a fraction in 0..=1",
        ),
        (
            vec!["--set", "iou_thresh=2"],
            "--set iou_thresh=2: setting `iou_thresh` = 2",
        ),
    ] {
        let err = failure_stderr(
            tnt()
                .arg("train")
                .arg(&root)
                .args(&args)
                .arg("--out")
                .arg(&out),
        );
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote a model");
    }
    let err = failure_stderr(
        tnt()
            .arg("track")
            .arg(&root)
            .args(["--set", "search_radius=-1", "--out"])
            .arg(dir.path().join("t")),
    );
    assert!(
        err.contains("--set search_radius=-1: setting `search_radius` = -1: expected a number > 0"),
        "{err}"
    );
    assert!(!dir.path().join("t").exists());
}

#[test]
fn zero_counts_are_refused_and_a_missing_file_is_named_once() {
    for (args, says) in [
        (
            vec!["demo", "--objects", "0"],
            "'--objects <OBJECTS>': expected a whole number >= 1",
        ),
        (
            vec!["demo", "--frames=-3"],
            "'--frames <FRAMES>': expected a whole number >= 1",
        ),
        (
            vec!["bench", "trackletnet", "--batch", "0"],
            "'--batch <BATCH>': expected a whole number >= 1",
        ),
        (
            vec!["bench", "track", "x", "--repeat", "0"],
            "'--repeat <REPEAT>': expected a whole number >= 1",
        ),
    ] {
        let err = failure_stderr(tnt().args(&args));
        assert!(err.contains(says), "{args:?}: {err}");
    }
    let dir = tempfile::tempdir().unwrap();
    let seq = write_seq(dir.path(), 3, "");
    std::fs::remove_file(seq.join("det/det.txt")).unwrap();
    let err = failure_stderr(&mut track(&seq, &dir.path().join("out")));
    let line = err.lines().find(|l| l.starts_with("error:")).unwrap_or("");
    assert!(line.contains("det.txt: "), "{err}");
    let cause = line.rsplit("det.txt: ").next().unwrap_or("");
    assert_eq!(
        line.matches(cause).count(),
        1,
        "the cause is printed twice: {line}"
    );
    // A missing input is named as missing, not as "not a folder".
    let err = failure_stderr(&mut track(
        &dir.path().join("clip.mp4"),
        &dir.path().join("o"),
    ));
    assert!(
        err.contains("clip.mp4: not found (no such file or folder)"),
        "{err}"
    );
    // An output folder that cannot be made stops the run before any sequence is tracked.
    let seq = write_seq(&dir.path().join("ok"), 3, "1,-1,10,10,20,40,0.9\n");
    std::fs::write(dir.path().join("file"), "").unwrap();
    let err = failure_stderr(&mut track(&seq, &dir.path().join("file/out")));
    assert!(
        err.contains("making the output folder") && err.contains("file: a file, not a folder"),
        "{err}"
    );
    assert!(!err.contains("tracklets"), "tracked before failing: {err}");
}

#[test]
fn a_bare_detection_file_is_tracked_as_one_sequence() {
    let dir = tempfile::tempdir().unwrap();
    let seq = gapped_seq(dir.path());
    let det = std::fs::read_to_string(seq.join("det/det.txt")).unwrap();
    // A file in a sequence's det/ folder is that sequence: the same output as the folder.
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    track(&seq, &a).assert().success();
    track(&seq.join("det/det.txt"), &b).assert().success();
    let want = std::fs::read(a.join("SEQ.txt")).unwrap();
    assert_eq!(std::fs::read(b.join("SEQ.txt")).unwrap(), want);
    // A file anywhere else: named after itself, as long as its last frame, no seqinfo.ini needed.
    let bare = dir.path().join("cam7.txt");
    std::fs::write(&bare, &det).unwrap();
    let c = dir.path().join("c");
    track(&bare, &c).assert().success();
    let out = std::fs::read_to_string(c.join("cam7.txt")).unwrap();
    let frames: Vec<u32> = out
        .lines()
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(frames.contains(&1) && frames.contains(&40), "{out}");
    assert!(frames.contains(&20), "the gap is filled: {out}");
    let ids: std::collections::BTreeSet<&str> =
        out.lines().map(|l| l.split(',').nth(1).unwrap()).collect();
    assert_eq!(ids.len(), 1, "one object, one identity: {out}");
    // --seqs and --det choose nothing here, and an empty file has no length.
    let err = failure_stderr(track(&bare, &c).args(["--seqs", "x"]));
    assert!(
        err.contains("--seqs and --det have nothing to choose"),
        "{err}"
    );
    // A typo in the frame column would make a sequence of a billion frames: refused by line.
    let typo = dir.path().join("typo.txt");
    std::fs::write(
        &typo,
        format!("{det}1000000000,-1,5,5,20,40,0.9,-1,-1,-1\n"),
    )
    .unwrap();
    let err = failure_stderr(&mut track(&typo, &c));
    let line = det.lines().count() + 1;
    assert!(
        err.contains(&format!(
            "typo.txt:{line}: frame 1000000000 is beyond 20000000"
        )),
        "{err}"
    );
    let empty = dir.path().join("empty.txt");
    std::fs::write(&empty, "").unwrap();
    let err = failure_stderr(&mut track(&empty, &c));
    assert!(err.contains("empty.txt: holds no detection"), "{err}");
}

#[test]
fn clips_far_apart_in_one_file_are_tracked_as_if_alone() {
    // MOT17-13's detections (a moving camera: its path comes from the tracklets), then the same
    // detections again 5,000 and 19,000,000 frames later, in one bare file. The empty stretches
    // are longer than any link, so each clip is tracked apart, with its own camera path, and
    // gives the boxes that the clip alone gives (end extension off, so that the clips' ends are
    // not clipped differently); a frame count of 19 million costs nothing.
    let det =
        std::fs::read_to_string(shared().join("MOT17/train/MOT17-13-FRCNN/det/det.txt")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (one, far) = (dir.path().join("one.txt"), dir.path().join("far.txt"));
    std::fs::write(&one, &det).unwrap();
    let shifted = |by: u32| -> String {
        det.lines()
            .map(|l| {
                let (f, rest) = l.split_once(',').unwrap();
                format!("{},{rest}\n", f.parse::<u32>().unwrap() + by)
            })
            .collect()
    };
    let text = format!("{det}{}{}", shifted(5_000), shifted(19_000_000));
    std::fs::write(&far, text).unwrap();
    let run = |input: &Path, name: &str| -> Vec<(u32, String)> {
        let out = dir.path().join(name);
        track(input, &out)
            .args(["--image-size", "1920x1080", "--set", "extend=0"])
            .assert()
            .success();
        let text = std::fs::read_to_string(out.join(format!("{name}.txt"))).unwrap();
        text.lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                (f[0].parse().unwrap(), f[2..6].join(","))
            })
            .collect()
    };
    let mut alone = run(&one, "one");
    alone.sort();
    let all = run(&far, "far");
    assert!(alone.len() > 5_000);
    for (lo, hi) in [(0, 5_000), (5_000, 19_000_000), (19_000_000, u32::MAX)] {
        let mut clip: Vec<(u32, String)> = all
            .iter()
            .filter(|(f, _)| *f > lo && *f <= hi)
            .map(|(f, b)| (f - lo, b.clone()))
            .collect();
        clip.sort();
        assert!(
            clip == alone,
            "clip after frame {lo}: {} boxes, alone {}",
            clip.len(),
            alone.len()
        );
    }
}

#[test]
fn image_size_clips_the_boxes_of_a_bare_detection_file() {
    // One object walking out past the right edge of a 640x480 frame; the file says no size.
    // Its boxes leave the frame wholly from frame 27 (x >= 641).
    let dir = tempfile::tempdir().unwrap();
    let mut det = String::new();
    for f in 1..=30 {
        det.push_str(&format!("{f},-1,{},200,40,80,0.9\n", 560 + 3 * f));
    }
    let bare = dir.path().join("edge.txt");
    std::fs::write(&bare, &det).unwrap();
    let last_frame = |out: &Path| -> u32 {
        let text = std::fs::read_to_string(out.join("edge.txt")).unwrap();
        text.lines()
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .max()
            .unwrap()
    };
    let (plain, sized) = (dir.path().join("plain"), dir.path().join("sized"));
    track(&bare, &plain).assert().success();
    assert_eq!(last_frame(&plain), 30, "without a size nothing is clipped");
    track(&bare, &sized)
        .args(["--image-size", "640x480"])
        .assert()
        .success();
    assert!(
        last_frame(&sized) < 30,
        "boxes wholly outside 640x480 are dropped"
    );
    let err = failure_stderr(track(&bare, &sized).args(["--image-size", "640"]));
    assert!(err.contains("expected WIDTHxHEIGHT"), "{err}");
}
