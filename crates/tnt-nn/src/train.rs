//! Training: Adam with a step-decay schedule and softmax cross-entropy, plus ROC AUC.

use std::path::Path;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use crate::batch::PairBatch;
use crate::config::TrackletNetConfig;
use crate::error::{NnError, Result};
use crate::model::{batch_tensors, check_batch, TrackletNet};
use crate::rng::Rng;

/// Optimiser and schedule settings (defaults = the paper: Adam 1e-3, ÷10 every 2000 steps to 1e-5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Initial learning rate.
    pub lr: f64,
    /// The learning rate never decays below this.
    pub lr_floor: f64,
    /// Divide the learning rate by 10 every this many steps (0 = constant).
    pub decay_steps: usize,
    /// Adam β1.
    pub beta1: f32,
    /// Adam β2.
    pub beta2: f32,
    /// Adam ε.
    pub eps: f32,
    /// Seed of the weight init and the dropout masks.
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            lr: 1e-3,
            lr_floor: 1e-5,
            decay_steps: 2000,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            seed: 0,
        }
    }
}

impl TrainConfig {
    /// Learning rate in effect at step `step` (0-based).
    pub fn lr_at(&self, step: usize) -> f64 {
        if self.decay_steps == 0 {
            return self.lr;
        }
        let decays = (step / self.decay_steps).min(300) as i32;
        (self.lr * 0.1f64.powi(decays)).max(self.lr_floor.min(self.lr))
    }
}

/// Trains a TrackletNet on the flex CPU backend with autodiff.
pub struct Trainer {
    model: Option<TrackletNet>,
    optim: ModuleOptimizer,
    rng: Rng,
    steps: usize,
    config: TrainConfig,
    device: Device,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("steps", &self.steps)
            .field("config", &self.config)
            .finish()
    }
}

impl Trainer {
    /// A trainer for a freshly initialised network (seeded by `train.seed`) on the flex CPU device.
    pub fn new(net: &TrackletNetConfig, train: TrainConfig) -> Result<Self> {
        Self::new_on(net, train, crate::cpu_device())
    }

    /// Like [`Trainer::new`] on `device` (autodiff is enabled on it).
    pub fn new_on(net: &TrackletNetConfig, train: TrainConfig, device: Device) -> Result<Self> {
        let device = device.autodiff();
        let mut rng = Rng::new(train.seed);
        let model = TrackletNet::new(net, &device, rng.next_u64())?;
        Ok(Self::assemble(model, train, rng, device))
    }

    /// Continues training an existing network (e.g. a loaded file) on `device`.
    pub fn from_model(model: TrackletNet, train: TrainConfig, device: Device) -> Self {
        let device = device.autodiff();
        let mut rng = Rng::new(train.seed);
        let _ = rng.next_u64();
        let model = model.to_device(&device).train();
        Self::assemble(model, train, rng, device)
    }

    fn assemble(model: TrackletNet, config: TrainConfig, rng: Rng, device: Device) -> Self {
        let optim = AdamConfig::new()
            .with_beta_1(config.beta1)
            .with_beta_2(config.beta2)
            .with_epsilon(config.eps)
            .init();
        Trainer {
            model: Some(model),
            optim,
            rng,
            steps: 0,
            config,
            device,
        }
    }

    fn net(&self) -> &TrackletNet {
        self.model.as_ref().expect("model present between steps")
    }

    /// Steps taken so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Learning rate the next step will use.
    pub fn lr(&self) -> f64 {
        self.config.lr_at(self.steps)
    }

    /// The training settings.
    pub fn train_config(&self) -> &TrainConfig {
        &self.config
    }

    /// The network's configuration.
    pub fn config(&self) -> &TrackletNetConfig {
        &self.net().config
    }

    /// One Adam step on a labelled batch (dropout on): `(loss, accuracy)` before the update.
    ///
    /// # Panics
    /// If the batch has no labels or does not fit the network; [`Trainer::try_step`] returns an
    /// error instead.
    pub fn step(&mut self, batch: &PairBatch) -> (f32, f32) {
        self.try_step(batch)
            .unwrap_or_else(|e| panic!("Trainer::step: {e}"))
    }

    /// [`Trainer::step`] returning an error for a bad batch.
    pub fn try_step(&mut self, batch: &PairBatch) -> Result<(f32, f32)> {
        let labels = labels_of(batch, self.config())?;
        let model = self.model.take().expect("model present between steps");
        let (f, m) = batch_tensors(batch, 0, batch.b, &self.device);
        let logits = model.forward_with_dropout(f, m, Some(&mut self.rng));
        let (loss, acc, _) = loss_and_stats(logits.clone(), labels, &self.device);
        let loss_value = loss.clone().into_scalar_f32();
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        let lr = self.lr();
        self.model = Some(self.optim.step(lr, model, grads));
        self.steps += 1;
        Ok((loss_value, acc))
    }

