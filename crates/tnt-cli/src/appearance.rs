//! Appearance for the commands: finding and loading the re-ID model, the embedding cache folder,
//! per-sequence embeddings with a progress bar, and the appearance edge model.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use tnt_mot::{Detection, SeqDir};
use tnt_reid::{Embedder, ReidWeights};
use tnt_track::appearance::{Embeddings, STACK_FEATURES};
use tnt_track::linear::LinearModel;

/// File name of the imported re-ID model in the cache's `models/` folder.
pub const REID_FILE: &str = "reid-market1501.safetensors";

/// The shipped appearance edge model (`models/edge-appearance.toml`), fitted by
/// `TNT_REID_BACKEND=burn tnt train ../shared/data/MOT15/train/PETS09-S2L1 --arch appearance --seed 0 --edge-rounds 1 --reid-model ../shared/models/deepsort-reid-market1501.t7 --out models/edge-appearance.toml`
/// (PETS09-S2L1 frames 1-397, fp32 embeddings; the bf16 default backend refits it within 1e-3).
pub const DEFAULT_APP_MODEL: &str = include_str!("../../../models/edge-appearance.toml");

/// When to use appearance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AppearanceMode {
    /// On when the sequence has frame images and a re-ID model is available.
    Auto,
    /// Location only.
    Off,
}

/// Appearance options shared by `track`, `train` and `embed`.
#[derive(Args, Debug, Clone)]
pub struct AppearanceArgs {
    /// Appearance embeddings: auto (on when frame images and a re-ID model exist) or off.
    #[arg(long, value_enum, default_value_t = AppearanceMode::Auto)]
    pub appearance: AppearanceMode,
    /// Re-ID model: a safetensors file from `tnt models import`, or a torch checkpoint (.t7/.pt)
    /// imported on the fly [default: $TNT_REID_MODEL, else the one `tnt models fetch` installed].
    #[arg(long)]
    pub reid_model: Option<PathBuf>,
    /// Embedding cache folder [default: $TNT_CACHE_DIR/embeddings or ~/.cache/tnt/embeddings].
    #[arg(long)]
    pub cache_dir: Option<PathBuf>,
    /// Do not read or write the embedding cache.
    #[arg(long)]
    pub no_cache: bool,
    /// Appearance edge model (TOML from `tnt train --arch appearance`) [default: built in].
    #[arg(long)]
    pub app_model: Option<PathBuf>,
}

/// tnt's cache root: `$TNT_CACHE_DIR`, else `$XDG_CACHE_HOME/tnt`, else `~/.cache/tnt`.
pub fn cache_root() -> PathBuf {
    if let Some(d) = std::env::var_os("TNT_CACHE_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("tnt");
    }
    std::env::var_os("HOME")
        .map(|h| PathBuf::from(h).join(".cache/tnt"))
        .unwrap_or_else(|| PathBuf::from(".tnt-cache"))
}

/// Where `tnt models fetch` / `tnt models import` install the re-ID model by default.
pub fn default_reid_path() -> PathBuf {
    cache_root().join("models").join(REID_FILE)
}

/// The re-ID model file to use: `given`, else `$TNT_REID_MODEL`, else the installed one if present.
pub fn reid_path(given: Option<&Path>) -> Option<PathBuf> {
    if let Some(p) = given {
        return Some(p.to_path_buf());
    }
    if let Some(p) = std::env::var_os("TNT_REID_MODEL") {
        return Some(PathBuf::from(p));
    }
    let d = default_reid_path();
    d.is_file().then_some(d)
}

/// Loads re-ID weights: safetensors by extension, else a torch checkpoint.
pub fn load_reid(path: &Path) -> Result<ReidWeights> {
    let w = if path.extension().is_some_and(|e| e == "safetensors") {
        ReidWeights::load(path)?
    } else {
        ReidWeights::from_torch(path)?
    };
    Ok(w)
}

/// Parses an appearance edge model file's text.
pub fn app_model_from_toml(text: &str, what: &str) -> Result<LinearModel> {
    crate::nn::linear_from_toml(text, what, &STACK_FEATURES)
}

impl AppearanceArgs {
    /// The cache folder, unless caching is off.
    pub fn cache(&self) -> Option<PathBuf> {
        if self.no_cache {
            return None;
        }
        Some(
            self.cache_dir
                .clone()
                .unwrap_or_else(|| cache_root().join("embeddings")),
        )
    }

    /// The appearance edge model (the file given, else the built-in one).
    pub fn edge_model(&self) -> Result<LinearModel> {
        match &self.app_model {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("reading {}", p.display()))?;
                app_model_from_toml(&text, &p.display().to_string())
            }
            None => app_model_from_toml(DEFAULT_APP_MODEL, "built-in appearance edge model"),
        }
    }

    /// Sets up appearance for `seqs`: `None` when it is off, when no sequence has images (a
    /// notice), or when no re-ID model is available in auto mode (a warning).
    pub fn setup(&self, seqs: &[SeqDir]) -> Result<Option<Appearance>> {
        if self.appearance == AppearanceMode::Off {
            return Ok(None);
        }
        let with_images = seqs.iter().filter(|s| tnt_reid::has_images(s)).count();
        if with_images == 0 {
            eprintln!("note: no frame images found; tracking with location features only");
            return Ok(None);
        }
        let Some(path) = reid_path(self.reid_model.as_deref()) else {
            eprintln!(
                "warning: frame images found but no re-ID model; run `tnt models fetch` or pass \
                 --reid-model (tracking with location features only)"
            );
            return Ok(None);
        };
        let weights = load_reid(&path)
            .with_context(|| format!("loading the re-ID model {}", path.display()))?;
        if with_images < seqs.len() {
            eprintln!(
                "note: {} of {} sequences have no frame images; those are tracked with location only",
                seqs.len() - with_images,
                seqs.len()
            );
        }
        let embedder = Embedder::new(&weights, &crate::device::get()?);
        tracing::info!(network = embedder.backend(), model = %path.display(), "re-ID");
        Ok(Some(Appearance {
            embedder,
            cache: self.cache(),
        }))
    }
}

/// A loaded re-ID network and the cache it uses.
pub struct Appearance {
    /// The network.
    pub embedder: Embedder,
    /// Cache folder, if caching.
    pub cache: Option<PathBuf>,
}

impl Appearance {
    /// The embeddings of `dets` (read from `det_path`) of `seq`, or `None` when it has no images:
    /// every row, or only the rows `i` with `needed[i]` (zeros in the others, unless the cache
    /// holds them).
    pub fn sequence(
        &self,
        seq: &SeqDir,
        det_path: &Path,
        dets: &[Detection],
        needed: Option<&[bool]>,
    ) -> Result<Option<Embeddings>> {
        if !tnt_reid::has_images(seq) {
            return Ok(None);
        }
        let bar = crate::report::progress(
            0,
            &format!(
                "{{bar:30}} {{pos}}/{{len}} crops embedded ({}) {{per_sec}} {{eta}}",
                seq.name()
            ),
        );
        let (v, computed) = self.embedder.sequence_embeddings(
            seq,
            det_path,
            dets,
            needed,
            self.cache.as_deref(),
            &|k, n| {
                bar.set_length(n as u64);
                bar.set_position(k as u64);
            },
        )?;
        bar.finish_and_clear();
        tracing::info!(
            seq = seq.name(),
            rows = dets.len(),
            needed = needed.map_or(dets.len(), |m| m.iter().filter(|&&u| u).count()),
            computed,
            "embeddings"
        );
        Ok(Some(Embeddings::new(tnt_reid::DIM, v)?))
    }
}
