//! Re-ID network checks on the real checkpoint and real PETS09-S2L1 frames: import (legacy `.t7`
//! and zip `.pt`, corrupt, truncated and mismatched files), agreement with an independent NumPy
//! forward pass, and the embedding cache being reused and invalidated.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use safetensors::tensor::{Dtype, TensorView};
use tnt_reid::crop::{crop_into, CROP_LEN};
use tnt_reid::{decode, Embedder, ReidError, ReidWeights, DIM};

fn shared() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared");
    assert!(
        p.join("models/deepsort-reid-market1501.t7").is_file()
            && p.join("data/MOT15/train/PETS09-S2L1/img1/000001.jpg")
                .is_file(),
        "shared model or PETS09-S2L1 frames missing under {}",
        p.display()
    );
    p
}

fn checkpoint() -> PathBuf {
    shared().join("models/deepsort-reid-market1501.t7")
}

fn pets() -> PathBuf {
    shared().join("data/MOT15/train/PETS09-S2L1")
}

fn weights() -> ReidWeights {
    ReidWeights::from_torch(&checkpoint()).expect("import the shared checkpoint")
}

fn cosine(a: &[f32], b: &[f32]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| *x as f64 * *y as f64).sum();
    let na: f64 = a.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
    let nb: f64 = b.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
    dot / (na * nb)
}

#[test]
fn legacy_checkpoint_imports_and_round_trips_through_safetensors() {
    let w = weights();
    assert_eq!(w.convs.len(), tnt_reid::conv_list().len());
    assert_eq!(w.convs.len(), 20);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("reid.safetensors");
    w.save(&p).unwrap();
    let back = ReidWeights::load(&p).unwrap();
    assert_eq!(back, w);
    assert_eq!(back.fingerprint(), w.fingerprint());
    // Deterministic bytes.
    assert_eq!(std::fs::read(&p).unwrap(), w.to_bytes().unwrap());
}

#[test]
fn bad_checkpoints_are_clear_errors_naming_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    // Truncated legacy file.
    let bytes = std::fs::read(checkpoint()).unwrap();
    let t = dir.path().join("truncated.t7");
    std::fs::write(&t, &bytes[..bytes.len() / 3]).unwrap();
    let e = ReidWeights::from_torch(&t).unwrap_err().to_string();
    assert!(e.contains("truncated.t7"), "{e}");
    // Garbage.
    let g = dir.path().join("garbage.pt");
    std::fs::write(&g, b"this is not a checkpoint").unwrap();
    let e = ReidWeights::from_torch(&g).unwrap_err();
    assert!(matches!(e, ReidError::Checkpoint { .. }), "{e}");
    // A zip-format checkpoint whose stem has the wrong shape: names the tensor.
    let z = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/wrong-shape.pt");
    let e = ReidWeights::from_torch(&z).unwrap_err().to_string();
    assert!(
        e.contains("conv.0.weight") && e.contains("[64, 3, 3, 3]"),
        "{e}"
    );
    // Our safetensors file with one tensor of the wrong shape.
    let w = weights();
    let mut bad = w.clone();
    let c = bad.convs.get_mut("layer3.1.conv2").unwrap();
    c.spec.cout = 255;
    c.weight.truncate(255 * 256 * 9);
    c.bias.truncate(255);
    let p = dir.path().join("bad.safetensors");
    bad.save(&p).unwrap();
    let e = ReidWeights::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("layer3.1.conv2.weight") && e.contains("bad.safetensors"),
        "{e}"
    );
    // A TrackletNet-like file without our format tag.
    let v = [0u8; 4];
    let view = TensorView::new(Dtype::F32, vec![1], &v).unwrap();
    let bytes = safetensors::serialize(vec![("x".to_string(), view)], None).unwrap();
    let p = dir.path().join("other.safetensors");
    std::fs::write(&p, bytes).unwrap();
    let e = ReidWeights::load(&p).unwrap_err();
    assert!(matches!(e, ReidError::Format { .. }), "{e}");
}

