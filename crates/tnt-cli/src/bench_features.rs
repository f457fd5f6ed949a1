//! `tnt bench features`: ORB against SIFT and Lucas-Kanade flow as the point matcher of camera
//! motion, on real frame pairs: time per pair, matches, and the accuracy of the F and H they give.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use tnt_geom::alternatives::{corresponding_points, PointMatcher};
use tnt_geom::features::FeatureOptions;
use tnt_geom::frame::Gray;
use tnt_geom::fundamental::symmetric_error;
use tnt_geom::ransac::{ransac, Fundamental, Homography, RansacOptions};
use tnt_geom::{apply, EstimateOptions, Mat3, Pt};

use crate::cmd_bench::median;

/// Arguments of `tnt bench features`.
#[derive(Args, Debug)]
#[command(after_help = "\
Example:
  tnt bench features ../shared/data/MOT17-mini/train --seqs MOT17-10-FRCNN,MOT17-11-FRCNN,MOT17-13-FRCNN

For each consecutive frame pair, each matcher's points are split (every fourth match held out);
F is fitted by RANSAC on the rest. `own`: median symmetric epipolar error of that F on its own
held-out matches; `pooled`: on the held-out matches of all three matchers together, the same
yardstick for each. A sequence made by `tnt synth moving-camera` (camera.txt) also gets `H err`:
the median distance, over a 5x5 grid, between the RANSAC homography of all matches and the exact
camera motion. Times are wall time per pair as in a sequence (each frame's points found once),
with the machine's threads.")]
pub struct BenchFeaturesArgs {
    /// A benchmark root or one sequence folder (with images).
    pub input: PathBuf,
    /// Only these sequences, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub seqs: Option<Vec<String>>,
    /// Most frame pairs per sequence (from frame 1; at least 1).
    #[arg(long, default_value_t = 10, value_parser = crate::at_least::<u32>(1))]
    pub pairs: u32,
    /// Detection file, relative to each sequence folder (its boxes' points are dropped).
    #[arg(long, default_value = "det/det.txt")]
    pub det: PathBuf,
}

#[derive(Default, Clone)]
struct Acc {
    t_points: f64,
    t_match: f64,
    matches: usize,
    pairs: usize,
    own: Vec<f64>,
    pooled: Vec<f64>,
    h_err: Vec<f64>,
}

/// Matched points in two frames, index by index.
type Matches = (Vec<Pt>, Vec<Pt>);

/// Every fourth match held out; the rest fit.
fn split(p: &[Pt], q: &[Pt]) -> (Matches, Matches) {
    let (mut fit, mut held) = ((vec![], vec![]), (vec![], vec![]));
    for (i, (a, b)) in p.iter().zip(q).enumerate() {
        let t = if i % 4 == 0 { &mut held } else { &mut fit };
        t.0.push(*a);
        t.1.push(*b);
    }
    (fit, held)
}

/// Median grid-point distance between `h` and the exact transform `truth` over a `w` x `h` frame.
fn grid_error(h: &Mat3, truth: &Mat3, w: f64, ht: f64) -> f64 {
    let mut d = Vec::with_capacity(25);
    for gx in 0..5 {
        for gy in 0..5 {
            let p = [w * (0.1 + 0.2 * gx as f64), ht * (0.1 + 0.2 * gy as f64)];
            if let (Some(a), Some(b)) = (apply(h, p), apply(truth, p)) {
                d.push(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt());
            }
        }
    }
    median(&mut d)
}

/// Runs `tnt bench features`.
pub fn run(a: BenchFeaturesArgs) -> Result<()> {
    let seqs = tnt_mot::discover(&a.input, a.seqs.as_deref())?;
    let opts = FeatureOptions::default();
    let est = EstimateOptions::default();
    println!(
        "tnt bench features: {} points per frame, frames downscaled to <= {} px wide, {} threads",
        opts.keypoints,
        opts.max_width,
        rayon::current_num_threads()
    );
    let mut total = vec![Acc::default(); PointMatcher::ALL.len()];
    for seq in &seqs {
        if !tnt_reid::has_images(seq) {
            println!("{}: no frame images, skipped", seq.name());
            continue;
        }
        let len = seq.info.seq_length;
        let dets = tnt_mot::records::load_detections(&seq.dir.join(&a.det), Some(len))?;
        let boxes = crate::camera::boxes_per_frame(&dets, len);
        let cam = seq.dir.join("camera.txt");
        let truth = if cam.is_file() {
            Some(crate::cmd_synth::read_camera_txt(&cam)?)
        } else {
            None
        };
        let last = len.min(a.pairs + 1);
        let bar = crate::report::progress(
            u64::from(last),
            &format!("{{bar:30}} {{pos}}/{{len}} frames ({}) {{eta}}", seq.name()),
        );
        let mut acc = vec![Acc::default(); PointMatcher::ALL.len()];
        let mut prev: Option<Gray> = None;
        let (mut fw, mut fh) = (0.0, 0.0);
        for f in 1..=last {
            let path = seq.image_path(f);
            let g = Gray::load(&path, opts.max_width)
                .with_context(|| format!("reading {}", path.display()))?;
            (fw, fh) = (g.full.0 as f64, g.full.1 as f64);
            bar.inc(1);
            let Some(p) = prev.replace(g) else {
                continue;
            };
            let g = prev.as_ref().expect("just set");
            let (ba, bb) = (&boxes[f as usize - 2], &boxes[f as usize - 1]);
            let ro = RansacOptions {
                threshold: est.f_threshold * p.scale as f64,
                ..Default::default()
            };
            let hro = RansacOptions {
                threshold: est.h_threshold * p.scale as f64,
                ..Default::default()
            };
            let mut fits = Vec::new();
            let mut held_all = (Vec::new(), Vec::new());
            for (i, m) in PointMatcher::ALL.iter().enumerate() {
                let (pp, qq, tp, tm) = corresponding_points(*m, &p, g, ba, bb, &opts)?;
                // In a sequence each frame's points are found once: ORB and SIFT pay for one
                // frame per pair, flow for the corners of the first frame only.
                let per_pair = if *m == PointMatcher::Flow {
                    tp
                } else {
                    tp / 2.0
                };
                let s = &mut acc[i];
                s.t_points += per_pair;
                s.t_match += tm;
                s.matches += pp.len();
                s.pairs += 1;
                let (fit, held) = split(&pp, &qq);
                let fm = ransac::<Fundamental>(&fit.0, &fit.1, &ro).map(|r| r.model);
                if let Some(fm) = &fm {
                    s.own.extend(
                        held.0
                            .iter()
                            .zip(&held.1)
                            .map(|(x, y)| symmetric_error(fm, *x, *y)),
                    );
                }
                if let Some(t) = &truth {
                    let k = f as usize - 2;
                    if let (Some(h), Some(tr)) = (
                        ransac::<Homography>(&pp, &qq, &hro),
                        tnt_geom::synth::relative(t, k),
                    ) {
                        s.h_err.push(grid_error(&h.model, &tr, fw, fh));
                    }
                }
                held_all.0.extend(held.0);
                held_all.1.extend(held.1);
                fits.push(fm);
            }
            for (i, fm) in fits.iter().enumerate() {
                if let Some(fm) = fm {
                    acc[i].pooled.extend(
                        held_all
                            .0
                            .iter()
                            .zip(&held_all.1)
                            .map(|(x, y)| symmetric_error(fm, *x, *y)),
                    );
                }
            }
        }
        bar.finish_and_clear();
        println!(
            "{} ({}x{}, {} pairs):",
            seq.name(),
            fw,
            fh,
            last.saturating_sub(1)
        );
        for (i, m) in PointMatcher::ALL.iter().enumerate() {
            report(m.name(), &mut acc[i]);
            let t = &mut total[i];
            t.t_points += acc[i].t_points;
            t.t_match += acc[i].t_match;
            t.matches += acc[i].matches;
            t.pairs += acc[i].pairs;
            t.own.append(&mut acc[i].own);
            t.pooled.append(&mut acc[i].pooled);
            t.h_err.append(&mut acc[i].h_err);
        }
    }
    if seqs.len() > 1 {
        println!("all sequences:");
        for (i, m) in PointMatcher::ALL.iter().enumerate() {
            report(m.name(), &mut total[i]);
        }
    }
    Ok(())
}

fn report(name: &str, s: &mut Acc) {
    let n = s.pairs.max(1) as f64;
    let h = if s.h_err.is_empty() {
        String::new()
    } else {
        format!("  H err {:.3} px", median(&mut s.h_err))
    };
    println!(
        "  {:<8} points {:6.1} ms + matching {:6.1} ms = {:6.1} ms/pair | {:5.0} matches/pair | F err own {:.3} px, pooled {:.3} px{h}",
        name,
        1e3 * s.t_points / n,
        1e3 * s.t_match / n,
        1e3 * (s.t_points + s.t_match) / n,
        s.matches as f64 / n,
        median(&mut s.own),
        median(&mut s.pooled),
    );
}
