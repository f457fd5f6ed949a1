//! `tnt synth moving-camera`, `tnt track --motion` and `tnt bench camera` end to end on real frames.

mod common;

use common::{shared, tnt};
use tnt_geom::synth::{clip_visible, warp_box};
use tnt_geom::Mat3;
use tnt_mot::BBox;

fn rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .collect()
}

#[test]
fn a_generated_moving_camera_sequence_carries_ground_truth_exactly_and_tracks() {
    let src = shared().join("MOT17-mini/train/MOT17-05-FRCNN");
    let dir = tempfile::tempdir().unwrap();
    tnt()
        .args(["synth", "moving-camera"])
        .arg(&src)
        .arg("--out")
        .arg(dir.path())
        .args(["--speed", "10", "--name", "CAM-05"])
        .assert()
        .success();
    let seq = dir.path().join("CAM-05");
    for f in [
        "seqinfo.ini",
        "img1/000001.jpg",
        "gt/gt.txt",
        "det/det.txt",
        "camera.txt",
    ] {
        assert!(seq.join(f).is_file(), "{f} missing");
    }
    // camera.txt's transforms applied to the source ground truth give the written ground truth.
    let cams: Vec<Mat3> = rows(
        &std::fs::read_to_string(seq.join("camera.txt"))
            .unwrap()
            .lines()
            .skip(1)
            .collect::<Vec<_>>()
            .join("\n"),
    )
    .iter()
    .map(|r| Mat3::from_row_slice(&r[1..10]))
    .collect();
    let ini = std::fs::read_to_string(seq.join("seqinfo.ini")).unwrap();
    assert!(
        ini.contains("name=CAM-05") && ini.contains("imWidth=640"),
        "{ini}"
    );
    let src_gt = rows(&std::fs::read_to_string(src.join("gt/gt.txt")).unwrap());
    let out_gt = rows(&std::fs::read_to_string(seq.join("gt/gt.txt")).unwrap());
    let want: Vec<Vec<f64>> = src_gt
        .iter()
        .filter_map(|r| {
            let b = warp_box(&cams[r[0] as usize - 1], &BBox::new(r[2], r[3], r[4], r[5]))?;
            let c = clip_visible(&b, 640.0, 480.0, 0.3)?;
            let mut o = r.clone();
            o[2..6].copy_from_slice(&[c.x, c.y, c.w, c.h]);
            Some(o)
        })
        .collect();
    assert!(want.len() > src_gt.len() / 3, "most boxes stay in view");
    assert_eq!(want.len(), out_gt.len());
    for (w, o) in want.iter().zip(&out_gt) {
        for (a, b) in w.iter().zip(o) {
            assert!((a - b).abs() < 0.006, "{w:?} vs {o:?}");
        }
    }
    // The camera moves: frame 1 and the last frame differ by the path.
    assert!((cams[0] - cams[cams.len() - 1]).norm() > 1.0);

    // Tracking with compensation caches the estimates; velocity needs none.
    let cache = tempfile::tempdir().unwrap();
    for m in ["auto", "velocity", "epipolar", "homography"] {
        let run = tnt()
            .env("TNT_CACHE_DIR", cache.path())
            .arg("track")
            .arg(&seq)
            .args(["--appearance", "off", "--motion", m, "--eval", "--out"])
            .arg(dir.path().join(format!("out-{m}")))
            .assert()
            .success();
        assert!(dir.path().join(format!("out-{m}/CAM-05.txt")).is_file());
        // The summary says where compensation came from: the frames, or none with velocity.
        let err = String::from_utf8_lossy(&run.get_output().stderr).into_owned();
        let line = err.lines().find(|l| l.starts_with("CAM-05")).unwrap_or("");
        let want = if m == "velocity" { "static" } else { "frames" };
        assert!(line.ends_with(want), "{m}: {line}");
    }
    let cached: Vec<_> = std::fs::read_dir(cache.path().join("camera"))
        .unwrap()
        .collect();
    assert_eq!(cached.len(), 1, "one cache file for the sequence");
    // A run over some frames estimates only the pairs between them; a later run over all frames
    // estimates the rest and writes the same file as the run that estimated every pair at once.
    let part = tempfile::tempdir().unwrap();
    let track = |frames: &str, out: &str| -> String {
        let run = tnt()
            .env("TNT_CACHE_DIR", part.path())
            .args(["-v", "track"])
            .arg(&seq)
            .args(["--appearance", "off", "--frames", frames, "--out"])
            .arg(dir.path().join(out))
            .assert()
            .success();
        // The log without its colours.
        let err = String::from_utf8_lossy(&run.get_output().stderr).into_owned();
        let mut plain = String::new();
        let mut chars = err.chars();
        while let Some(c) = chars.next() {
            if c == '\u{1b}' {
                chars.by_ref().find(|&c| c == 'm');
            } else {
                plain.push(c);
            }
        }
        plain
    };
    let log = track("4..6", "out-part");
    assert!(log.contains("pairs=5 estimated=2"), "{log}");
    let log = track("all", "out-all");
    assert!(log.contains("pairs=5 estimated=3"), "{log}");
    assert_eq!(
        std::fs::read(dir.path().join("out-all/CAM-05.txt")).unwrap(),
        std::fs::read(dir.path().join("out-auto/CAM-05.txt")).unwrap()
    );
    assert!(track("all", "out-again").contains("camera motion from the cache"));
    let out = tnt()
        .arg("track")
        .arg(&seq)
        .args(["--motion", "sideways", "--out"])
        .arg(dir.path())
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        err.contains("expected auto, epipolar, homography or velocity"),
        "{err}"
    );

    // The benchmark prints stage times and the association errors of every mode.
    let out = tnt().args(["bench", "camera"]).arg(&seq).assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    for w in ["ms/pair", "velocity", "auto", "FDR", "FNR", "truth"] {
        assert!(text.contains(w), "{w} missing from:\n{text}");
    }
    // The exact camera never links fewer true pairs than no compensation at speed 10.
    let fns = |mode: &str| -> u64 {
        let l = text
            .lines()
            .find(|l| l.trim_start().starts_with(mode))
            .unwrap();
        let v: Vec<&str> = l.split_whitespace().collect();
        v[v.iter().position(|w| *w == "FN").unwrap() + 1]
            .parse()
            .unwrap()
    };
    assert!(fns("truth") <= fns("velocity"), "{text}");
    // The matcher comparison runs on the same sequence, with the exact camera's H error.
    let out = tnt()
        .args(["bench", "features", "--pairs", "2"])
        .arg(&seq)
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    for w in ["orb", "sift", "lk-flow", "F err own", "H err"] {
        assert!(text.contains(w), "{w} missing from:\n{text}");
    }
    // A broken camera.txt is named with its line.
    let cam = std::fs::read_to_string(seq.join("camera.txt")).unwrap();
    let broken: Vec<&str> = cam
        .lines()
        .enumerate()
        .map(|(i, l)| if i == 2 { "2,1,0,0" } else { l })
        .collect();
    std::fs::write(seq.join("camera.txt"), broken.join("\n")).unwrap();
    let out = tnt().args(["bench", "camera"]).arg(&seq).assert().failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("camera.txt:3"), "{err}");
}

