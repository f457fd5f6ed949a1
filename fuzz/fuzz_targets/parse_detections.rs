//! `parse_detections` on any bytes. Byte 0 chooses `seq_length` (see `common::seq_length`); the rest is the file.
//! Parsed detections are also scored, as tracks with distinct ids, against themselves.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use tnt_mot::records::parse_detections;
use tnt_mot::{Benchmark, TrackRecord};

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Some((&head, body)) = data.split_first() else { return };
    let seq = common::seq_length(head);
    let Ok(dets) = parse_detections(body, Path::new("det.txt"), seq) else { return };
    if let Some(n) = seq {
        assert!(dets.iter().all(|d| d.frame >= 1 && d.frame <= n));
        assert!(dets.windows(2).all(|w| w[0].frame <= w[1].frame));
        if dets.len() <= common::MAX_RECORDS {
            let trk: Vec<TrackRecord> = dets
                .iter()
                .enumerate()
                .map(|(i, d)| TrackRecord { frame: d.frame, id: i as i64, bbox: d.bbox, score: d.score })
                .collect();
            let gt = common::tracks_as_gt(&trk);
            common::evaluate(&[], &trk, n, Benchmark::Mot17);
            common::evaluate(&gt, &trk, n, Benchmark::Mot15);
        }
    }
});
