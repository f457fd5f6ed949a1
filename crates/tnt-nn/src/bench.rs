//! Throughput measurements of TrackletNet on a device (the flex CPU backend or a GPU).

use std::time::Instant;

use burn::tensor::Device;

use crate::batch::PairBatch;
use crate::config::TrackletNetConfig;
use crate::model::{batch_tensors, TrackletNet};
use crate::train::{TrainConfig, Trainer};

/// Inference pairs per second on `device`: one warm-up pass, then `n` timed forward passes of
/// `batch` pairs (each ending in a read-back of the logits, so GPU work is waited for).
pub fn bench_pairs_per_second(
    config: &TrackletNetConfig,
    batch: usize,
    n: usize,
    device: &Device,
) -> f64 {
    let model = TrackletNet::new(config, device, 1).expect("valid config");
    let data = PairBatch::synthetic(batch, config.appearance_rows, config.window, 2);
    let run = || {
        let (f, m) = batch_tensors(&data, 0, data.b, device);
        let _ = model.forward(f, m).into_data();
    };
    run();
    let t0 = Instant::now();
    for _ in 0..n.max(1) {
        run();
    }
    (batch * n.max(1)) as f64 / t0.elapsed().as_secs_f64()
}

/// Seconds per training step (forward, backward, Adam) on `batch` pairs on `device`, mean of `n`
/// after one warm-up step.
pub fn bench_train_step_seconds(
    config: &TrackletNetConfig,
    batch: usize,
    n: usize,
    device: &Device,
) -> f64 {
    let mut trainer =
        Trainer::new_on(config, TrainConfig::default(), device.clone()).expect("valid config");
    let data = PairBatch::synthetic(batch, config.appearance_rows, config.window, 3);
    trainer.step(&data);
    let t0 = Instant::now();
    for _ in 0..n.max(1) {
        trainer.step(&data);
    }
    t0.elapsed().as_secs_f64() / n.max(1) as f64
}