    /// Loss, accuracy and p(same) per pair on a labelled batch, without dropout or updates.
    ///
    /// # Panics
    /// If the batch has no labels or does not fit the network; see [`Trainer::try_evaluate`].
    pub fn evaluate(&self, batch: &PairBatch) -> (f32, f32, Vec<f32>) {
        self.try_evaluate(batch)
            .unwrap_or_else(|e| panic!("Trainer::evaluate: {e}"))
    }

    /// [`Trainer::evaluate`] returning an error for a bad batch.
    pub fn try_evaluate(&self, batch: &PairBatch) -> Result<(f32, f32, Vec<f32>)> {
        let labels = labels_of(batch, self.config())?;
        let model = self.net().valid();
        let device = self.device.clone().without_autodiff();
        let (f, m) = batch_tensors(batch, 0, batch.b, &device);
        let logits = model.forward(f, m);
        let (loss, acc, probs) = loss_and_stats(logits, labels, &device);
        Ok((loss.into_scalar_f32(), acc, probs))
    }

    /// Sets the network's fixed embedding-to-rows projection (see [`TrackletNet::set_projection`]).
    pub fn set_projection(&mut self, p: crate::Projection) -> Result<()> {
        self.model
            .as_mut()
            .expect("model present between steps")
            .set_projection(p)
    }

    /// An inference copy of the current network (no autodiff), on the trainer's device.
    pub fn model(&self) -> TrackletNet {
        self.net().valid()
    }

    /// Saves the current network to a model file (atomically).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        self.net().save(path)
    }
}

fn labels_of<'a>(batch: &'a PairBatch, config: &TrackletNetConfig) -> Result<&'a [u8]> {
    check_batch(batch, config)?;
    batch
        .labels
        .as_deref()
        .ok_or_else(|| NnError::Batch("training needs labels".into()))
}

trait ScalarF32 {
    fn into_scalar_f32(self) -> f32;
}

impl ScalarF32 for Tensor<1> {
    fn into_scalar_f32(self) -> f32 {
        self.into_data().try_to_vec::<f32>().expect("f32 scalar")[0]
    }
}

/// The training loss: mean softmax cross-entropy `[1]` of `[B, 2]` logits against labels (0 = same).
pub fn cross_entropy(logits: Tensor<2>, labels: &[u8], device: &Device) -> Tensor<1> {
    let b = labels.len();
    let onehot: Vec<f32> = labels
        .iter()
        .flat_map(|&l| if l == 0 { [1.0, 0.0] } else { [0.0, 1.0] })
        .collect();
    let target = Tensor::<2>::from_data(TensorData::new(onehot, [b, 2]), device);
    (log_softmax(logits, 1) * target)
        .sum()
        .neg()
        .div_scalar(b as f32)
}

/// Mean softmax cross-entropy `[1]`, accuracy and p(same) per pair.
fn loss_and_stats(logits: Tensor<2>, labels: &[u8], device: &Device) -> (Tensor<1>, f32, Vec<f32>) {
    let b = labels.len();
    let loss = cross_entropy(logits.clone(), labels, device);
    let v = logits.into_data().try_to_vec::<f32>().expect("f32 logits");
    let mut correct = 0usize;
    let mut probs = Vec::with_capacity(b);
    for (c, &l) in v.chunks_exact(2).zip(labels) {
        let pred = u8::from(c[1] > c[0]);
        correct += usize::from(pred == l);
        probs.push(crate::scorer::sigmoid(c[0] - c[1]));
    }
    (loss, correct as f32 / b.max(1) as f32, probs)
}

/// ROC AUC of `scores` (higher = more likely the same object) against `labels` (0 = same object,
/// the positive class; 1 = different). Ties count half. NaN when a class is absent.
pub fn roc_auc(scores: &[f32], labels: &[u8]) -> f64 {
    assert_eq!(
        scores.len(),
        labels.len(),
        "roc_auc: scores and labels differ in length"
    );
    let mut idx: Vec<usize> = (0..scores.len()).collect();
    idx.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]));
    // Mann-Whitney: sum of (average) ranks of the positives.
    let (mut rank_sum, mut n_pos) = (0.0f64, 0usize);
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && scores[idx[j + 1]] == scores[idx[i]] {
            j += 1;
        }
        let avg_rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            if labels[k] == 0 {
                rank_sum += avg_rank;
                n_pos += 1;
            }
        }
        i = j + 1;
    }
    let n_neg = scores.len() - n_pos;
    if n_pos == 0 || n_neg == 0 {
        return f64::NAN;
    }
    (rank_sum - (n_pos * (n_pos + 1)) as f64 / 2.0) / (n_pos as f64 * n_neg as f64)
}