/// Real crops from PETS09-S2L1 frame 1 and 400 (including boxes cut by the image border).
fn real_crops(n: usize) -> Vec<f32> {
    let seq = tnt_mot::SeqDir::open(&pets()).unwrap();
    let dets = tnt_mot::records::load_detections(&seq.det_path(), None).unwrap();
    let mut crops = Vec::new();
    for frame in [1u32, 400] {
        let (w, h, rgb) = decode(&seq.image_path(frame)).unwrap();
        let mut boxes: Vec<_> = dets
            .iter()
            .filter(|d| d.frame == frame)
            .map(|d| d.bbox)
            .collect();
        // A box hanging over the left/top corner and one over the right border.
        boxes.push(tnt_mot::records::BBox::new(-20.0, -30.0, 60.0, 140.0));
        boxes.push(tnt_mot::records::BBox::new(740.0, 300.0, 60.0, 150.0));
        for b in boxes.into_iter().take(n / 2) {
            let mut c = vec![0.0f32; CROP_LEN];
            crop_into(&rgb, w, h, (b.x, b.y, b.w, b.h), &mut c);
            crops.extend(c);
        }
    }
    crops
}

fn oracle_python() -> String {
    let py = std::env::var("TNT_ORACLE_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&py)
        .args(["-c", "import numpy"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(
        ok,
        "the NumPy oracle needs `{py}` with numpy (pip install numpy, or set TNT_ORACLE_PYTHON)"
    );
    py
}

#[test]
fn embeddings_agree_with_the_numpy_oracle_on_real_crops() {
    let py = oracle_python();
    let crops = real_crops(12);
    let n = crops.len() / CROP_LEN;
    assert!(n >= 8, "{n} crops");
    let w = weights();
    let dev = tnt_reid::cpu_device();
    let burn = Embedder::with_backend(&w, &dev, false);
    assert_eq!(burn.backend(), "burn");
    let ours = burn.embed_crops(&crops);
    assert_eq!(ours.len(), n * DIM);
    // The native CPU network: bf16 where this CPU has AVX-512 BF16 (it must stay within cosine
    // 0.999), else i16 where it has AVX2 and FMA (within 0.9999, as burn's fp32).
    let fast = Embedder::with_backend(&w, &dev, true);
    let fast_emb = (fast.backend() != "burn").then(|| fast.embed_crops(&crops));
    let fast_floor = if fast.backend() == "bf16-avx512" {
        0.999
    } else {
        0.9999
    };
    // The oracle reads the checkpoint's raw, unfolded tensors.
    let dir = tempfile::tempdir().unwrap();
    let raw = tnt_reid::torch_tensors(&checkpoint()).unwrap();
    let bytes: HashMap<String, (Vec<usize>, Vec<u8>)> = raw
        .into_iter()
        .map(|(k, (s, v))| (k, (s, v.iter().flat_map(|x| x.to_le_bytes()).collect())))
        .collect();
    let views: Vec<(String, TensorView)> = bytes
        .iter()
        .map(|(k, (s, b))| {
            (
                k.clone(),
                TensorView::new(Dtype::F32, s.clone(), b).unwrap(),
            )
        })
        .collect();
    let rawp = dir.path().join("raw.safetensors");
    std::fs::write(&rawp, safetensors::serialize(views, None).unwrap()).unwrap();
    let cp = dir.path().join("crops.f32");
    std::fs::write(
        &cp,
        crops
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    let op = dir.path().join("oracle.f32");
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/oracle/reid_numpy.py");
    let out = Command::new(&py)
        .arg(&script)
        .args([&rawp, &cp])
        .arg(n.to_string())
        .arg(&op)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "oracle failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let theirs: Vec<f32> = std::fs::read(&op)
        .unwrap()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(theirs.len(), n * DIM);
    let mut worst = 1.0f64;
    for i in 0..n {
        let c = cosine(
            &ours[i * DIM..(i + 1) * DIM],
            &theirs[i * DIM..(i + 1) * DIM],
        );
        worst = worst.min(c);
    }
    assert!(
        worst >= 0.9999,
        "worst cosine of fp32 burn to the NumPy oracle {worst}"
    );
    if let Some(f) = &fast_emb {
        let worst = (0..n)
            .map(|i| cosine(&f[i * DIM..(i + 1) * DIM], &theirs[i * DIM..(i + 1) * DIM]))
            .fold(1.0f64, f64::min);
        assert!(
            worst >= fast_floor,
            "worst cosine of the {} network to the NumPy oracle {worst}",
            fast.backend()
        );
    } else {
        eprintln!(
            "note: this CPU lacks AVX-512 BF16 and AVX2 + FMA; only the burn network was checked"
        );
    }
    // And the embeddings are informative: different people are not all the same vector.
    let c01 = cosine(&ours[..DIM], &ours[DIM..2 * DIM]);
    assert!(c01 < 0.99, "two different crops embed alike: {c01}");
}

/// Checks a native network's `embed` against burn on real crops (cosine 0.99999 or more) and for
/// any batch: one crop alone, three (rows that do not fill the 6-row kernel) and the crops in
/// reverse order give the same vectors, bit for bit (each output pixel's sums run in the same
/// order whatever the batch, and activations are scaled per image), and no crops give none.
/// Also embeds a crop of +-1,000 values, far outside the normalised range: it must stay finite
/// and within cosine 0.999 of burn (no overflow).
#[cfg(target_arch = "x86_64")]
fn check_native_network(embed: impl Fn(&[f32], usize) -> Vec<f32>) {
    let w = weights();
    let burn = Embedder::with_backend(&w, &tnt_reid::cpu_device(), false);
    let crops = real_crops(10);
    let n = crops.len() / CROP_LEN;
    let reference = burn.embed_crops(&crops);
    let all = embed(&crops, n);
    assert_eq!(all.len(), n * DIM);
    for i in 0..n {
        let c = cosine(
            &all[i * DIM..(i + 1) * DIM],
            &reference[i * DIM..(i + 1) * DIM],
        );
        assert!(c >= 0.99999, "crop {i}: cosine {c} to burn");
    }
    for k in [1, 3] {
        assert_eq!(
            embed(&crops[..k * CROP_LEN], k),
            all[..k * DIM],
            "{k} crops"
        );
    }
    let rev: Vec<f32> = crops.chunks(CROP_LEN).rev().flatten().copied().collect();
    let back = embed(&rev, n);
    for i in 0..n {
        assert_eq!(
            back[(n - 1 - i) * DIM..(n - i) * DIM],
            all[i * DIM..(i + 1) * DIM],
            "crop {i} in reverse order"
        );
    }
    let wild: Vec<f32> = (0..CROP_LEN)
        .map(|i| if (i * 7919) % 3 == 0 { 1000.0 } else { -1000.0 })
        .collect();
    let ours = embed(&wild, 1);
    assert!(ours.iter().all(|v| v.is_finite()));
    let c = cosine(&ours, &burn.embed_crops(&wild));
    assert!(c >= 0.999, "a wild crop: cosine {c} to burn");
    assert!(embed(&[], 0).is_empty());
}

#[cfg(target_arch = "x86_64")]
#[test]
fn the_fp32_network_matches_burn_for_any_batch_size() {
    let Some(net) = tnt_reid::Fp32Net::new(&weights()) else {
        eprintln!("note: this CPU lacks AVX2 + FMA; the fp32 network was not checked");
        return;
    };
    check_native_network(|c, n| net.embed(c, n));
}

#[cfg(target_arch = "x86_64")]
#[test]
fn the_i16_network_matches_burn_for_any_batch_size() {
    let Some(net) = tnt_reid::I16Net::new(&weights()) else {
        eprintln!("note: this CPU lacks AVX2 + FMA; the i16 network was not checked");
        return;
    };
    check_native_network(|c, n| net.embed(c, n));
}

fn mini_seq(dir: &Path, det: &str) -> tnt_mot::SeqDir {
    std::fs::create_dir_all(dir.join("img1")).unwrap();
    std::fs::create_dir_all(dir.join("det")).unwrap();
    std::fs::write(
        dir.join("seqinfo.ini"),
        "[Sequence]\nname=MINI\nimDir=img1\nframeRate=7\nseqLength=2\nimWidth=768\nimHeight=576\nimExt=.jpg\n",
    )
    .unwrap();
    for f in [1, 2] {
        let name = format!("{f:06}.jpg");
        std::fs::copy(
            pets().join("img1").join(&name),
            dir.join("img1").join(&name),
        )
        .unwrap();
    }
    std::fs::write(dir.join("det/det.txt"), det).unwrap();
    tnt_mot::SeqDir::open(dir).unwrap()
}

#[test]
fn the_cache_is_reused_and_invalidated_by_new_detections() {
    let tmp = tempfile::tempdir().unwrap();
    let det = "1,-1,530,120,25,70,0.9\n1,-1,-10,200,40,90,0.8\n2,-1,532,121,25,70,0.9\n";
    let seq = mini_seq(&tmp.path().join("MINI"), det);
    let cache = tmp.path().join("cache");
    let e = Embedder::new(&weights(), &tnt_reid::cpu_device());
    let load = |seq: &tnt_mot::SeqDir| {
        let dets = tnt_mot::records::load_detections(&seq.det_path(), None).unwrap();
        let (v, computed) = e
            .sequence_embeddings(seq, &seq.det_path(), &dets, None, Some(&cache), &|_, _| {})
            .unwrap();
        (v, computed == 0)
    };
    let (a, cached) = load(&seq);
    assert!(!cached);
    assert_eq!(a.len(), 3 * DIM);
    // The same box in consecutive frames embeds alike, unlike the border box.
    assert!(cosine(&a[..DIM], &a[2 * DIM..]) > cosine(&a[..DIM], &a[DIM..2 * DIM]));
    let (b, cached) = load(&seq);
    assert!(cached, "second run must read the cache");
    assert_eq!(a, b);
    // A changed detection file is a new key: recomputed, and the first row now differs.
    std::fs::write(
        seq.det_path(),
        "1,-1,100,120,25,70,0.9\n1,-1,-10,200,40,90,0.8\n2,-1,532,121,25,70,0.9\n",
    )
    .unwrap();
    let (c, cached) = load(&seq);
    assert!(!cached);
    assert_ne!(a[..DIM], c[..DIM]);
    assert_eq!(a[DIM..], c[DIM..]);
    // A damaged cache file is an error naming it, not a panic or silent garbage.
    let files: Vec<_> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 2);
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        std::fs::write(f, &bytes[..100]).unwrap();
    }
    let dets = tnt_mot::records::load_detections(&seq.det_path(), None).unwrap();
    let err = e
        .sequence_embeddings(&seq, &seq.det_path(), &dets, None, Some(&cache), &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains(".emb") && err.contains("delete it"), "{err}");
}

#[test]
fn only_the_needed_rows_are_computed_and_the_cache_fills_in() {
    let tmp = tempfile::tempdir().unwrap();
    let det = "1,-1,530,120,25,70,0.9\n1,-1,-10,200,40,90,0.8\n2,-1,532,121,25,70,0.9\n";
    let seq = mini_seq(&tmp.path().join("MINI"), det);
    let dets = tnt_mot::records::load_detections(&seq.det_path(), None).unwrap();
    let cache = tmp.path().join("cache");
    let e = Embedder::new(&weights(), &tnt_reid::cpu_device());
    let full = e.embed_detections(&seq, &dets, &|_| {}).unwrap();
    let seen = std::sync::Mutex::new(Vec::new());
    let load = |needed: Option<&[bool]>, cache: Option<&Path>| {
        seen.lock().unwrap().clear();
        e.sequence_embeddings(&seq, &seq.det_path(), &dets, needed, cache, &|k, n| {
            seen.lock().unwrap().push((k, n))
        })
        .unwrap()
    };
    // The native networks give a row the same bits whatever else is in its batch.
    let same = |a: &[f32], b: &[f32]| {
        if e.backend() == "burn" {
            cosine(a, b) > 0.99999
        } else {
            a == b
        }
    };
    // Two of three rows: those two computed, the third left zero; without a cache as well.
    for c in [None, Some(cache.as_path())] {
        let (v, computed) = load(Some(&[true, false, true]), c);
        assert_eq!(computed, 2);
        assert_eq!(seen.lock().unwrap().last(), Some(&(2, 2)));
        assert!(same(&v[..DIM], &full[..DIM]) && same(&v[2 * DIM..], &full[2 * DIM..]));
        assert!(v[DIM..2 * DIM].iter().all(|&x| x == 0.0));
    }
    // Every row: only the missing one is computed, and the cache then holds all three.
    let (v, computed) = load(None, Some(cache.as_path()));
    assert_eq!(computed, 1);
    assert!(same(&v, &full));
    let (w, computed) = load(None, Some(cache.as_path()));
    assert_eq!((computed, w), (0, v));
}
