//! Frame files as the camera-motion estimates read them: decoded by their bytes, one size per
//! sequence.

use tnt_geom::sequence::{estimate_sequence, MotionOptions};

/// A textured RGB frame of `w` x `h`, saved as PNG bytes at `path` (whatever its extension).
fn frame(path: &std::path::Path, w: u32, h: u32, shift: u32) {
    let img = image::RgbImage::from_fn(w, h, |x, y| {
        let v = (((x + shift) * 37) ^ (y * 91)) as u8;
        image::Rgb([v, v.wrapping_mul(3), v.wrapping_add(40)])
    });
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .unwrap();
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn a_png_named_jpg_is_read_and_a_frame_of_another_size_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let paths: Vec<_> = (1..=3)
        .map(|f| dir.path().join(format!("{f:06}.jpg")))
        .collect();
    for (k, p) in paths.iter().enumerate() {
        frame(p, 96, 64, k as u32);
    }
    let boxes = vec![Vec::new(); 3];
    let opts = MotionOptions::default();
    let (pairs, _) = estimate_sequence(&paths, &boxes, &opts, &|_| {}).unwrap();
    assert_eq!(pairs.len(), 2);
    frame(&paths[2], 48, 32, 2);
    let e = estimate_sequence(&paths, &boxes, &opts, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("000003.jpg") && e.contains("it is 48x32, the sequence's other frames 96x64"),
        "{e}"
    );
}
