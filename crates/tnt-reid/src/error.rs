//! Error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong importing, loading or running the re-ID network and its cache.
#[derive(Debug, thiserror::Error)]
pub enum ReidError {
    /// An I/O error on a file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The torch checkpoint could not be parsed.
    #[error("{path}: not a readable torch checkpoint: {reason}")]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// What the reader said.
        reason: String,
    },
    /// A tensor the network needs is absent.
    #[error(
        "{path}: tensor `{tensor}` is missing (is this the DeepSORT Market-1501 re-ID network?)"
    )]
    MissingTensor {
        /// The file.
        path: PathBuf,
        /// Tensor name.
        tensor: String,
    },
    /// A tensor has the wrong shape or type.
    #[error("{path}: tensor `{tensor}`: expected {expected}, found {found}")]
    BadTensor {
        /// The file.
        path: PathBuf,
        /// Tensor name.
        tensor: String,
        /// What the network needs.
        expected: String,
        /// What the file holds.
        found: String,
    },
    /// The model file is not a tnt re-ID safetensors file.
    #[error("{path}: not a tnt re-ID model: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A frame image could not be read or decoded.
    #[error("{path}: cannot decode frame image: {reason}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// Decoder message.
        reason: String,
    },
    /// A frame image is not the size its `seqinfo.ini` gives.
    #[error("{path}: {reason}")]
    FrameSize {
        /// The image file.
        path: PathBuf,
        /// The two sizes.
        reason: String,
    },
    /// An embedding cache file is damaged.
    #[error("{path}: damaged embedding cache ({reason}); delete it to recompute")]
    Cache {
        /// The cache file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Reading the sequence (seqinfo, detections) failed.
    #[error(transparent)]
    Mot(#[from] tnt_mot::MotError),
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, ReidError>;

/// Maps an I/O error to [`ReidError::Io`] naming `path`.
pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> ReidError + '_ {
    move |source| ReidError::Io {
        path: path.to_path_buf(),
        source,
    }
}
