//! `parse_gt` and `detect_gt_layout` on any bytes. Byte 0: bit 0 picks the layout (0 MOT17, 1 MOT15),
//! bit 1 picks MOT17 or MOT20 preprocessing for the MOT17 layout, bit 7 clear gives `seq_length` None,
//! set gives Some((b >> 2 & 0x1f) * 50 / 31), so 0..=50. The rest is the file.
//! Parsed ground truth is scored alone and against itself as tracker output.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use tnt_mot::records::{detect_gt_layout, parse_gt};
use tnt_mot::{Benchmark, GtLayout};

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Some((&head, body)) = data.split_first() else { return };
    let layout = if head & 1 == 0 { GtLayout::Mot17 } else { GtLayout::Mot15 };
    let seq = if head & 0x80 == 0 {
        None
    } else {
        Some(((head >> 2) & 0x1f) as u32 * common::MAX_FRAMES / 31)
    };
    let _ = detect_gt_layout(body);
    let _ = detect_gt_layout(data);
    let Ok(gt) = parse_gt(body, Path::new("gt.txt"), layout, seq) else { return };
    let Some(n) = seq else { return };
    assert!(gt.iter().all(|r| r.frame >= 1 && r.frame <= n));
    assert!(gt.windows(2).all(|w| w[0].frame <= w[1].frame));
    let bench = match layout {
        GtLayout::Mot15 => Benchmark::Mot15,
        GtLayout::Mot17 if head & 2 == 0 => Benchmark::Mot17,
        GtLayout::Mot17 => Benchmark::Mot20,
    };
    common::evaluate(&gt, &[], n, bench);
    if gt.len() <= common::MAX_RECORDS {
        common::evaluate(&gt, &common::gt_as_tracks(&gt), n, bench);
    }
});
