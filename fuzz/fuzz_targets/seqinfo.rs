//! `SeqInfo::parse` on any bytes, then its accessors.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use tnt_mot::{FrameSel, SeqInfo};

fuzz_target!(|data: &[u8]| {
    let Ok(info) = SeqInfo::parse(data, Path::new("seq/seqinfo.ini"), "seq") else { return };
    assert!(info.seq_length >= 1);
    assert!(!info.name.is_empty());
    let _ = info.image_size();
    let fps = info.fps();
    assert!(fps.is_finite() && fps > 0.0);
    for sel in [FrameSel::All, FrameSel::FirstHalf, FrameSel::SecondHalf] {
        let _ = sel.resolve(info.seq_length);
    }
});
