//! Appearance end to end: `tnt models import`, `tnt embed` and its cache, and `tnt track` with
//! appearance on PETS09-S2L1's second half staying above a floor and above location-only.

mod common;

use std::path::{Path, PathBuf};

use common::{failure_stderr, json_output, shared, tnt};

fn checkpoint() -> PathBuf {
    let p = shared().join("../models/deepsort-reid-market1501.t7");
    assert!(p.is_file(), "re-ID checkpoint missing at {}", p.display());
    p
}

fn eval_hota_idf1(gt: &Path, trk: &Path) -> (f64, f64) {
    let v = json_output(
        tnt()
            .args([
                "eval",
                "--format",
                "json",
                "--frames",
                "second-half",
                "--gt",
            ])
            .arg(gt)
            .arg("--tracker")
            .arg(trk),
    );
    let c = &v["combined"];
    (c["HOTA"].as_f64().unwrap(), c["IDF1"].as_f64().unwrap())
}

#[test]
fn models_import_writes_a_loadable_model_and_names_a_bad_tensor() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m/reid.safetensors");
    tnt()
        .args(["models", "import"])
        .arg(checkpoint())
        .arg("-o")
        .arg(&out)
        .assert()
        .success();
    assert!(tnt_reid::ReidWeights::load(&out).is_ok());
    let bad =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tnt-reid/tests/data/wrong-shape.pt");
    let err = failure_stderr(
        tnt()
            .args(["models", "import"])
            .arg(&bad)
            .arg("-o")
            .arg(dir.path().join("x.safetensors")),
    );
    assert!(
        err.contains("conv.0.weight") && err.contains("wrong-shape.pt"),
        "{err}"
    );
    assert!(!dir.path().join("x.safetensors").exists());
}

#[test]
fn tracking_with_appearance_beats_location_only_on_pets09_second_half() {
    let seq = shared().join("MOT15/train/PETS09-S2L1");
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let run = |name: &str, extra: &[&str]| -> PathBuf {
        let out = dir.path().join(name);
        tnt()
            .arg("track")
            .arg(&seq)
            .args(["--frames", "second-half", "--reid-model"])
            .arg(checkpoint())
            .arg("--cache-dir")
            .arg(&cache)
            .arg("--out")
            .arg(&out)
            .args(extra)
            .assert()
            .success();
        out
    };
    let app = run("app", &[]);
    let loc = run("loc", &["--appearance", "off"]);
    let tnn = run("tnn", &["--set", "cost=\"trackletnet\""]);
    let (h_app, i_app) = eval_hota_idf1(&seq, &app);
    let (h_loc, i_loc) = eval_hota_idf1(&seq, &loc);
    let (h_tnn, i_tnn) = eval_hota_idf1(&seq, &tnn);
    // The built-in TrackletNet reading 16 appearance rows: measured 59.66 / 82.24 (with the default
    // `links`; below the linear location-only cost, 61.01 / 84.93, since `links` came in).
    assert!(
        h_tnn > 0.56 && i_tnn > 0.78,
        "TrackletNet with appearance rows: HOTA {h_tnn} IDF1 {i_tnn}"
    );
    // Measured 64.87 / 91.14 with appearance, 61.01 / 84.93 without (ACF detections).
    assert!(
        h_app > 0.62 && i_app > 0.88,
        "with appearance: HOTA {h_app} IDF1 {i_app}"
    );
    assert!(
        h_app > h_loc + 0.02 && i_app > i_loc + 0.04,
        "{h_app} {i_app} vs {h_loc} {i_loc}"
    );
    // The embeddings were cached once; a second run reads them and writes the same file.
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1);
    let again = run("again", &[]);
    assert_eq!(
        std::fs::read(app.join("PETS09-S2L1.txt")).unwrap(),
        std::fs::read(again.join("PETS09-S2L1.txt")).unwrap()
    );
}

#[test]
fn embed_without_images_or_model_says_why() {
    // MOT17 here has no images: nothing to embed, a clear error.
    let err = failure_stderr(
        tnt()
            .arg("embed")
            .arg(shared().join("MOT17/train/MOT17-02-FRCNN"))
            .arg("--reid-model")
            .arg(checkpoint()),
    );
    assert!(err.contains("no frame images"), "{err}");
    // A missing model file is named.
    let err = failure_stderr(
        tnt()
            .arg("embed")
            .arg(shared().join("MOT15/train/PETS09-S2L1"))
            .args(["--reid-model", "/nonexistent/reid.safetensors"]),
    );
    assert!(err.contains("/nonexistent/reid.safetensors"), "{err}");
}

