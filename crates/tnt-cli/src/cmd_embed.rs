//! `tnt embed`: compute the re-ID embedding of every detection of sequences with frame images, into
//! the embedding cache that `tnt track` reads.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;

use crate::appearance::AppearanceArgs;

/// Arguments of `tnt embed`.
#[derive(Args, Debug)]
#[command(after_help = "\
Example:
  tnt embed ../shared/data/MOT15/train/PETS09-S2L1 --det det/det-frcnn.txt

Embeddings are cached per sequence, detection file and model (keyed by their contents), so a
following `tnt track` reuses them.")]
pub struct EmbedArgs {
    /// A benchmark root or one sequence folder.
    pub input: PathBuf,
    /// Only these sequences, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub seqs: Option<Vec<String>>,
    /// Detection file, relative to each sequence folder.
    #[arg(long, default_value = "det/det.txt")]
    pub det: PathBuf,
    #[command(flatten)]
    pub app: AppearanceArgs,
}

/// Runs `tnt embed`.
pub fn run(a: EmbedArgs) -> Result<()> {
    let seqs = tnt_mot::discover(&a.input, a.seqs.as_deref())?;
    let Some(app) = a.app.setup(&seqs)? else {
        bail!("nothing to embed: no frame images or no re-ID model (see the notes above)");
    };
    for s in &seqs {
        let det = s.dir.join(&a.det);
        let dets = tnt_mot::records::load_detections(&det, Some(s.info.seq_length))?;
        let t0 = Instant::now();
        let emb = app
            .sequence(s, &det, &dets, None)
            .with_context(|| format!("embedding {}", s.name()))?;
        let secs = t0.elapsed().as_secs_f64();
        match emb {
            Some(e) => eprintln!(
                "{}: {} detections x {}-d in {secs:.2} s ({:.1} crops/s incl. decoding; cache {})",
                s.name(),
                e.len(),
                e.dim(),
                e.len() as f64 / secs.max(1e-9),
                app.cache
                    .as_deref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_else(|| "off".into())
            ),
            None => eprintln!("{}: no frame images, skipped", s.name()),
        }
    }
    Ok(())
}
