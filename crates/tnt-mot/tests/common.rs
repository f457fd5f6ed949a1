//! Helpers shared by the integration tests: locating `../shared/data` and reading gzipped fixtures.

#![allow(dead_code)]

use std::path::PathBuf;

/// `../shared/data` beside the repository (or `$TNT_SHARED_DATA`); panics with a clear message if absent.
pub fn shared_data() -> PathBuf {
    let p = std::env::var_os("TNT_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"));
    assert!(
        p.join("MOT17/train").is_dir(),
        "shared benchmark data not found at {} (expected ../shared/data beside the repository, \
         or set TNT_SHARED_DATA)",
        p.display()
    );
    p
}

/// This crate's fixture folder.
pub fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}
