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
    /// Time re-ID embedding: crops/s of the network alone (batched real crops) and of decoding +
    /// cropping + network on a sequence's frames, with GFLOP/s.
    Embed(BenchEmbedArgs),
    /// Time TrackletNet scoring (pairs/s, MAC per pair) for the `fast` and `paper` configurations
    /// at several appearance-row counts d.
    Trackletnet(BenchNetArgs),
    /// Time camera-motion estimation (ms per frame pair: decode, features, matching, RANSAC) and
    /// measure the paper's Table 3 (association FDR / FNR) with each motion mode.
    Camera(BenchCameraArgs),
    /// Compare ORB with SIFT and Lucas-Kanade flow as camera-motion point matchers: ms per frame
    /// pair, matches, and the accuracy of the fundamental matrix and homography they give.
    Features(crate::bench_features::BenchFeaturesArgs),
}

/// Arguments of `tnt bench camera`.
#[derive(Args, Debug)]
#[command(after_help = "\
Example:
  tnt bench camera ../shared/data/MOT17-mini/train --seqs MOT17-10-FRCNN,MOT17-11-FRCNN,MOT17-13-FRCNN

Estimates are recomputed (never read from the cache). Stage times are summed work per frame pair
(frames are processed two at a time on a 2-core machine); `wall` is elapsed time per pair.
Association errors (Table 3 of the paper): detections matched to ground truth per frame (IoU >= 0.5);
FP = links between two different objects, FN = consecutive detections of one object left unlinked.
A sequence made by `tnt synth moving-camera` also gets a `truth` row: its own camera.txt as the
homography of every pair (the exact camera motion when the source was filmed by a static camera).")]
pub struct BenchCameraArgs {
    /// A benchmark root or one sequence folder (with images).
    pub input: PathBuf,
    /// Only these sequences, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub seqs: Option<Vec<String>>,
    /// Frames scored for the association errors.
    #[arg(long, default_value = "all", value_parser = FrameSel::parse)]
    pub frames: FrameSel,
    /// Detection file, relative to each sequence folder.
    #[arg(long, default_value = "det/det.txt")]
    pub det: PathBuf,
    /// Tracker settings file (a `[tracker]` table).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override one setting (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

fn bench_camera(a: BenchCameraArgs) -> Result<()> {
    use tnt_geom::MotionKind;
    use tnt_track::camera::MotionMode;
    let cfg = crate::settings::load(a.config.as_deref(), &a.set)?;
    let seqs = tnt_mot::discover(&a.input, a.seqs.as_deref())?;
    let modes = [
        MotionMode::Velocity,
        MotionMode::Auto,
        MotionMode::Homography,
        MotionMode::Epipolar,
    ];
    // Row `modes.len()`: the virtual camera of a generated sequence (`camera.txt`) as homography
    // steps; the exact camera motion when the source sequence was filmed by a static camera.
    let mut totals = vec![tnt_track::links::LinkCounts::default(); modes.len() + 1];
    let mut any_truth = false;
    for seq in &seqs {
        let len = seq.info.seq_length;
        let det_path = seq.dir.join(&a.det);
        let mut dets = tnt_mot::records::load_detections(&det_path, Some(len))?;
        tnt_track::detections::normalise_scores(&mut dets, cfg.score_norm, cfg.rank_floor);
        let t0 = Instant::now();
        let Some((steps, st)) =
            crate::camera::sequence_motion(seq, &dets, MotionMode::Auto, None, None)?
        else {
            println!("{}: no frame images, skipped", seq.name());
            continue;
        };
        let wall = t0.elapsed().as_secs_f64();
        let pairs = steps.len().max(1) as f64;
        let (w, h) = seq.info.image_size()?;
        let count = |k: MotionKind| steps.iter().filter(|s| s.kind == k).count();
        println!(
            "{} ({w}x{h}, {} pairs): wall {:.1} ms/pair | work per pair: decode {:.1}, features {:.1}, matching {:.1}, estimation {:.1} ms | matches {:.0}/pair | static {}, homography {}, epipolar {}, unknown {}",
            seq.name(),
            steps.len(),
            1e3 * wall / pairs,
            1e3 * st.decode / pairs,
            1e3 * st.features / pairs,
            1e3 * st.matching / pairs,
            1e3 * st.estimation / pairs,
            steps.iter().map(|s| s.matches as f64).sum::<f64>() / pairs,
            count(MotionKind::Static),
            count(MotionKind::Homography),
            count(MotionKind::Epipolar),
            count(MotionKind::Unknown),
        );
        let gt_path = seq.gt_path();
        if !gt_path.is_file() {
            continue;
        }
        let (gt, _) = tnt_mot::records::load_gt(&gt_path, None, Some(len))?;
        let (first, last) = a.frames.resolve(len)?;
        let (_, local) = tnt_track::pipeline::local_window(&dets, first, last);
        let gt = tnt_mot::records::gt_window(&gt, first, last);
        let image = seq
            .info
            .image_size()
            .ok()
            .map(|(w, h)| (w as f64, h as f64));
        let local_steps = tnt_track::pipeline::window_steps(&steps, first, last);
        let score = |motion: MotionMode, steps: &[tnt_geom::PairMotion]| {
            let c = tnt_track::TrackerConfig {
                motion,
                ..cfg.clone()
            };
            tnt_track::links::link_errors(&local, last + 1 - first, image, &c, Some(steps), &gt)
        };
        for (i, m) in modes.iter().enumerate() {
            let counts = score(*m, local_steps);
            totals[i] = totals[i] + counts;
            println!("{}", counts_line(m.name(), &counts));
        }
        let cam = seq.dir.join("camera.txt");
        if cam.is_file() {
            let path = crate::cmd_synth::read_camera_txt(&cam)?;
            let exact: Vec<tnt_geom::PairMotion> = (0..path.len().saturating_sub(1))
                .map(|k| {
                    tnt_geom::PairMotion::known(
                        tnt_geom::synth::relative(&path, k)
                            .unwrap_or_else(tnt_geom::Mat3::identity),
                    )
                })
                .collect();
            let counts = score(
                MotionMode::Homography,
                tnt_track::pipeline::window_steps(&exact, first, last),
            );
            totals[modes.len()] = totals[modes.len()] + counts;
            any_truth = true;
            println!(
                "{}  (the generator's camera, camera.txt: exact for a static source)",
                counts_line("truth", &counts)
            );
        }
    }
    if seqs.len() > 1 {
        println!("all sequences:");
        let names: Vec<&str> = modes
            .iter()
            .map(|m| m.name())
            .chain(any_truth.then_some("truth"))
            .collect();
        for (m, c) in names.iter().zip(&totals) {
            println!("{}", counts_line(m, c));
        }
    }
    Ok(())
}

/// One motion mode's association errors as a report line.
fn counts_line(name: &str, c: &tnt_track::links::LinkCounts) -> String {
    format!(
        "  {:<10} TP {:>6} FP {:>4} FN {:>5}  FDR {:>5.2}%  FNR {:>5.2}%",
        name,
        c.tp,
        c.fp,
        c.fn_,
        100.0 * c.fdr(),
        100.0 * c.fnr()
    )
}

/// Arguments of `tnt bench trackletnet`.
#[derive(Args, Debug)]
pub struct BenchNetArgs {
    /// Appearance rows to measure, comma-separated (0 = location only, 512 = the full embedding).
    #[arg(long, value_delimiter = ',', default_value = "0,16,64,512")]
    pub rows: Vec<usize>,
    /// Pairs per forward pass (at least 1).
    #[arg(long, default_value_t = 256, value_parser = crate::at_least::<usize>(1))]
    pub batch: usize,
    /// Timed passes (at least 1).
    #[arg(long, default_value_t = 3, value_parser = crate::at_least::<usize>(1))]
    pub passes: usize,
}

fn bench_net(a: BenchNetArgs) -> Result<()> {
    let device = crate::device::get()?;
    println!(
        "tnt bench trackletnet: device {} (CUDA {}), batch {}, {} timed passes, {} threads",
        crate::device::spec(),
        if tnt_nn::CUDA_BUILT {
            "built in"
        } else {
            "not built"
        },
        a.batch,
        a.passes,
        rayon::current_num_threads()
    );
    for (name, make) in [
        (
            "fast",
            tnt_nn::TrackletNetConfig::fast as fn(usize) -> tnt_nn::TrackletNetConfig,
        ),
        ("paper", tnt_nn::TrackletNetConfig::paper),
    ] {
        for &d in &a.rows {
            let cfg = make(d);
            // The paper network's 512-row branch is slow; fewer pairs keep the run short.
            let batch = if name == "paper" && d > 64 {
                a.batch.min(16)
            } else {
                a.batch
            };
            let pps = tnt_nn::bench_pairs_per_second(&cfg, batch, a.passes, &device);
            println!(
                "{name:>5} d={d:<4} {:>10.1} pairs/s  {:>10.3} MMAC/pair",
                pps,
                cfg.macs_per_pair() as f64 / 1e6
            );
        }
    }
    Ok(())
}

/// Arguments of `tnt bench embed`.
#[derive(Args, Debug)]
pub struct BenchEmbedArgs {
    /// A sequence folder with frame images.
    pub seq: PathBuf,
    /// Detection file, relative to the sequence folder.
    #[arg(long, default_value = "det/det.txt")]
    pub det: PathBuf,
    /// Crops to embed per repetition (at least 1).
    #[arg(long, default_value_t = 256, value_parser = crate::at_least::<usize>(1))]
    pub crops: usize,
    /// Crops per forward pass (at least 1) [default: the network's own, as `tnt track` uses:
    /// 8 for the i16 and fp32 AVX2 networks, else 32].
    #[arg(long, value_parser = crate::at_least::<usize>(1))]
    pub batch: Option<usize>,
    /// Repetitions (the median is reported; at least 1).
    #[arg(long, default_value_t = 3, value_parser = crate::at_least::<usize>(1))]
    pub repeat: usize,
    /// Re-ID model (safetensors or torch checkpoint) [default: as `tnt track` finds it].
    #[arg(long)]
    pub reid_model: Option<PathBuf>,
    /// Also write the crops (N x 3 x 128 x 64 f32) and their embeddings (N x 512 f32) here, for
    /// comparing against another implementation on exactly these inputs.
    #[arg(long)]
    pub dump: Option<PathBuf>,
    /// Skip the fp32 burn network on the same crops (the slow part: it is timed as well, and
    /// the fast network's embeddings are compared with it).
    #[arg(long)]
    pub no_reference: bool,
}

fn bench_embed(a: BenchEmbedArgs) -> Result<()> {
    use tnt_reid::crop::{crop_into, CROP_LEN};
    let seq = tnt_mot::SeqDir::open(&a.seq)?;
    let dets = tnt_mot::records::load_detections(&seq.dir.join(&a.det), Some(seq.info.seq_length))?;
    let path = crate::appearance::reid_path(a.reid_model.as_deref()).ok_or_else(|| {
        anyhow::anyhow!("no re-ID model: pass --reid-model or run `tnt models fetch`")
    })?;
    let weights = crate::appearance::load_reid(&path)?;
    let mut emb = tnt_reid::Embedder::new(&weights, &crate::device::get()?);
    if let Some(b) = a.batch {
        emb.batch = b.max(1);
    }
    // Real crops: the first `crops` detections in frame order.
    let mut crops = Vec::with_capacity(a.crops * CROP_LEN);
    let mut frame = 0;
    let mut img = (0, 0, Vec::new());
    for d in dets.iter().take(a.crops) {
        if d.frame != frame {
            frame = d.frame;
            img = tnt_reid::decode(&seq.image_path(frame))?;
        }
        let mut c = vec![0.0f32; CROP_LEN];
        crop_into(
            &img.2,
            img.0,
            img.1,
            (d.bbox.x, d.bbox.y, d.bbox.w, d.bbox.h),
            &mut c,
        );
        crops.extend(c);
    }
    let n = crops.len() / CROP_LEN;
    let gflop = tnt_reid::flops_per_crop() / 1e9;
    println!(
        "tnt bench embed: {n} real crops of {}, batch {}, {} threads, {gflop:.3} GFLOP per crop, median of {} runs",
        seq.name(),
        emb.batch,
        rayon::current_num_threads(),
        a.repeat
    );
    let time = |e: &tnt_reid::Embedder| {
        let _ = e.embed_crops(&crops[..CROP_LEN * n.min(e.batch)]); // warm-up
        let mut times = Vec::new();
        let mut out = Vec::new();
        for _ in 0..a.repeat {
            let t = Instant::now();
            out = e.embed_crops(&crops);
            times.push(t.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let t = times[times.len() / 2];
        println!(
            "network only ({:>11}): {:8.1} crops/s  {:7.1} GFLOP/s  ({:.2} ms per crop)",
            e.backend(),
            n as f64 / t,
            n as f64 * gflop / t,
            1e3 * t / n as f64
        );
        out
    };
    let out = time(&emb);
    if emb.backend() != "burn" && !a.no_reference {
        // The fp32 burn network on the same crops, and how close the fast embeddings are to it.
        let mut reference =
            tnt_reid::Embedder::with_backend(&weights, &tnt_reid::cpu_device(), false);
        reference.batch = emb.batch;
        let r = time(&reference);
        let cos: Vec<f64> = out
            .chunks_exact(tnt_reid::DIM)
            .zip(r.chunks_exact(tnt_reid::DIM))
            .map(|(x, y)| {
                x.iter()
                    .zip(y)
                    .map(|(a, b)| (*a as f64) * (*b as f64))
                    .sum()
            })
            .collect();
        let min = cos.iter().copied().fold(f64::INFINITY, f64::min);
        let mean = cos.iter().sum::<f64>() / cos.len().max(1) as f64;
        println!(
            "cosine of {} to fp32 burn: min {min:.6}, mean {mean:.6}",
            emb.backend()
        );
    }
    // End to end on the frames: decode + crop + network (no cache).
    let sub: Vec<tnt_mot::Detection> = dets.iter().take(a.crops).copied().collect();
    let t0 = Instant::now();
    let _ = emb.embed_detections(&seq, &sub, &|_| {})?;
    let te = t0.elapsed().as_secs_f64();
    println!(
        "decode+crop+network: {:8.1} crops/s  ({} frames decoded)",
        sub.len() as f64 / te,
        sub.last().map(|d| d.frame).unwrap_or(0)
    );
    if let Some(dir) = &a.dump {
        std::fs::create_dir_all(dir)?;
        let le = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        tnt_mot::records::write_atomic(&dir.join("crops.f32"), &le(&crops))?;
        tnt_mot::records::write_atomic(&dir.join("embeddings.f32"), &le(&out))?;
        println!("wrote {n} crops and embeddings to {}", dir.display());
    }
    Ok(())
}

/// Arguments of `tnt bench track`.
#[derive(Args, Debug)]
pub struct BenchTrackArgs {
    /// Benchmark root or sequence.
    pub input: PathBuf,
    /// Repetitions (the median is reported; at least 1).
    #[arg(long, default_value_t = 5, value_parser = crate::at_least::<usize>(1))]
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
    /// Edge model file, as for `tnt track`: a TrackletNet `.safetensors` or a linear `.toml`.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Settings and built-in edge model, as for `tnt track`.
    #[arg(long, value_enum, default_value = "default")]
    pub preset: crate::settings::Preset,
}

fn bench_track(a: BenchTrackArgs) -> Result<()> {
    use rayon::prelude::*;
    let mut cfg = crate::settings::load_preset(a.preset, a.config.as_deref(), &a.set)?;
    crate::cmd_track::cost_for_model(&mut cfg, a.model.as_deref(), &a.set);
    let seqs = tnt_mot::discover(&a.input, None)?;
    let scorer = crate::cmd_track::scorer(&cfg, a.model.as_deref(), a.preset)?;
    let det = std::path::Path::new("det/det.txt");
    let mut stage = [0.0f64; 4];
    let mut frames = 0u64;
    let mut edges = 0usize;
    let (m, lo) = time(a.repeat, || {
        let res: Vec<_> = seqs
            .par_iter()
            .map(|s| {
                crate::cmd_track::track_sequence(
                    s,
                    det,
                    a.frames,
                    &cfg,
                    scorer.as_ref(),
                    None,
                    None,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        stage = [0.0; 4];
        frames = 0;
        edges = 0;
        for st in res.iter().map(|r| &r.stats) {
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
    /// Repetitions per measurement (the median is reported; at least 1).
    #[arg(long, default_value_t = 10, value_parser = crate::at_least::<usize>(1))]
    pub repeat: usize,
    /// Frames to score.
    #[arg(long, default_value = "all", value_parser = FrameSel::parse)]
    pub frames: FrameSel,
}

/// The upper median of `v` (NaN when empty), as the benchmark programs report it.
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time<F: FnMut() -> Result<()>>(repeat: usize, mut f: F) -> Result<(f64, f64)> {
    let mut t = Vec::with_capacity(repeat);
    for _ in 0..repeat {
        let s = Instant::now();
        f()?;
        t.push(s.elapsed().as_secs_f64());
    }
    let min = t.iter().copied().fold(f64::INFINITY, f64::min);
    Ok((median(&mut t), min))
}

/// Runs `tnt bench eval`.
pub fn run(cmd: BenchCmd) -> Result<()> {
    let a = match cmd {
        BenchCmd::Eval(a) => a,
        BenchCmd::Track(a) => return bench_track(a),
        BenchCmd::Embed(a) => return bench_embed(a),
        BenchCmd::Trackletnet(a) => return bench_net(a),
        BenchCmd::Camera(a) => return bench_camera(a),
        BenchCmd::Features(a) => return crate::bench_features::run(a),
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
