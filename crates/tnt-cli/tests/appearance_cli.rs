//! Appearance end to end: `tnt models import`, `tnt embed` and its cache, and `tnt track` with
//! appearance on PETS09-S2L1's second half staying above a floor and above location-only.

mod common;

use std::path::{Path, PathBuf};

use common::{json_output, shared, tnt};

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
    let o = tnt()
        .args(["models", "import"])
        .arg(&bad)
        .arg("-o")
        .arg(dir.path().join("x.safetensors"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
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
    let (h_app, i_app) = eval_hota_idf1(&seq, &app);
    let (h_loc, i_loc) = eval_hota_idf1(&seq, &loc);
    // Measured 62.97 / 87.38 with appearance, 53.10 / 68.22 without (ACF detections).
    assert!(
        h_app > 0.60 && i_app > 0.84,
        "with appearance: HOTA {h_app} IDF1 {i_app}"
    );
    assert!(
        h_app > h_loc + 0.05 && i_app > i_loc + 0.10,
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
    let o = tnt()
        .arg("embed")
        .arg(shared().join("MOT17/train/MOT17-02-FRCNN"))
        .arg("--reid-model")
        .arg(checkpoint())
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no frame images"), "{err}");
    // A missing model file is named.
    let o = tnt()
        .arg("embed")
        .arg(shared().join("MOT15/train/PETS09-S2L1"))
        .args(["--reid-model", "/nonexistent/reid.safetensors"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/nonexistent/reid.safetensors"), "{err}");
}
