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
    /// Time `tnt track` on a benchmark root: frames/s end to end and per stage.
    Track(BenchTrackArgs),
}

/// Arguments of `tnt bench track`.
#[derive(Args, Debug)]
pub struct BenchTrackArgs {
    /// Benchmark root or sequence.
    pub input: PathBuf,
    /// Repetitions (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Frames to track.
    #[arg(long, default_value = "all", value_parser = FrameSel::parse)]
    pub frames: FrameSel,
    /// TOML settings file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Setting overrides.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// TrackletNet model file.
    #[arg(long)]
    pub model: Option<PathBuf>,
}

fn bench_track(a: BenchTrackArgs) -> Result<()> {
    use rayon::prelude::*;
    let cfg = crate::settings::load(a.config.as_deref(), &a.set)?;
    let seqs = tnt_mot::discover(&a.input, None)?;
    let scorer = crate::cmd_track::scorer(&cfg, a.model.as_deref())?;
    let det = std::path::Path::new("det/det.txt");
    let mut stage = [0.0f64; 4];
    let mut frames = 0u64;
    let mut edges = 0usize;
    let (m, lo) = time(a.repeat, || {
        let res: Vec<_> = seqs
            .par_iter()
            .map(|s| crate::cmd_track::track_sequence(s, det, a.frames, &cfg, scorer.as_ref()))
            .collect::<Result<Vec<_>>>()?;
        stage = [0.0; 4];
        frames = 0;
        edges = 0;
        for (_, st) in &res {
            stage[0] += st.t_tracklets;
            stage[1] += st.t_graph;
            stage[2] += st.t_costs;
            stage[3] += st.t_cluster;
            frames += st.frames as u64;
            edges += st.edges;
        }
        Ok(())
    })?;
    println!(
        "tnt bench track: {} sequences, {frames} frames, {edges} edges, cost {:?}, {} threads, median of {} runs",
        seqs.len(),
        cfg.cost,
        rayon::current_num_threads(),
        a.repeat
    );
    println!(
        "  end to end (load + track, no writing)  median {:8.2} ms  min {:8.2} ms  {:8.0} frames/s",
        m * 1e3,
        lo * 1e3,
        frames as f64 / m
    );
    println!(
        "  stage totals (summed over sequences, last run): tracklets {:.1} ms, graph {:.1} ms, edge costs {:.1} ms, clustering {:.1} ms",
        stage[0] * 1e3,
        stage[1] * 1e3,
        stage[2] * 1e3,
        stage[3] * 1e3
    );
    Ok(())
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
    let a = match cmd {
        BenchCmd::Eval(a) => a,
        BenchCmd::Track(a) => return bench_track(a),
    };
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
