//! `tnt import`: a video and its detections become a sequence folder that `tnt track` reads, the
//! frames exact when asked for PNG, with clear errors and nothing half-written; `tnt track VIDEO`
//! does the same in one step.

mod common;

use std::path::Path;

use common::{failure_stderr, tnt};

fn have_ffmpeg() -> bool {
    std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Frame `f` of the test clip: a yellow block moving right over a dark blue field.
fn frame(f: u32) -> image::RgbImage {
    image::RgbImage::from_fn(96, 64, |x, y| {
        if (20..40).contains(&y) && (5 * f..5 * f + 16).contains(&x) {
            image::Rgb([250, 200, 10])
        } else {
            image::Rgb([0, 0, 40])
        }
    })
}

/// Encodes frames 1..=10 at 10 fps as a lossless FFV1 video `dir/clip.mkv`.
fn clip(dir: &Path) -> std::path::PathBuf {
    let src = dir.join("src");
    std::fs::create_dir_all(&src).unwrap();
    for f in 1..=10 {
        frame(f).save(src.join(format!("{f:06}.png"))).unwrap();
    }
    let video = dir.join("clip.mkv");
    let ok = std::process::Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-framerate", "10", "-i"])
        .arg(src.join("%06d.png"))
        .args(["-c:v", "ffv1"])
        .arg(&video)
        .status()
        .unwrap();
    assert!(ok.success());
    video
}

#[test]
fn a_video_becomes_a_sequence_that_tracks() {
    if !have_ffmpeg() {
        eprintln!("no ffmpeg on PATH: only the error path is checked (below)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let video = clip(dir.path());
    let mut det = String::new();
    for f in 1..=10 {
        det.push_str(&format!("{f},-1,{},20,16,20,0.9\n", 5 * f));
    }
    let det_file = dir.path().join("dets.txt");
    std::fs::write(&det_file, &det).unwrap();
    let seq = dir.path().join("seqs/street");
    tnt()
        .arg("import")
        .arg(&video)
        .arg("--det")
        .arg(&det_file)
        .arg("--png")
        .arg("--out")
        .arg(&seq)
        .assert()
        .success();
    let ini = std::fs::read_to_string(seq.join("seqinfo.ini")).unwrap();
    for want in [
        "name=street",
        "seqLength=10",
        "imWidth=96",
        "imHeight=64",
        "frameRate=10",
        "imExt=.png",
    ] {
        assert!(ini.lines().any(|l| l == want), "{want} in {ini}");
    }
    // Every frame, exactly, in order.
    for f in 1..=10 {
        let got = image::open(seq.join(format!("img1/{f:06}.png")))
            .unwrap()
            .to_rgb8();
        assert!(got == frame(f), "frame {f} differs");
    }
    assert!(!seq.join("img1/000011.png").exists());
    assert_eq!(
        std::fs::read_to_string(seq.join("det/det.txt")).unwrap(),
        det
    );
    // The folder is a sequence: tracked with its frames, one identity for the one block.
    let out = dir.path().join("out");
    tnt()
        .arg("track")
        .arg(&seq)
        .arg("--out")
        .arg(&out)
        .args(["--appearance", "off"])
        .assert()
        .success();
    let res = std::fs::read_to_string(out.join("street.txt")).unwrap();
    let ids: std::collections::BTreeSet<&str> =
        res.lines().map(|l| l.split(',').nth(1).unwrap()).collect();
    assert_eq!((res.lines().count(), ids.len()), (10, 1), "{res}");
    // `tnt track VIDEO --det FILE` does the same in one step, its frames in a temporary folder
    // that is gone afterwards; without --det it says what it needs.
    // A folder left by a killed run (its owner process is gone) is removed first; one whose
    // owner still runs, and one that names no owner, are not.
    let tmp = dir.path().join("tmp");
    let mut dead = std::process::Command::new("true").spawn().unwrap();
    dead.wait().unwrap();
    for (name, owner) in [
        ("tnt-video-dead", Some(dead.id())),
        ("tnt-video-live", Some(std::process::id())),
        ("tnt-video-anon", None),
    ] {
        std::fs::create_dir_all(tmp.join(name).join("seq/img1")).unwrap();
        if let Some(pid) = owner {
            std::fs::write(tmp.join(name).join("owner.pid"), pid.to_string()).unwrap();
        }
    }
    let direct = dir.path().join("direct");
    tnt()
        .env("TMPDIR", &tmp)
        .arg("track")
        .arg(&video)
        .arg("--det")
        .arg(&det_file)
        .arg("--out")
        .arg(&direct)
        .args(["--appearance", "off"])
        .assert()
        .success();
    assert_eq!(
        std::fs::read_to_string(direct.join("clip.txt")).unwrap(),
        res
    );
    let mut left: Vec<String> = std::fs::read_dir(&tmp)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    let expected = if Path::new("/proc/self").exists() {
        vec!["tnt-video-anon", "tnt-video-live"]
    } else {
        vec!["tnt-video-anon", "tnt-video-dead", "tnt-video-live"]
    };
    assert_eq!(
        left, expected,
        "frames removed, and only the stale folder with them"
    );
    let err = failure_stderr(tnt().arg("track").arg(&video).arg("--out").arg(&direct));
    assert!(
        err.contains("a video needs its detections: --det FILE"),
        "{err}"
    );

    // A detection past the video's end, or a bad line, is named, and nothing is left behind.
    std::fs::write(&det_file, "11,-1,5,20,16,20,0.9\n").unwrap();
    let late = dir.path().join("seqs/late");
    let err = failure_stderr(
        tnt()
            .arg("import")
            .arg(&video)
            .arg("--det")
            .arg(&det_file)
            .arg("--out")
            .arg(&late),
    );
    assert!(
        err.contains("dets.txt:1: frame 11 is outside 1..=10"),
        "{err}"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path().join("seqs"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("street")],
        "no temporary left"
    );
    // An existing folder is not overwritten; a file that is no video is ffmpeg's error.
    let err = failure_stderr(tnt().arg("import").arg(&video).arg("--out").arg(&seq));
    assert!(err.contains("already exists"), "{err}");
    let junk = dir.path().join("junk.mp4");
    std::fs::write(&junk, "not a video").unwrap();
    let err = failure_stderr(
        tnt()
            .arg("import")
            .arg(&junk)
            .arg("--out")
            .arg(dir.path().join("j")),
    );
    assert!(err.contains("ffmpeg could not decode"), "{err}");
    assert!(err.contains("junk.mp4"), "{err}");
    // A text file, which ffmpeg would draw as frames of characters, is refused by name.
    let text = dir.path().join("dets.txt");
    // (ffmpeg probes a few hundred bytes before it takes a file for text.)
    let lines: String = (1..100)
        .map(|f| format!("{f},-1,10,10,20,40,0.9\n"))
        .collect();
    std::fs::write(&text, lines).unwrap();
    let err = failure_stderr(
        tnt()
            .arg("import")
            .arg(&text)
            .arg("--out")
            .arg(dir.path().join("t")),
    );
    assert!(
        err.contains("dets.txt: ffmpeg reads this file as text"),
        "{err}"
    );
    assert!(!dir.path().join("t").exists());
}

#[test]
fn without_ffmpeg_the_error_says_to_install_it() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("clip.mp4");
    std::fs::write(&video, "stand-in bytes: ffmpeg is never reached").unwrap();
    let err = failure_stderr(
        tnt()
            .env("PATH", dir.path())
            .arg("import")
            .arg(&video)
            .arg("--out")
            .arg(dir.path().join("seq")),
    );
    assert!(err.contains("install ffmpeg"), "{err}");
    assert!(!dir.path().join("seq").exists());
}
