//! Batched inference: connectivity probabilities and edge costs for pair batches.

use std::path::Path;

use burn::tensor::Device;

use crate::batch::PairBatch;
use crate::config::TrackletNetConfig;
use crate::error::Result;
use crate::model::{batch_tensors, check_batch, TrackletNet};

/// Default number of pairs per forward pass.
pub const DEFAULT_BATCH_SIZE: usize = 1024;

/// Upper bound on feature rows (pairs × (4+d)) in one forward pass, which bounds memory for
/// large d whatever the batch size.
pub const MAX_ROWS_PER_PASS: usize = 16_384;

/// Per-pair outputs of a [`Scorer`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scores {
    /// Connectivity probability p = sigmoid(-cost) (same object; `softmax(logits)[0]` for a model
    /// without a link prior).
    pub prob: Vec<f32>,
    /// Edge cost log((1-p)/p) = logit1 - logit0 - `link_prior` (negative = likely the same object).
    pub cost: Vec<f32>,
}

/// Scores pair batches with a loaded TrackletNet, in chunks, on one device.
#[derive(Debug)]
pub struct Scorer {
    model: TrackletNet,
    device: Device,
    batch_size: usize,
}

impl Scorer {
    /// Wraps a network; it must live on `device` (e.g. [`crate::cpu_device`]).
    pub fn new(model: TrackletNet, device: Device) -> Self {
        Scorer {
            model,
            device,
            batch_size: DEFAULT_BATCH_SIZE,
        }
    }

    /// Loads a model file onto the flex CPU device.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Self::load_on(path, crate::cpu_device())
    }

    /// Loads a model file onto `device`.
    pub fn load_on(path: impl AsRef<Path>, device: Device) -> Result<Self> {
        let model = TrackletNet::load_on(path, &device)?;
        Ok(Self::new(model, device))
    }

    /// Sets the number of pairs per forward pass (at least 1).
    pub fn with_batch_size(mut self, batch_size: usize) -> Self {
        self.batch_size = batch_size.max(1);
        self
    }

    /// Pairs per forward pass.
    pub fn batch_size(&self) -> usize {
        self.batch_size
    }

    /// The network's configuration.
    pub fn config(&self) -> &TrackletNetConfig {
        &self.model.config
    }

    /// The network.
    pub fn model(&self) -> &TrackletNet {
        &self.model
    }

    /// Raw logits `[l0, l1]` per pair.
    pub fn logits(&self, batch: &PairBatch) -> Result<Vec<[f32; 2]>> {
        check_batch(batch, &self.model.config)?;
        let chunk = self
            .batch_size
            .min((MAX_ROWS_PER_PASS / batch.rows.max(1)).max(1));
        let mut out = Vec::with_capacity(batch.b);
        let mut start = 0;
        while start < batch.b {
            let end = (start + chunk).min(batch.b);
            let (f, m) = batch_tensors(batch, start, end, &self.device);
            let v = self
                .model
                .forward(f, m)
                .into_data()
                .try_to_vec::<f32>()
                .expect("f32 logits");
            out.extend(v.chunks_exact(2).map(|c| [c[0], c[1]]));
            start = end;
        }
        Ok(out)
    }

    /// Connectivity probability and edge cost per pair, with the model's link prior.
    pub fn score(&self, batch: &PairBatch) -> Result<Scores> {
        let logits = self.logits(batch)?;
        let prior = self.model.config.link_prior as f32;
        let mut s = Scores {
            prob: Vec::with_capacity(batch.b),
            cost: Vec::with_capacity(batch.b),
        };
        for [l0, l1] in logits {
            let cost = l1 - l0 - prior;
            s.prob.push(sigmoid(-cost));
            s.cost.push(cost);
        }
        Ok(s)
    }
}

/// Numerically stable logistic function.
pub(crate) fn sigmoid(x: f32) -> f32 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}
