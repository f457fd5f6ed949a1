//! Appearance for TNT: the 512-d person re-identification embedding of every detection crop.
//!
//! The network is the small residual network of DeepSORT trained on Market-1501 (input 3x128x64 RGB
//! with ImageNet normalisation; a 3x3 stem conv, batch norm, ReLU and 3x3/2 max pool; four layers of
//! two basic blocks with 64/128/256/512 channels, layers 2-4 halving the resolution with a 1x1
//! projection shortcut; global average pooling; L2 normalisation). [`ReidWeights::from_torch`]
//! imports the torch checkpoint (legacy `.t7` or zip `.pt`, read by `pytorch-reader`) and folds each
//! batch norm into its convolution; the result is saved as safetensors. [`ReidNet`] runs it in burn
//! (flex on the CPU, CUDA with the `cuda` feature); on x86-64 CPUs [`FastNet`] (bf16, AVX-512 BF16)
//! or [`I16Net`] (16-bit integers, its 3x3 convolutions as Winograd F(2x2, 3x3), AVX2 + FMA;
//! [`Fp32Net`] in fp32 on request, its 3x3 convolutions as Winograd F(4x4, 3x3)) runs it natively
//! instead. [`crop`] cuts and normalises detection crops, [`Embedder`] batches them across frames,
//! and [`cache`] keeps a sequence's embeddings on disk.
#![warn(missing_docs)]

pub mod cache;
#[cfg(all(test, target_arch = "x86_64"))]
mod conv_ref;
pub mod crop;
mod embed;
mod error;
#[cfg(target_arch = "x86_64")]
mod fast;
#[cfg(target_arch = "x86_64")]
mod fast16;
#[cfg(target_arch = "x86_64")]
mod fast32;
mod net;
mod weights;
#[cfg(target_arch = "x86_64")]
mod wino;
#[cfg(target_arch = "x86_64")]
mod wino43;

pub use embed::{decode, has_images, Embedder, AVX2_BATCH, DEFAULT_BATCH};
pub use error::{ReidError, Result};
#[cfg(target_arch = "x86_64")]
pub use fast::FastNet;
#[cfg(target_arch = "x86_64")]
pub use fast16::I16Net;
#[cfg(target_arch = "x86_64")]
pub use fast32::Fp32Net;
pub use net::ReidNet;
pub use weights::{
    blocks, conv_list, flops_per_crop, torch_tensors, Block, BlockSpec, ConvSpec, ConvWeights,
    RawTensors, ReidWeights, CROP_H, CROP_W, DIM, FORMAT, FORMAT_KEY, STEM,
};

/// burn's flex CPU device.
pub fn cpu_device() -> burn::tensor::Device {
    burn::tensor::Device::flex()
}
