//! `tnt render`: a result drawn on real frames (and on a canvas without them), atomically, with
//! clear errors.

mod common;

use common::{shared, tnt};

fn pixel(img: &image::RgbImage, x: u32, y: u32) -> [i32; 3] {
    let p = img.get_pixel(x, y).0;
    [p[0] as i32, p[1] as i32, p[2] as i32]
}

fn dist(a: [i32; 3], b: [i32; 3]) -> i32 {
    (0..3).map(|k| (a[k] - b[k]).abs()).max().unwrap()
}

/// The pedestrian rows of `seq`'s ground truth, written as a tracker file in `dir`.
fn gt_as_tracker(seq: &std::path::Path, dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(seq.join("gt/gt.txt")).unwrap();
    let rows: Vec<String> = text
        .lines()
        .filter(|l| {
            let c: Vec<&str> = l.split(',').collect();
            c.len() >= 8 && c[6].trim() == "1" && c[7].trim() == "1"
        })
        .map(|l| {
            format!(
                "{},1,-1,-1,-1",
                l.split(',').take(6).collect::<Vec<_>>().join(",")
            )
        })
        .collect();
    let p = dir.join("gt-tracker.txt");
    std::fs::write(&p, rows.join("\n") + "\n").unwrap();
    p
}

/// `tnt render SEQ --tracker TRK --out OUT` with `extra` arguments.
fn render(
    seq: &std::path::Path,
    trk: &std::path::Path,
    out: &std::path::Path,
    extra: &[&str],
) -> assert_cmd::assert::Assert {
    tnt()
        .arg("render")
        .arg(seq)
        .arg("--tracker")
        .arg(trk)
        .args(extra)
        .arg("--out")
        .arg(out)
        .assert()
}

#[test]
fn boxes_are_drawn_on_the_frames_and_the_rest_is_left_alone() {
    let seq = shared().join("MOT17-mini/train/MOT17-05-FRCNN");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    // The ground truth as the tracker: gt id 1 is at (17, 150, 77, 191) in frame 1 and at
    // (20, 148, 78, 195) in frame 2.
    let trk = gt_as_tracker(&seq, dir.path());
    render(&seq, &trk, &out, &[]).success();
    let names: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
    assert_eq!(names.len(), 6, "one JPEG per frame");
    let drawn = image::open(out.join("000001.jpg")).unwrap().to_rgb8();
    let orig = image::open(seq.join("img1/000001.jpg")).unwrap().to_rgb8();
    assert_eq!(drawn.dimensions(), orig.dimensions());
    // The middle of the top edge of id 1 is painted over, in the same colour in frame 2 (one
    // colour per identity); a point far from every box does not change beyond JPEG noise.
    let edge = pixel(&drawn, 17 + 38, 150);
    assert!(
        dist(edge, pixel(&orig, 17 + 38, 150)) > 60,
        "edge {edge:?} not drawn"
    );
    let next = image::open(out.join("000002.jpg")).unwrap().to_rgb8();
    let edge2 = pixel(&next, 20 + 39, 148);
    assert!(
        dist(edge, edge2) < 40,
        "id 1: {edge:?} in frame 1, {edge2:?} in frame 2"
    );
    let far = (630, 470);
    assert!(dist(pixel(&drawn, far.0, far.1), pixel(&orig, far.0, far.1)) < 25);

    // A second run into the same folder is refused, and a bad tracker file names its line.
    let err = render(&seq, &trk, &out, &[]).failure();
    assert!(String::from_utf8_lossy(&err.get_output().stderr).contains("already exists"));
    let bad = dir.path().join("bad.txt");
    std::fs::write(&bad, "1,1,10,10,20,40\n2,x,10,10,20,40\n").unwrap();
    let err = render(&seq, &bad, &dir.path().join("never"), &[]).failure();
    let msg = String::from_utf8_lossy(&err.get_output().stderr).to_string();
    assert!(msg.contains("bad.txt:2"), "{msg}");
    assert!(!dir.path().join("never").exists(), "nothing half-written");

    // A video needs ffmpeg: written when it is installed, else a clear error.
    let video = dir.path().join("v.mp4");
    let run = render(&seq, &trk, &video, &[]);
    let run = run.get_output();
    let have_ffmpeg = std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success());
    if have_ffmpeg {
        assert!(run.status.success());
        let bytes = std::fs::read(&video).unwrap();
        assert!(bytes.len() > 1000);
        assert_eq!(&bytes[4..8], b"ftyp", "an MP4 container");
    } else {
        assert!(!run.status.success());
        assert!(String::from_utf8_lossy(&run.stderr).contains("install ffmpeg"));
        assert!(!video.exists());
    }
    // A video container it does not write is refused, not taken for a folder's name.
    let webm = dir.path().join("v.webm");
    let err = render(&seq, &trk, &webm, &[]).failure();
    let msg = String::from_utf8_lossy(&err.get_output().stderr).to_string();
    assert!(
        msg.contains("v.webm: tnt render writes H.264 video as .mp4"),
        "{msg}"
    );
    assert!(!webm.exists());
}

#[test]
fn a_sequence_without_frames_is_drawn_on_a_canvas() {
    let seq = shared().join("MOT17/train/MOT17-05-FRCNN");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    let trk = gt_as_tracker(&seq, dir.path());
    render(&seq, &trk, &out, &["--gt", "--frames", "second-half"]).success();
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    // MOT17-05 has 837 frames: the second half is 419-837.
    assert_eq!(names.len(), 419);
    assert_eq!(names[0], "000419.jpg");
    let img = image::open(out.join("000500.jpg")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (640, 480));
    // A JPEG quality outside 1-100 is refused, and nothing is written.
    let bad = dir.path().join("bad");
    let o = render(&seq, &trk, &bad, &["--quality", "101"]).failure();
    let err = String::from_utf8_lossy(&o.get_output().stderr).into_owned();
    assert!(
        err.contains("--quality") && err.contains("1..=100"),
        "{err}"
    );
    assert!(!bad.exists());
}
