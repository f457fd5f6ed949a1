//! Bootstrap intervals for `tnt eval --bootstrap` and `tnt tune --ci`: the metrics they cover, how
//! they are drawn from scored blocks ([`tnt_mot::bootstrap`]), and how they are printed.

use std::fmt::Write as _;

use anyhow::{bail, Result};
use clap::Args;
use serde_json::{json, Map, Value as Json};
use tnt_mot::bootstrap::{paired, BootstrapOptions, Interval, MetricFn, Spread, Unit};
use tnt_mot::Metrics;

/// The default block length, in frames.
const BLOCK_FRAMES: u32 = 100;
/// The default coverage.
const LEVEL: f64 = 0.95;

/// The bootstrap's options, shared by `tnt eval` and `tnt tune`.
#[derive(Args, Debug, Clone)]
pub struct BlockArgs {
    /// Length of the blocks the frames are cut into for the intervals, in frames (each block is
    /// scored on its own, so identities are cut at its borders).
    #[arg(long, default_value_t = BLOCK_FRAMES, value_parser = crate::at_least::<u32>(1))]
    pub block_frames: u32,
    /// Coverage of the intervals, in (0, 1).
    #[arg(long, default_value_t = LEVEL, value_parser = level)]
    pub level: f64,
    /// Seed of the bootstrap's draws.
    #[arg(long = "bootstrap-seed", default_value_t = 0)]
    pub seed: u64,
    /// What each resample redraws: `blocks` of frames within each sequence (how much a score
    /// depends on the stretches of footage scored, the tracker's decisions held fixed), or whole
    /// `sequences`, each scored whole (a difference that sits in a few sequences gets a wide
    /// interval; coarse with few sequences).
    #[arg(long, value_enum, default_value = "blocks")]
    pub resample: Resample,
}

/// CLI spelling of [`Unit`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Resample {
    /// Blocks of frames within each sequence.
    Blocks,
    /// Whole sequences.
    Sequences,
}

impl BlockArgs {
    /// Whether every option has its default (so that they can be refused without a bootstrap).
    fn is_default(&self) -> bool {
        self.block_frames == BLOCK_FRAMES
            && self.level == LEVEL
            && self.seed == 0
            && self.resample == Resample::Blocks
    }

    /// The block length to score sequences in: none when whole sequences are redrawn.
    pub fn scored_blocks(&self) -> Option<u32> {
        (self.resample == Resample::Blocks).then_some(self.block_frames)
    }

    /// What each resample draws from: the blocks of each sequence (`blocks`, with
    /// [`BlockArgs::scored_blocks`]), or the sequence's whole metrics when whole sequences are
    /// redrawn.
    pub fn units(&self, whole: &Metrics, blocks: Vec<Metrics>) -> Vec<Metrics> {
        match self.resample {
            Resample::Blocks => blocks,
            Resample::Sequences => vec![whole.clone()],
        }
    }

    /// Refuses these options when no bootstrap is asked for (`enabled` false; `flag` is the option
    /// that asks for one), and a block length given with whole-sequence resampling, where it
    /// means nothing.
    pub fn check(&self, enabled: bool, flag: &str) -> Result<()> {
        if !enabled && !self.is_default() {
            bail!("--block-frames, --level, --bootstrap-seed and --resample belong to {flag}");
        }
        if self.resample == Resample::Sequences && self.block_frames != BLOCK_FRAMES {
            bail!("--block-frames belongs to --resample blocks");
        }
        Ok(())
    }
}

/// The most resamples a bootstrap may draw (its draws are kept in memory: about 50 bytes per
/// resample and tracker).
pub const MAX_RESAMPLES: usize = 100_000;

/// Parses a resample count: a whole number in 1..=[`MAX_RESAMPLES`].
pub fn resamples(s: &str) -> Result<usize, String> {
    s.trim()
        .parse::<usize>()
        .ok()
        .filter(|n| (1..=MAX_RESAMPLES).contains(n))
        .ok_or_else(|| format!("expected a whole number of resamples in 1..={MAX_RESAMPLES}"))
}

fn level(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| *v > 0.0 && *v < 1.0)
        .ok_or_else(|| "expected a number in (0, 1), e.g. 0.95".into())
}

/// The metrics given intervals: name and value (a fraction).
pub const METRICS: [(&str, MetricFn); 3] = [("HOTA", hota), ("IDF1", idf1), ("MOTA", mota)];

