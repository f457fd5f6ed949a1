//! The camera-motion cache: round trip, key mismatch, damage.

use tnt_geom::cache::{load, save};
use tnt_geom::{Mat3, MotionKind, PairMotion};

#[test]
fn estimates_round_trip_and_a_damaged_file_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("seq.cam");
    let m = vec![
        PairMotion::unknown(3),
        PairMotion {
            kind: MotionKind::Epipolar,
            h: Mat3::new(1.0, 0.1, 3.0, 0.0, 1.0, -2.0, 1e-5, 0.0, 1.0),
            f: Some(Mat3::new(0.0, -1e-3, 0.2, 1e-3, 0.0, -0.5, -0.2, 0.5, 0.0)),
            matches: 500,
            h_inliers: 300,
            f_inliers: 420,
        },
    ];
    assert!(load(&p, 7).unwrap().is_none(), "missing file");
    save(&p, 7, &m).unwrap();
    assert_eq!(load(&p, 7).unwrap().unwrap(), m);
    assert!(load(&p, 8).unwrap().is_none(), "other key");
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() - 5]).unwrap();
    let e = load(&p, 7).unwrap_err().to_string();
    assert!(e.contains("truncated") && e.contains("seq.cam"), "{e}");
    std::fs::write(&p, b"garbage garbage garbage").unwrap();
    assert!(load(&p, 7).is_err());
}
