//! `parse_tracks` on any bytes. Byte 0 chooses `seq_length` (see `common::seq_length`); the rest is the file.
//! Parsed tracks are scored against no ground truth (MOT17) and against themselves as ground truth (MOT15),
//! and formatted back to text.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use tnt_mot::records::{format_tracks, parse_tracks};
use tnt_mot::Benchmark;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Some((&head, body)) = data.split_first() else { return };
    let seq = common::seq_length(head);
    let Ok(tracks) = parse_tracks(body, Path::new("trk.txt"), seq) else { return };
    if tracks.len() <= common::MAX_RECORDS {
        let _ = format_tracks(&tracks);
    }
    let Some(n) = seq else { return };
    assert!(tracks.iter().all(|r| r.frame >= 1 && r.frame <= n));
    assert!(tracks.windows(2).all(|w| w[0].frame <= w[1].frame));
    common::evaluate(&[], &tracks, n, Benchmark::Mot17);
    if tracks.len() <= common::MAX_RECORDS {
        common::evaluate(&common::tracks_as_gt(&tracks), &tracks, n, Benchmark::Mot15);
    }
});
