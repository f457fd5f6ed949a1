//! `tnt train`: train TrackletNet on ground-truth trajectories (first halves of MOT17 by default).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use tnt_mot::FrameSel;
use tnt_nn::{roc_auc, TrackletNetConfig, TrainConfig, Trainer};
use tnt_track::training::{train_seq, PairSampler, SamplerConfig, TrainSeq};

use crate::nn::to_pair_batch;

/// Arguments of `tnt train`.
#[derive(Args, Debug)]
#[command(after_help = "\
Example (the shipped default model):
  tnt train ../shared/data/MOT17/train --arch fast --steps 3000 --seed 1 --out models/trackletnet-fast.safetensors

Training pairs are drawn from the ground truth of --frames (default first-half: the protocol of
../shared/data/README.md trains on first halves only); validation pairs from --val-frames.")]
pub struct TrainArgs {
    /// A benchmark root (or one sequence) with gt/gt.txt.
    pub data: PathBuf,
    /// Output model file (safetensors with the configuration inside).
    #[arg(long)]
    pub out: PathBuf,
    /// Network: `fast` (ours) or `paper` (the original architecture).
    #[arg(long, default_value = "fast")]
    pub arch: String,
    /// Frames whose ground truth trains the model.
    #[arg(long, default_value = "first-half", value_parser = FrameSel::parse)]
    pub frames: FrameSel,
    /// Frames whose ground truth gives the validation pairs.
    #[arg(long, default_value = "second-half", value_parser = FrameSel::parse)]
    pub val_frames: FrameSel,
    /// Optimiser steps.
    #[arg(long, default_value_t = 3000)]
    pub steps: usize,
    /// Pairs per step (balanced positives and negatives).
    #[arg(long, default_value_t = 32)]
    pub batch: usize,
    /// Initial learning rate (divided by 10 every --decay-steps, down to 1e-5).
    #[arg(long, default_value_t = 1e-3)]
    pub lr: f64,
    /// Steps between learning-rate decays.
    #[arg(long, default_value_t = 2000)]
    pub decay_steps: usize,
    /// Seed for the pair sampler, weights and dropout.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Save a checkpoint and report validation every this many steps.
    #[arg(long, default_value_t = 500)]
    pub checkpoint_every: usize,
    /// Validation pairs.
    #[arg(long, default_value_t = 2000)]
    pub val_pairs: usize,
    /// Fraction of negatives drawn among pairs that pass the tracker's neighbour gate (0 = original rule).
    #[arg(long, default_value_t = 0.0)]
    pub hard_negatives: f64,
}

fn sequences(a: &TrainArgs, frames: FrameSel) -> Result<Vec<TrainSeq>> {
    let seqs = tnt_mot::discover(&a.data, None)?;
    let mut out = Vec::new();
    for (k, s) in seqs.iter().enumerate() {
        let (gt, _) = tnt_mot::records::load_gt(&s.gt_path(), None, Some(s.info.seq_length))?;
        let (first, last) = frames.resolve(s.info.seq_length)?;
        let image = s
            .info
            .image_size()
            .map(|(w, h)| (w as f64, h as f64))
            .unwrap_or((1920.0, 1080.0));
        out.push(train_seq(k, &gt, first, last, image));
    }
    if out.iter().all(|s| s.tracks.is_empty()) {
        bail!(
            "{}: no ground-truth trajectories in the selected frames",
            a.data.display()
        );
    }
    Ok(out)
}

/// Runs `tnt train`.
pub fn run(a: TrainArgs) -> Result<()> {
    let net = match a.arch.as_str() {
        "fast" => TrackletNetConfig::fast(0),
        "paper" => TrackletNetConfig::paper(0),
        other => bail!("--arch {other}: expected fast or paper"),
    };
    let train = sequences(&a, a.frames)?;
    let val = sequences(&a, a.val_frames)?;
    let scfg = SamplerConfig {
        window: net.window,
        hard_negatives: a.hard_negatives,
        ..Default::default()
    };
    let mut sampler = PairSampler::new(train, scfg.clone(), a.seed);
    let mut val_sampler = PairSampler::new(
        val,
        SamplerConfig {
            gap_noise: false,
            ..scfg
        },
        a.seed ^ 0x5eed,
    );
    let val_batch = to_pair_batch(val_sampler.batch(a.val_pairs), true);
    let tcfg = TrainConfig {
        lr: a.lr,
        decay_steps: a.decay_steps,
        seed: a.seed,
        ..Default::default()
    };
    let mut trainer = Trainer::new(&net, tcfg).context("building the network")?;
    eprintln!(
        "training TrackletNet `{}` ({} parameters) for {} steps of {} pairs; validation: {} pairs from {}",
        a.arch,
        trainer.model().param_count(),
        a.steps,
        a.batch,
        val_batch.b,
        a.val_frames
    );
    let bar = crate::report::progress(
        a.steps as u64,
        "{bar:30} {pos}/{len} steps {msg} [{elapsed_precise}<{eta_precise}]",
    );
    let t0 = Instant::now();
    let (mut ema_loss, mut ema_acc) = (0.7f64, 0.5f64);
    for step in 1..=a.steps {
        let batch = to_pair_batch(sampler.batch(a.batch), true);
        let (loss, acc) = trainer.try_step(&batch)?;
        ema_loss = 0.98 * ema_loss + 0.02 * loss as f64;
        ema_acc = 0.98 * ema_acc + 0.02 * acc as f64;
        bar.set_message(format!(
            "loss {ema_loss:.3} acc {ema_acc:.3} lr {:.0e}",
            trainer.lr()
        ));
        bar.inc(1);
        if step % a.checkpoint_every == 0 || step == a.steps {
            let (vl, va, probs) = trainer.try_evaluate(&val_batch)?;
            let auc = roc_auc(&probs, val_batch.labels.as_deref().unwrap_or_default());
            let msg = format!(
                "step {step}: train loss {ema_loss:.4} acc {ema_acc:.4} | val loss {vl:.4} acc {va:.4} AUC {auc:.4} | {:.0} s",
                t0.elapsed().as_secs_f64()
            );
            bar.suspend(|| eprintln!("{msg}"));
            tracing::info!("{msg}");
            let ckpt = if step == a.steps {
                a.out.clone()
            } else {
                a.out.with_extension(format!("step{step}.safetensors"))
            };
            trainer
                .save(&ckpt)
                .with_context(|| format!("saving {}", ckpt.display()))?;
        }
    }
    bar.finish_and_clear();
    eprintln!(
        "saved {} after {:.0} s",
        a.out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
