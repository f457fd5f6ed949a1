//! The evaluator on a fuzzed (ground truth, tracker) pair. Byte 0: bits 0..=5 give the sequence length
//! (`% 50 + 1`), bits 6..=7 the benchmark (MOT17, MOT20, MOT15 with the MOT15 gt layout, MOT17 again).
//! The rest is split at the first 0xFF byte (never valid UTF-8, so never inside a real file): ground truth
//! before it, tracker results after it.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use tnt_mot::records::{parse_gt, parse_tracks};
use tnt_mot::{Benchmark, GtLayout};

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Some((&head, body)) = data.split_first() else { return };
    let n = (head & 0x3f) as u32 % common::MAX_FRAMES + 1;
    let (bench, layout) = match head >> 6 {
        1 => (Benchmark::Mot20, GtLayout::Mot17),
        2 => (Benchmark::Mot15, GtLayout::Mot15),
        _ => (Benchmark::Mot17, GtLayout::Mot17),
    };
    let split = body.iter().position(|&b| b == 0xff).unwrap_or(body.len());
    let (gt_bytes, trk_bytes) = (&body[..split], body.get(split + 1..).unwrap_or(&[]));
    let Ok(gt) = parse_gt(gt_bytes, Path::new("gt.txt"), layout, Some(n)) else { return };
    let Ok(trk) = parse_tracks(trk_bytes, Path::new("trk.txt"), Some(n)) else { return };
    common::evaluate(&gt, &trk, n, bench);
});
