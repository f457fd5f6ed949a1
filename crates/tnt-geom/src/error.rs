//! Errors of the geometry stage.

use std::path::PathBuf;

/// What can go wrong reading frames or a cache of estimates.
#[derive(Debug, thiserror::Error)]
pub enum GeomError {
    /// A frame image could not be read or decoded.
    #[error("{path}: cannot read frame image: {msg}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// Why.
        msg: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A cache file is damaged or of another version.
    #[error("{path}: damaged camera-motion cache ({msg}); delete it to recompute")]
    Cache {
        /// The cache file.
        path: PathBuf,
        /// What was wrong.
        msg: String,
    },
    /// The feature extractor failed.
    #[error("feature extraction failed: {0}")]
    Features(String),
}
