//! Error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong when building, loading, saving or running a TrackletNet.
#[derive(Debug, thiserror::Error)]
pub enum NnError {
    /// An I/O error on a model file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a valid safetensors file.
    #[error("safetensors: {0}")]
    SafeTensors(String),
    /// The file lacks the TNT metadata or has an unknown format tag.
    #[error("not a TrackletNet model file: {0}")]
    Format(String),
    /// The configuration is invalid (or the stored one could not be parsed).
    #[error("invalid TrackletNet config: {0}")]
    Config(String),
    /// A tensor the configuration needs is absent from the file.
    #[error("tensor `{0}` is missing from the model file")]
    MissingTensor(String),
    /// The file holds a tensor the configuration does not use.
    #[error("tensor `{0}` in the model file is not part of this network")]
    UnexpectedTensor(String),
    /// A tensor has the wrong shape.
    #[error("tensor `{tensor}`: expected shape {expected:?}, found {found:?}")]
    ShapeMismatch {
        /// Tensor name.
        tensor: String,
        /// Shape the configuration implies.
        expected: Vec<usize>,
        /// Shape stored in the file.
        found: Vec<usize>,
    },
    /// A tensor is not stored as F32.
    #[error("tensor `{tensor}`: expected dtype F32, found {found}")]
    DType {
        /// Tensor name.
        tensor: String,
        /// Dtype stored in the file.
        found: String,
    },
    /// A tensor holds NaN or infinite values (a training run that diverged, or a damaged file).
    #[error("tensor `{tensor}` holds a non-finite value ({value} at index {index}): the model cannot score pairs")]
    NonFinite {
        /// Tensor name.
        tensor: String,
        /// Flat index of the first non-finite value.
        index: usize,
        /// That value.
        value: f32,
    },
    /// A pair batch does not match the network (row count, window) or is internally inconsistent.
    #[error("bad pair batch: {0}")]
    Batch(String),
    /// The requested device is unknown, not built in, or not usable.
    #[error("{0}")]
    Device(String),
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, NnError>;
