//! The camera-motion cache: round trip (pairs not estimated included), the first layout, key
//! mismatch, damage.

use tnt_geom::cache::{load, save};
use tnt_geom::{Mat3, MotionKind, PairMotion};

#[test]
fn estimates_round_trip_and_a_damaged_file_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("seq.cam");
    let m = [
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
    let held: Vec<Option<PairMotion>> = vec![Some(m[0]), None, Some(m[1])];
    save(&p, 7, &held).unwrap();
    assert_eq!(load(&p, 7).unwrap().unwrap(), held);
    // The first layout (every pair estimated) is still read.
    let mut v1 = std::fs::read(&p).unwrap();
    v1[..8].copy_from_slice(b"TNTCAM01");
    let record = (v1.len() - 20) / 3;
    v1.drain(20 + record..20 + 2 * record);
    v1[16..20].copy_from_slice(&2u32.to_le_bytes());
    std::fs::write(&p, &v1).unwrap();
    assert_eq!(load(&p, 7).unwrap().unwrap(), vec![Some(m[0]), Some(m[1])]);
    save(&p, 7, &held).unwrap();
    assert!(load(&p, 8).unwrap().is_none(), "other key");
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() - 5]).unwrap();
    let e = load(&p, 7).unwrap_err().to_string();
    assert!(e.contains("truncated") && e.contains("seq.cam"), "{e}");
    std::fs::write(&p, b"garbage garbage garbage").unwrap();
    assert!(load(&p, 7).is_err());
}
