//! `tnt bench`: benchmark programs that time `tnt`'s stages and print their numbers.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use clap::{Args, Subcommand};
use tnt_mot::{EvalOptions, FrameSel};

/// Benchmarks.
#[derive(Subcommand, Debug)]
pub enum BenchCmd {
    /// Time evaluation (parse + preprocess + all metrics) for one tracker and for many at once.
    Eval(BenchEvalArgs),
}

/// Arguments of `tnt bench eval`.
#[derive(Args, Debug)]
pub struct BenchEvalArgs {
    /// Ground truth root or sequence.
    #[arg(long)]
    pub gt: PathBuf,
    /// Tracker folders; the benchmark scores the first alone, then all of them together.
    #[arg(long, required = true, num_args = 1..)]
    pub tracker: Vec<PathBuf>,
    /// Repetitions per measurement (the median is reported).
    #[arg(long, default_value_t = 10)]
    pub repeat: usize,
    /// Frames to score.
    #[arg(long, default_value = "all", value_parser = FrameSel::parse)]
    pub frames: FrameSel,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time<F: FnMut() -> Result<()>>(repeat: usize, mut f: F) -> Result<(f64, f64)> {
    let mut t = Vec::with_capacity(repeat);
    for _ in 0..repeat.max(1) {
        let s = Instant::now();
        f()?;
        t.push(s.elapsed().as_secs_f64());
    }
    let min = t.iter().copied().fold(f64::INFINITY, f64::min);
    Ok((median(t), min))
}

/// Runs `tnt bench eval`.
pub fn run(cmd: BenchCmd) -> Result<()> {
    let BenchCmd::Eval(a) = cmd;
    let seqs = tnt_mot::discover(&a.gt, None)?;
    let opts = EvalOptions {
        frames: a.frames,
        ..Default::default()
    };
    let frames: u64 = seqs.iter().map(|s| s.info.seq_length as u64).sum();
    println!(
        "tnt bench eval: {} sequences, {frames} frames, {} threads, median of {} runs",
        seqs.len(),
        rayon::current_num_threads(),
        a.repeat
    );
    let (m, lo) = time(a.repeat, || {
        tnt_mot::eval::load_all_gt(&seqs).map(|_| ())?;
        Ok(())
    })?;
    println!(
        "  load gt only              median {:8.2} ms   min {:8.2} ms",
        m * 1e3,
        lo * 1e3
    );
    for set in [&a.tracker[..1], &a.tracker[..]] {
        let (m, lo) = time(a.repeat, || {
            let gts = tnt_mot::eval::load_all_gt(&seqs)?;
            tnt_mot::evaluate(&gts, set, &opts, &|| {})?;
            Ok(())
        })?;
        println!(
            "  {:2} tracker(s), end to end median {:8.2} ms   min {:8.2} ms   {:8.0} frames/s",
            set.len(),
            m * 1e3,
            lo * 1e3,
            (frames as f64 * set.len() as f64) / m
        );
        if a.tracker.len() == 1 {
            break;
        }
    }
    Ok(())
}