#[test]
fn synth_rejects_a_sequence_without_images_and_bad_rows_name_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = tnt()
        .args(["synth", "moving-camera"])
        .arg(shared().join("MOT17/train/MOT17-02-FRCNN"))
        .arg("--out")
        .arg(dir.path())
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("no frame images"), "{err}");
    // A copy of a real sequence with one broken gt row.
    let src = shared().join("MOT17-mini/train/MOT17-05-FRCNN");
    let seq = dir.path().join("BROKEN");
    std::fs::create_dir_all(seq.join("gt")).unwrap();
    std::fs::create_dir_all(seq.join("img1")).unwrap();
    std::fs::copy(src.join("seqinfo.ini"), seq.join("seqinfo.ini")).unwrap();
    for f in 1..=2 {
        let n = format!("img1/{f:06}.jpg");
        std::fs::copy(src.join(&n), seq.join(&n)).unwrap();
    }
    let ini = std::fs::read_to_string(seq.join("seqinfo.ini")).unwrap();
    let ini: String = ini
        .lines()
        .map(|l| {
            if l.starts_with("seqLength") {
                "seqLength=2".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(seq.join("seqinfo.ini"), ini).unwrap();
    std::fs::write(
        seq.join("gt/gt.txt"),
        "1,1,10,10,20,40,1,1,1\n2,1,x,10,20,40,1,1,1\n",
    )
    .unwrap();
    let out = tnt()
        .args(["synth", "moving-camera"])
        .arg(&seq)
        .arg("--out")
        .arg(dir.path().join("o"))
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        err.contains("gt.txt:2") && err.contains("column 3"),
        "{err}"
    );
    assert!(
        !dir.path().join("o/BROKEN-cam4").exists(),
        "no half-written sequence"
    );
    // Frames of another size than seqinfo.ini's: the detections' pixels are not the frames'.
    std::fs::create_dir_all(seq.join("det")).unwrap();
    std::fs::write(seq.join("det/det.txt"), "1,-1,10,10,20,40,0.9\n").unwrap();
    let ini = std::fs::read_to_string(seq.join("seqinfo.ini")).unwrap();
    std::fs::write(
        seq.join("seqinfo.ini"),
        ini.replace("imWidth=640", "imWidth=320"),
    )
    .unwrap();
    let err = common::failure_stderr(
        tnt()
            .arg("track")
            .arg(&seq)
            .arg("--out")
            .arg(dir.path().join("t")),
    );
    assert!(
        err.contains("000001.jpg: the frame is 640x480, but")
            && err.contains("gives imWidth=320 imHeight=480"),
        "{err}"
    );
}
