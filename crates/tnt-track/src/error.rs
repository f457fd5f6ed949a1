//! Typed errors of the tracker stages.

use crate::config::ConfigError;

/// What can go wrong in a tracker stage.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrackError {
    /// A tracker setting out of its range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Embedding values that do not make whole rows of the stated size.
    #[error("{values} values are not a whole number of {dim}-d rows")]
    EmbeddingShape {
        /// Number of values given.
        values: usize,
        /// Row size asked for.
        dim: usize,
    },
    /// Embeddings with a NaN or an infinity.
    #[error("embeddings hold a non-finite value")]
    EmbeddingNonFinite,
    /// A sequence whose embeddings do not pair one to one with its detections.
    #[error("{embeddings} embeddings for {detections} detections")]
    EmbeddingCount {
        /// Embedding rows given.
        embeddings: usize,
        /// Detections in the sequence.
        detections: usize,
    },
    /// A PCA asked for no components, or for more than the embedding size.
    #[error("cannot keep {components} components of {dim}-d embeddings")]
    PcaComponents {
        /// Components asked for.
        components: usize,
        /// Embedding size.
        dim: usize,
    },
    /// A PCA with no more samples than components.
    #[error("{samples} embeddings are too few for {components} principal components")]
    PcaTooFew {
        /// Embeddings given.
        samples: usize,
        /// Components asked for.
        components: usize,
    },
    /// Too few ground-truth identities to measure appearance statistics on.
    #[error("{identities} identities with tracks of 3+ frames are too few to measure appearance statistics")]
    TooFewIdentities {
        /// Identities found.
        identities: usize,
    },
    /// A singular Hessian in the linear model's Newton step.
    #[error("singular Hessian while fitting the linear edge model")]
    SingularHessian,
    /// Appearance rows of mixed or zero size.
    #[error("appearance statistics need rows of one positive size")]
    RowSize,
    /// A linear edge model vector of the wrong length.
    #[error("`{name}` has {found} values, expected {expected}")]
    ModelLength {
        /// The vector (`mean`, `std` or `weights`).
        name: &'static str,
        /// Its length.
        found: usize,
        /// The model's feature count.
        expected: usize,
    },
    /// A linear edge model vector with a NaN or an infinity.
    #[error("`{name}` holds a non-finite value")]
    ModelNonFinite {
        /// The vector (`mean`, `std` or `weights`).
        name: &'static str,
    },
    /// A linear edge model with a scale <= 0, or a non-finite bias or jitter power.
    #[error("`std` must be positive, `bias` and `jitter_power` finite")]
    ModelScale,
    /// Training edges of one class only.
    #[error("need edges of both classes, got {same} same-object of {total}")]
    OneClass {
        /// Same-object edges.
        same: usize,
        /// All edges.
        total: usize,
    },
    /// An edge scorer that failed, in its own words (e.g. a TrackletNet that needs embeddings).
    #[error("{0}")]
    Scorer(String),
}