fn hota(m: &Metrics) -> f64 {
    tnt_mot::metrics::mean(&m.hota.hota)
}

fn idf1(m: &Metrics) -> f64 {
    m.identity.idf1
}

fn mota(m: &Metrics) -> f64 {
    m.clear.mota
}

/// Intervals for several trackers (or `tnt tune`'s points), the first the reference of the
/// differences ([`Intervals::draw`]).
pub struct Intervals {
    /// The whole-selection value of each metric, per tracker.
    pub points: Vec<Vec<f64>>,
    /// The intervals, per tracker.
    pub spreads: Vec<Spread>,
    /// Blocks per resample (all sequences).
    pub blocks: usize,
    /// Sequences the blocks were redrawn within.
    pub sequences: usize,
    /// Sequences that are a single block.
    pub single: usize,
    /// How they were drawn.
    pub opts: BootstrapOptions,
    /// Block length in frames.
    pub block_frames: u32,
}

impl Intervals {
    /// Draws `resamples` resamples of `blocks` (see [`tnt_mot::bootstrap::paired`]).
    pub fn draw(
        blocks: &[Vec<Vec<Metrics>>],
        combined: &[&Metrics],
        resamples: usize,
        a: &BlockArgs,
    ) -> Result<Intervals> {
        let points: Vec<Vec<f64>> = combined
            .iter()
            .map(|m| METRICS.iter().map(|(_, f)| f(m)).collect())
            .collect();
        let fns: Vec<MetricFn> = METRICS.iter().map(|(_, f)| *f).collect();
        let opts = BootstrapOptions {
            unit: match a.resample {
                Resample::Blocks => Unit::Blocks,
                Resample::Sequences => Unit::Sequences,
            },
            resamples,
            seed: a.seed,
            level: a.level,
        };
        if blocks.iter().any(|t| t.iter().any(Vec::is_empty)) {
            bail!("the bootstrap needs every sequence scored in blocks");
        }
        let spreads = paired(blocks, &points, &fns, &opts)?;
        Ok(Intervals {
            points,
            spreads,
            blocks: blocks.first().map_or(0, |t| t.iter().map(Vec::len).sum()),
            sequences: blocks.first().map_or(0, Vec::len),
            single: blocks
                .first()
                .map_or(0, |t| t.iter().filter(|s| s.len() == 1).count()),
            opts,
            block_frames: a.block_frames,
        })
    }

    /// One line saying how the intervals were drawn (and a second one when some sequences are a
    /// single block, which add nothing to the spread).
    pub fn caption(&self) -> String {
        if self.opts.unit == Unit::Sequences {
            return format!(
                "bootstrap: {} resamples of whole sequences ({} sequences, each scored whole), \
                 {}% intervals, seed {}",
                self.opts.resamples,
                self.sequences,
                100.0 * self.opts.level,
                self.opts.seed
            );
        }
        let single = match self.single {
            0 => String::new(),
            1 => format!(
                "\nnote: 1 of the {} sequences is a single block and adds nothing to the spread \
                 (shorter --block-frames give it more)",
                self.sequences
            ),
            k => format!(
                "\nnote: {k} of the {} sequences are a single block each and add nothing to the \
                 spread (shorter --block-frames give them more)",
                self.sequences
            ),
        };
        let line = format!(
            "bootstrap: {} resamples of {}-frame blocks redrawn within each of {} sequence{} \
             ({} blocks, scored each on its own), {}% intervals, seed {}",
            self.opts.resamples,
            self.block_frames,
            self.sequences,
            if self.sequences == 1 { "" } else { "s" },
            self.blocks,
            100.0 * self.opts.level,
            self.opts.seed
        );
        line + &single
    }

    /// `value [lo, hi]` of tracker `t`'s metric `m` (percentages).
    pub fn value_cell(&self, t: usize, m: usize) -> String {
        cell(self.points[t][m], self.spreads[t].value[m])
    }

    /// `difference [lo, hi]` of tracker `t`'s metric `m` from the reference's (percentages).
    pub fn diff_cell(&self, t: usize, m: usize) -> String {
        cell(
            self.points[t][m] - self.points[0][m],
            self.spreads[t].diff[m],
        )
    }