#[test]
fn train_with_appearance_rows_simulates_sequences_without_images() {
    // MOT17-05's first 6 frames have images (real embeddings); MOT17-02 has none (simulated).
    let real = shared().join("MOT17-mini/train/MOT17-05-FRCNN");
    let sim = shared().join("MOT17/train/MOT17-02-FRCNN");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("app4.safetensors");
    let o = tnt()
        .arg("train")
        .arg(&real)
        .arg(&sim)
        .args([
            "--arch",
            "fast",
            "--appearance-rows",
            "4",
            "--simulate-appearance",
            "--appearance-noise",
            "0.1",
            "--edges",
            "0.5",
            "--edge-rounds",
            "2",
            "--frames",
            "all",
            "--val-frames",
            "all",
            "--val-pairs",
            "64",
            "--steps",
            "4",
            "--checkpoint-every",
            "4",
            "--reid-model",
        ])
        .arg(checkpoint())
        .arg("--cache-dir")
        .arg(dir.path().join("cache"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("whitened PCA 512 -> 4"), "{err}");
    assert!(
        err.contains("appearance simulated for 1 sequences"),
        "{err}"
    );
    let (cfg, net) = tnt_nn::load(&out).unwrap();
    assert_eq!((cfg.appearance_rows, cfg.appearance_input), (4, 512));
    let p = net.projection().expect("the PCA travels in the model file");
    assert!(p.basis.iter().any(|&v| v != 0.0) && p.mean.iter().any(|&v| v != 0.0));
    // Tracking a sequence without images with it is a clear error, not a silent fallback.
    let err = failure_stderr(
        tnt()
            .arg("track")
            .arg(&sim)
            .arg("--model")
            .arg(&out)
            .arg("--out")
            .arg(dir.path().join("trk")),
    );
    assert!(err.contains("reads 4 appearance rows"), "{err}");
    // A network override that does not exist names the fields.
    let err = failure_stderr(
        tnt()
            .arg("train")
            .arg(&sim)
            .args(["--net-set", "chanels=[1,2,3]", "--steps", "1", "--out"])
            .arg(dir.path().join("x.safetensors")),
    );
    assert!(
        err.contains("no field `chanels`") && err.contains("channels"),
        "{err}"
    );
    // Appearance options without appearance rows are an error, not silently ignored.
    let err = failure_stderr(
        tnt()
            .arg("train")
            .arg(&sim)
            .args(["--simulate-appearance", "--steps", "1", "--out"])
            .arg(dir.path().join("y.safetensors")),
    );
    assert!(err.contains("need --appearance-rows"), "{err}");
}

#[test]
fn appearance_models_validate_on_held_out_sequences_with_images() {
    let pets = shared().join("MOT15/train/PETS09-S2L1");
    let dir = tempfile::tempdir().unwrap();
    let frames = ["--frames", "1..100", "--val-frames", "640..700"];
    let fit = |arch: &str, extra: &[&str]| -> String {
        let o = tnt()
            .arg("-v")
            .arg("train")
            .arg(&pets)
            .args(["--arch", arch, "--edge-rounds", "1"])
            .args(frames)
            .arg("--val-data")
            .arg(&pets)
            .args(extra)
            .arg("--reid-model")
            .arg(checkpoint())
            .arg("--cache-dir")
            .arg(dir.path().join("cache"))
            .arg("--out")
            .arg(dir.path().join(format!("{arch}.toml")))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{err}");
        err
    };
    // The number of edges on the line that starts with `prefix`.
    let edges = |err: &str, prefix: &str| -> usize {
        let line = err
            .lines()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no `{prefix}` line in {err}"));
        line[prefix.len()..]
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let app = fit("appearance", &[]);
    let lin = fit("linear", &[]);
    // The appearance model is scored on the held-out frames' tracker edges, the same edges the
    // location model sees there.
    let val = "val edges (640..=700 of PETS09-S2L1)";
    let n = edges(&app, &format!("{val}, with appearance: "));
    assert!(n > 5, "{app}");
    assert_eq!(n, edges(&lin, &format!("{val}: ")), "{app}\n{lin}");
    // Only the frames read were embedded: 1..100 and 640..700, not the 795 frames' 5,578 boxes,
    // and of those only the detections that pass the filtering (1,119 boxes lie in these frames;
    // 786 of them pass).
    let needed: usize = app
        .lines()
        .filter(|l| l.contains("embeddings") && l.contains("needed="))
        .map(|l| {
            let at = &l[l.find("needed=").unwrap() + 7..];
            at.split(' ').next().unwrap().parse::<usize>().unwrap()
        })
        .sum();
    assert!(needed > 500 && needed < 1000, "{app}");
    // TrackletNet with appearance rows validates on a held-out sequence's real embeddings,
    // through the training PCA; one without frame images stops the run before any embedding.
    let real = shared().join("MOT17-mini/train/MOT17-05-FRCNN");
    let held = shared().join("MOT17-mini/train/MOT17-09-FRCNN");
    let rows = |val: &Path| {
        tnt()
            .arg("train")
            .arg(&real)
            .args([
                "--appearance-rows",
                "4",
                "--frames",
                "all",
                "--val-frames",
                "all",
            ])
            .args(["--val-pairs", "32", "--steps", "2", "--reid-model"])
            .arg(checkpoint())
            .arg("--cache-dir")
            .arg(dir.path().join("cache"))
            .arg("--val-data")
            .arg(val)
            .arg("--out")
            .arg(dir.path().join("rows.safetensors"))
            .output()
            .unwrap()
    };
    let o = rows(&held);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("pairs from all of MOT17-09-FRCNN"), "{err}");
    assert!(err.contains("val edges: none"), "{err}");
    let o = rows(&shared().join("MOT17/train/MOT17-09-FRCNN"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("MOT17/train/MOT17-09-FRCNN: no frame images"),
        "{err}"
    );
    assert!(!err.contains("whitened PCA"), "{err}");
}
