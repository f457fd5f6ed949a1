//! `tnt demo`: the built-in main job. Generates a synthetic scene with ground truth, tracks it with
//! tnt, scores it, and prints the metrics beside a tracklets-only baseline.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use tnt_mot::{EvalOptions, FrameSel};
use tnt_track::synthetic::{generate, SceneSpec};

use crate::{cmd_track, settings};

/// Arguments of `tnt demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Scene seed.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Frames (at least 1).
    #[arg(long, default_value_t = 600, value_parser = crate::at_least::<u32>(1))]
    pub frames: u32,
    /// Objects over the sequence (at least 1).
    #[arg(long, default_value_t = 40, value_parser = crate::at_least::<usize>(1))]
    pub objects: usize,
    /// Keep the scene and results here (default: a temporary folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override one tracker setting (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Runs `tnt demo`.
pub fn run(a: DemoArgs) -> Result<()> {
    let tmp;
    let root = match &a.out {
        Some(p) => p.clone(),
        None => {
            tmp = std::env::temp_dir().join(format!("tnt-demo-{}", std::process::id()));
            tmp
        }
    };
    let spec = SceneSpec {
        seed: a.seed,
        frames: a.frames,
        objects: a.objects,
        ..Default::default()
    };
    let scene = generate(&spec);
    let seq_dir = scene.write(&root.join("data"), "SYNTH-01")?;
    println!(
        "synthetic scene: {} frames, {} objects, {} gt boxes, {} detections (seed {})",
        spec.frames,
        spec.objects,
        scene.gt.len(),
        scene.dets.len(),
        spec.seed
    );
    let seq = tnt_mot::SeqDir::open(&seq_dir)?;
    let gts = tnt_mot::eval::load_all_gt(std::slice::from_ref(&seq))?;
    let mut runs = Vec::new();
    for (name, extra) in [
        ("tracklets-only", vec!["linking=\"none\"".to_string()]),
        ("tnt", vec![]),
        ("tnt-motion-cost", vec!["cost=motion".to_string()]),
    ] {
        let mut sets = a.set.clone();
        sets.extend(extra);
        let cfg = settings::load(None, &sets)?;
        let scorer = cmd_track::scorer(&cfg, None, settings::Preset::Default)?;
        let tnt_track::TrackOutput {
            records: recs,
            stats,
            ..
        } = cmd_track::track_sequence(
            &seq,
            std::path::Path::new("det/det.txt"),
            FrameSel::All,
            &cfg,
            scorer.as_ref(),
            None,
            None,
        )?;
        let dir = root.join(name);
        tnt_mot::records::write_tracks(&dir.join("SYNTH-01.txt"), &recs)?;
        println!(
            "{name:>15}: {} tracklets, {} edges, {} trajectories, {:.1} ms",
            stats.tracklets,
            stats.edges,
            stats.trajectories,
            1e3 * (stats.t_tracklets + stats.t_graph + stats.t_costs + stats.t_cluster)
        );
        runs.push(dir);
    }
    let res = tnt_mot::evaluate(&gts, &runs, &EvalOptions::default(), &|| {})?;
    println!(
        "\n{:<16} {:>7} {:>7} {:>7} {:>7} {:>6} {:>6}",
        "tracker", "HOTA", "IDF1", "MOTA", "AssA", "IDSW", "Frag"
    );
    for r in &res {
        let c = &r.combined;
        println!(
            "{:<16} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>6} {:>6}",
            r.tracker,
            100.0 * c.get("HOTA").map(|v| v.as_f64()).unwrap_or(0.0),
            100.0 * c.identity.idf1,
            100.0 * c.clear.mota,
            100.0 * c.get("AssA").map(|v| v.as_f64()).unwrap_or(0.0),
            c.clear.idsw,
            c.clear.frag
        );
    }
    println!("\nscene and results: {}", root.display());
    let r = root.display();
    println!(
        "to look at them:\n  tnt eval --gt {r}/data --tracker {r}/tnt-motion-cost --tracker {r}/tnt --timeline {r}/pics   # then open {r}/pics/index.html\n  tnt render {r}/data/SYNTH-01 --tracker {r}/tnt --gt --out {r}/frames"
    );
    Ok(())
}