    /// The table of `tnt eval --bootstrap`: each tracker's values, then each other tracker's
    /// differences from the first, with the share of resamples in which it is above.
    /// `what` heads the names' column (`tracker`, `point`).
    pub fn table(&self, what: &str, names: &[String]) -> String {
        let mut out = String::new();
        let w = names.iter().map(|n| n.len()).max().unwrap_or(7).max(7) + 2;
        let _ = writeln!(out, "{}", self.caption());
        let _ = write!(out, "{what:<w$}");
        for (name, _) in METRICS {
            let _ = write!(out, "{name:<24}");
        }
        end_line(&mut out);
        for (t, n) in names.iter().enumerate() {
            let _ = write!(out, "{n:<w$}");
            for m in 0..METRICS.len() {
                let _ = write!(out, "{:<24}", self.value_cell(t, m));
            }
            end_line(&mut out);
        }
        if names.len() > 1 {
            let _ = writeln!(
                out,
                "difference from {} (share of resamples in which it is above 0)",
                names[0]
            );
            for (t, n) in names.iter().enumerate().skip(1) {
                let _ = write!(out, "{n:<w$}");
                for m in 0..METRICS.len() {
                    let c = format!(
                        "{} ({:.0}%)",
                        self.diff_cell(t, m),
                        100.0 * self.spreads[t].above[m]
                    );
                    let _ = write!(out, "{c:<32}");
                }
                end_line(&mut out);
            }
        }
        out
    }

    /// The CSV columns the intervals add (fractions): per metric `M_lo`, `M_hi`, then the
    /// difference from the first row's tracker or point, `dM`, `dM_lo`, `dM_hi`, `dM_above`.
    pub fn csv_header() -> String {
        let mut out = String::new();
        for (m, _) in METRICS {
            let _ = write!(out, ",{m}_lo,{m}_hi");
        }
        for (m, _) in METRICS {
            let _ = write!(out, ",d{m},d{m}_lo,d{m}_hi,d{m}_above");
        }
        out
    }

    /// The CSV cells of [`Intervals::csv_header`] for tracker (point) `t`; with `None`, as many
    /// empty cells (a sequence's row).
    pub fn csv_cells(&self, t: Option<usize>) -> String {
        let Some(t) = t else {
            return ",".repeat(6 * METRICS.len());
        };
        let s = &self.spreads[t];
        let mut out = String::new();
        for v in &s.value {
            let _ = write!(out, ",{},{}", v.lo, v.hi);
        }
        for (m, d) in s.diff.iter().enumerate() {
            let at = self.points[t][m] - self.points[0][m];
            let _ = write!(out, ",{at},{},{},{}", d.lo, d.hi, s.above[m]);
        }
        out
    }

    /// The intervals as JSON (fractions): how they were drawn, and per tracker and metric the
    /// value, its interval and its difference from the first tracker.
    pub fn json(&self, names: &[String]) -> Json {
        let mut trackers = Map::new();
        for (t, n) in names.iter().enumerate() {
            let mut o = Map::new();
            for (m, (name, _)) in METRICS.iter().enumerate() {
                let (v, d) = (self.spreads[t].value[m], self.spreads[t].diff[m]);
                o.insert(
                    name.to_string(),
                    json!({
                        "value": self.points[t][m],
                        "lo": v.lo,
                        "hi": v.hi,
                        "diff": self.points[t][m] - self.points[0][m],
                        "diff_lo": d.lo,
                        "diff_hi": d.hi,
                        "diff_above": self.spreads[t].above[m],
                    }),
                );
            }
            trackers.insert(n.clone(), Json::Object(o));
        }
        json!({
            "resample": match self.opts.unit {
                Unit::Blocks => "blocks",
                Unit::Sequences => "sequences",
            },
            "resamples": self.opts.resamples,
            "seed": self.opts.seed,
            "level": self.opts.level,
            "block_frames": self.block_frames,
            "blocks": self.blocks,
            "reference": names.first(),
            "trackers": Json::Object(trackers),
        })
    }
}

/// Ends a table line, without the padding of its last cell.
fn end_line(out: &mut String) {
    let keep = out.trim_end_matches(' ').len();
    out.truncate(keep);
    out.push('\n');
}

/// `v [lo, hi]` in percentages with two decimals.
fn cell(v: f64, i: Interval) -> String {
    format!(
        "{:.2} [{:.2}, {:.2}]",
        100.0 * v,
        100.0 * i.lo,
        100.0 * i.hi
    )
}
