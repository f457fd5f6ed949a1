//! Helpers shared by the fuzz targets (included with `#[path]`, not a crate of its own).
#![allow(dead_code)]

use tnt_mot::metrics::preprocess;
use tnt_mot::{Benchmark, GtRecord, Metrics, TrackRecord};

/// Largest sequence length handed to the evaluator, and most records, so each input stays fast.
pub const MAX_FRAMES: u32 = 50;
pub const MAX_RECORDS: usize = 200;

/// Runs preprocessing and every metric (plus the summaries) on parsed records. Records must have frames in
/// `1..=n`, which parsing with `seq_length = Some(n)` guarantees.
pub fn evaluate(gt: &[GtRecord], trk: &[TrackRecord], n: u32, bench: Benchmark) {
    if n > MAX_FRAMES || gt.len() > MAX_RECORDS || trk.len() > MAX_RECORDS {
        return;
    }
    if let Ok(data) = preprocess(gt, trk, n as usize, bench) {
        let m = Metrics::eval(&data);
        let _ = m.summary();
        let _ = m.per_alpha();
        let _ = Metrics::combine(std::slice::from_ref(&m));
    }
}

/// The same boxes seen as tracker output (so ground truth can be scored against itself).
pub fn gt_as_tracks(gt: &[GtRecord]) -> Vec<TrackRecord> {
    gt.iter()
        .map(|g| TrackRecord { frame: g.frame, id: g.id, bbox: g.bbox, score: 1.0 })
        .collect()
}

/// Tracker output seen as pedestrian ground truth.
pub fn tracks_as_gt(trk: &[TrackRecord]) -> Vec<GtRecord> {
    trk.iter()
        .map(|t| GtRecord {
            frame: t.frame,
            id: t.id,
            bbox: t.bbox,
            mark: 1.0,
            class: tnt_mot::records::PEDESTRIAN,
            visibility: 1.0,
        })
        .collect()
}

/// `seq_length` from a header byte: bit 7 clear gives None, set gives Some(0..=MAX_FRAMES).
pub fn seq_length(b: u8) -> Option<u32> {
    if b & 0x80 == 0 {
        None
    } else {
        Some((b & 0x7f) as u32 % (MAX_FRAMES + 1))
    }
}
