//! TrackletNet, the pairwise tracklet connectivity network of TNT (Wang et al., ACM MM 2019),
//! on burn 0.22 with its pure-Rust `flex` CPU backend (and burn's CUDA backend behind the `cuda`
//! feature).
//!
//! # Network ([`TrackletNetConfig::paper`])
//! Input: a pair window of `4 + d` feature rows × T frames plus two binary masks (frames of
//! tracklet 1 and 2). Each branch (x, y, w, h, and appearance when d > 0; separate weights) runs
//! three conv layers. Every layer applies, in parallel, one 1×k temporal conv per kernel size
//! (stride 1, 'same' zero padding), then ReLU and a max-pool by 2 in time. The first layer reads
//! [feature, mask1, mask2]; the per-kernel outputs of layers 1 and 2 are concatenated with the
//! max-pooled masks (66 and 258 channels with the paper's sizes); the layer-3 outputs stay
//! separate. The appearance branch convolves each of its d rows as its own time series with
//! shared weights and averages over rows after layer 3 (configurable). Each (branch, kernel)
//! output `[T/8, C3]` is flattened time-major, channel fastest (as TensorFlow flattens it); the
//! blocks are concatenated branch-major (x, y, w, h, appearance), kernels in config order
//! within a branch (the TensorFlow original is kernel-major in the order k5, k9, k13, k3, so
//! importing its weights means permuting the rows of FC1). Then FC → ReLU → dropout for each
//! hidden size and a final FC to 2 logits. Class 0 = same object; p = `softmax(logits)[0]`; edge
//! cost = log((1-p)/p) = logit1 - logit0, less the configuration's `link_prior` when scoring.
//!
//! Tensor names are `{branch}.conv{1,2,3}.k{k}.{weight,bias}` (branch `x`, `y`, `w`, `h`, or
//! `loc` when shared, and `app`) and `fc{i}.{weight,bias}`. Conv weights are `[out, in, k]` with
//! input channels [features..., mask1, mask2]; FC weights `[in, out]`.
//!
//! burn 0.22 tensors carry no backend type parameter: the [`burn::tensor::Device`] picks the
//! backend at run time ([`cpu_device`], or [`open_device`] with a [`DeviceSpec`]; CUDA needs the `cuda` feature), so
//! [`TrackletNet`] is a plain (non-generic) burn `Module`.
#![warn(missing_docs)]

mod batch;
mod bench;
mod config;
mod device;
mod error;
mod io;
mod model;
mod projection;
#[cfg(feature = "cuda")]
pub mod ptx;
mod rng;
mod scorer;
mod train;

pub use batch::PairBatch;
pub use bench::{bench_pairs_per_second, bench_train_step_seconds};
pub use config::{Init, TrackletNetConfig};
pub use device::{open as open_device, DeviceSpec, CUDA_BUILT};
pub use error::{NnError, Result};
pub use io::{load, read_config, CONFIG_KEY, FORMAT, FORMAT_KEY};
pub use model::{Branch, Dense, TimeConv, TrackletNet};
pub use projection::{Projection, BASIS_TENSOR, MEAN_TENSOR};
pub use rng::Rng;
pub use scorer::{Scorer, Scores, DEFAULT_BATCH_SIZE, MAX_ROWS_PER_PASS};
pub use train::{cross_entropy, roc_auc, TrainConfig, Trainer};

/// Re-export of the burn version this crate is built on.
pub use burn;

/// burn's flex CPU device (multi-threaded through burn's rayon pool).
pub fn cpu_device() -> burn::tensor::Device {
    burn::tensor::Device::flex()
}
