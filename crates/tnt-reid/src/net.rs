//! The re-ID network's forward pass in burn: stem conv + max pool, eight residual basic blocks,
//! global average pool, L2 normalisation. Batch norm is already folded into the convolutions.

use burn::tensor::activation::relu;
use burn::tensor::module::{conv2d, max_pool2d};
use burn::tensor::ops::{ConvOptions, MaxPoolOptions};
use burn::tensor::{Device, Tensor, TensorData};

use crate::weights::{Block, ConvWeights, ReidWeights, CROP_H, CROP_W, DIM};

struct Conv {
    weight: Tensor<4>,
    bias: Tensor<1>,
    stride: usize,
    pad: usize,
}

impl Conv {
    fn new(c: &ConvWeights, device: &Device) -> Conv {
        let s = c.spec;
        Conv {
            weight: Tensor::from_data(
                TensorData::new(c.weight.clone(), [s.cout, s.cin, s.k, s.k]),
                device,
            ),
            bias: Tensor::from_data(TensorData::new(c.bias.clone(), [s.cout]), device),
            stride: s.stride,
            pad: s.pad(),
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let o = ConvOptions::new([self.stride; 2], [self.pad; 2], [1, 1], 1);
        conv2d(x, self.weight.clone(), Some(self.bias.clone()), o)
    }
}

/// The DeepSORT Market-1501 re-ID network, ready to embed crops on one burn device.
pub struct ReidNet {
    device: Device,
    stem: Conv,
    blocks: Vec<Block<Conv>>,
}

impl ReidNet {
    /// Builds the network from folded weights on `device`.
    pub fn new(w: &ReidWeights, device: &Device) -> ReidNet {
        let (stem, blocks) = w.layers(|c| Conv::new(c, device));
        ReidNet {
            device: device.clone(),
            stem,
            blocks,
        }
    }

    /// Embeds `n` normalised crops (`n x 3 x 128 x 64`, channel-major, as [`crate::crop`] writes
    /// them): `n x 512` L2-normalised embeddings.
    pub fn embed(&self, crops: &[f32], n: usize) -> Vec<f32> {
        assert_eq!(crops.len(), n * 3 * CROP_H * CROP_W, "crop buffer size");
        if n == 0 {
            return Vec::new();
        }
        let x = Tensor::<4>::from_data(
            TensorData::new(crops.to_vec(), [n, 3, CROP_H, CROP_W]),
            &self.device,
        );
        let x = relu(self.stem.forward(x));
        let mut x = max_pool2d(
            x,
            MaxPoolOptions::new([3, 3])
                .with_stride([2, 2])
                .with_padding([1, 1]),
        );
        for b in &self.blocks {
            let y = relu(b.conv1.forward(x.clone()));
            let y = b.conv2.forward(y);
            let s = match &b.down {
                Some(d) => d.forward(x),
                None => x,
            };
            x = relu(y + s);
        }
        // Global average pool over the 8x4 map.
        let [_, c, h, w] = x.dims();
        let pooled: Tensor<2> = x.reshape([n, c, h * w]).mean_dim(2).reshape([n, c]);
        let mut v = pooled
            .into_data()
            .try_to_vec::<f32>()
            .expect("f32 activations");
        debug_assert_eq!(v.len(), n * DIM);
        for row in v.chunks_exact_mut(DIM) {
            let norm = row.iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-12);
            row.iter_mut().for_each(|x| *x /= norm);
        }
        v
    }
}
