//! `FrameSel::parse` on any text (bytes taken as lossy UTF-8), then `resolve` and a Display round trip.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tnt_mot::FrameSel;

fuzz_target!(|data: &[u8]| {
    let s = String::from_utf8_lossy(data);
    let Ok(sel) = FrameSel::parse(&s) else { return };
    assert_eq!(FrameSel::parse(&sel.to_string()), Ok(sel), "Display must parse back");
    for len in [0, 1, 2, 3, 600, 795, u32::MAX - 1, u32::MAX] {
        if let Ok((a, b)) = sel.resolve(len) {
            assert!(1 <= a && a <= b && b <= len);
        }
    }
});
