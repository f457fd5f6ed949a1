//! `tnt eval`: TrackEval-exact scoring of MOTChallenge tracker results.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use tnt_mot::{Benchmark, EvalOptions, FrameSel, Numbering};

use crate::intervals::{BlockArgs, Intervals};
use crate::report::{self, Format};

/// Arguments of `tnt eval`.
#[derive(Args, Debug)]
#[command(after_help = "\
Examples:
  tnt eval --gt ../shared/data/MOT17/train --tracker out/mytracker --frames second-half
  tnt eval --gt ../shared/data/MOT15/train/PETS09-S2L1 --tracker out/a --tracker out/b --format json
  tnt eval --gt PETS09-S2L1/gt/gt.txt --tracker result.txt     # one sequence, files as py-motmetrics takes them
  tnt eval --gt ../shared/data/MOT17/train --tracker out/a --protocol motmetrics   # py-motmetrics' numbers
  tnt eval --gt ../shared/data/MOT17/train --tracker out/a --trackeval-out results  # TrackEval's files
  tnt eval --gt ../shared/data/MOT17/train --tracker out/a --timeline pics  # pics/a/<SEQ>.svg: identities kept and lost
  tnt eval --gt ../shared/data/MOT17/train --tracker out/a --tracker out/b --timeline pics  # and pics/b-vs-a/<SEQ>.svg
  tnt eval --gt ../shared/data/MOT17/train --tracker out/a --breakdown --det det/det.txt  # where IDF1 is lost
  tnt eval --gt ../shared/data/MOT17/train --tracker out/a --tracker out/b --frames second-half \\
    --bootstrap 2000   # 95% intervals, and b's difference from a

Tracker folders hold <SEQ>.txt (or TrackEval's <SEQ> under data/); a tracker file is one
sequence's result, and is named by its file stem in the tables. With --frames first-half,
second-half or A..B, each tracker file may use the original frame numbers or be renumbered from 1;
--tracker-numbering auto (the default) reads a file as renumbered when all its frames fit the
selection's length and some frame lies before the selection's first frame.")]
pub struct EvalArgs {
    /// Ground truth: a benchmark root (e.g. MOT17/train), one sequence folder, or a sequence's
    /// gt/gt.txt.
    #[arg(long)]
    pub gt: PathBuf,
    /// A tracker result folder with `<SEQ>.txt` per sequence, or one result file when one sequence
    /// is scored; repeat to score several at once. Each is named by its folder (a file by its
    /// stem); two of one name are told apart by their parent folders (`runA/out`, `runB/out`).
    #[arg(long, required = true, num_args = 1..)]
    pub tracker: Vec<PathBuf>,
    /// Benchmark rules: MOT17 (also MOT16), MOT20 or MOT15 [default: from the gt layout].
    #[arg(long, value_parser = parse_benchmark)]
    pub benchmark: Option<Benchmark>,
    /// Only these sequences, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub seqs: Option<Vec<String>>,
    /// Only the sequences a TrackEval seqmap file lists.
    #[arg(long, conflicts_with = "seqs")]
    pub seqmap: Option<PathBuf>,
    /// Frames to score: all, first-half, second-half, or A..B (inclusive).
    #[arg(long, default_value = "all", value_parser = FrameSel::parse)]
    pub frames: FrameSel,
    /// Frame numbering of tracker files when --frames selects part of a sequence.
    #[arg(long, value_enum, default_value_t = NumberingArg::Auto)]
    pub tracker_numbering: NumberingArg,
    /// Whose rules score the results: TrackEval's (the official metrics: HOTA, CLEAR, Identity,
    /// with MOTChallenge preprocessing) or py-motmetrics' `eval_motchallenge` (CLEAR MOT and IDF1
    /// as that tool computes them, for comparison with numbers it gave).
    #[arg(long, value_enum, default_value_t = Protocol::Trackeval)]
    pub protocol: Protocol,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// Also output per-alpha HOTA values (HOTA___5 .. HOTA___95) in JSON and CSV.
    #[arg(long)]
    pub per_alpha: bool,
    /// Also write an SVG picture: HOTA, DetA and AssA against alpha and DetA against AssA, one
    /// colour per tracker (combined over the sequences).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<std::path::PathBuf>,
    /// Also write TrackEval's own result files, `DIR/<TRACKER>/pedestrian_summary.txt` and
    /// pedestrian_detailed.csv, as TrackEval 1.3.0 writes them (for scripts that read them).
    #[arg(long, value_name = "DIR")]
    pub trackeval_out: Option<PathBuf>,
    /// Also draw where identities are kept and lost, as `DIR/<TRACKER>/<SEQ>.svg`: each gt identity
    /// a row over the frames, green where the tracker identity the IDF1 matching gives it covers
    /// it, orange where only another one does, grey where it is missed, black ticks at identity
    /// switches. With several trackers, also `DIR/<TRACKER>-vs-<FIRST>/<SEQ>.svg` for each one
    /// after the first: blue where only it keeps a box's identity, red where only the first does.
    /// `DIR/index.html` lists and shows them all.
    #[arg(long, value_name = "DIR")]
    pub timeline: Option<PathBuf>,
    /// Also say where each tracker's IDF1 is lost: every gt box classed as identity-true,
    /// covered under another tracker identity, or missed (its identity never tracked, before its
    /// track starts, after it ends, or inside its span), and every tracker box as identity-true
    /// or not (its identity matched to no one or to someone else; on a person or on no one),
    /// with what fixing each class would add to IDF1 (table and JSON).
    #[arg(long)]
    pub breakdown: bool,
    /// With --breakdown: the detection file of each sequence (relative to its folder, e.g.
    /// det/det.txt), to count which of the boxes in each class a detection covers.
    #[arg(long, value_name = "PATH", requires = "breakdown")]
    pub det: Option<PathBuf>,
    /// Write the output to this file (atomically) instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also give intervals for HOTA, IDF1 and MOTA, and with several trackers for each one's
    /// difference from the first, from this many resamples of blocks of frames redrawn within
    /// each sequence (a paired block bootstrap).
    #[arg(long, value_name = "RESAMPLES", value_parser = crate::intervals::resamples)]
    pub bootstrap: Option<usize>,
    /// The bootstrap's blocks, coverage and seed.
    #[command(flatten)]
    pub blocks: BlockArgs,
}

/// Which tool's evaluation rules `tnt eval` follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Protocol {
    /// TrackEval 1.3.0 (`MotChallenge2DBox`): HOTA, CLEAR MOT, Identity and Count.
    Trackeval,
    /// py-motmetrics 1.4.0 (`motmetrics.apps.eval_motchallenge`): its MOTChallenge metrics.
    Motmetrics,
}

/// CLI spelling of [`Numbering`].
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum NumberingArg {
    /// Decide per file.
    Auto,
    /// Frames numbered as in the whole sequence.
    Original,
    /// Frames renumbered from 1 at the selection's first frame.
    FromOne,
}

fn parse_benchmark(s: &str) -> Result<Benchmark, String> {
    Benchmark::parse(s).ok_or_else(|| format!("`{s}`: expected MOT15, MOT16, MOT17 or MOT20"))
}

/// The folder to find ground-truth sequences in: `--gt` itself, or for a `gt.txt` file the
/// sequence folder that holds it in `gt/` (whose `seqinfo.ini` gives the length).
fn gt_root(gt: &Path) -> Result<PathBuf> {
    if !gt.is_file() {
        return Ok(gt.to_path_buf());
    }
    let seq = gt
        .parent()
        .filter(|d| d.file_name().is_some_and(|n| n == "gt"))
        .and_then(Path::parent)
        .filter(|s| s.join("seqinfo.ini").is_file());
    seq.map(Path::to_path_buf).with_context(|| {
        format!(
            "{}: a ground-truth file must be gt/gt.txt in a sequence folder (whose seqinfo.ini \
             gives the sequence's length)",
            gt.display()
        )
    })
}

/// Runs `tnt eval`.
pub fn run(a: EvalArgs) -> Result<()> {
    a.blocks.check(a.bootstrap.is_some(), "--bootstrap")?;
    if a.bootstrap.is_some() && a.protocol == Protocol::Motmetrics {
        bail!("--bootstrap belongs to the TrackEval protocol");
    }
    let only = match (&a.seqs, &a.seqmap) {
        (Some(s), _) => Some(s.clone()),
        (None, Some(m)) => Some(tnt_mot::read_seqmap(m)?),
        _ => None,
    };
    let seqs = tnt_mot::discover(&gt_root(&a.gt)?, only.as_deref())
        .context("finding ground-truth sequences")?;
    for t in &a.tracker {
        if t.is_file() && seqs.len() != 1 {
            bail!(
                "{}: a tracker file holds one sequence's result, but {} sequences are scored \
                 (give a folder of <SEQ>.txt, or one sequence as --gt)",
                t.display(),
                seqs.len()
            );
        }
        if !t.is_dir() && !t.is_file() {
            bail!("{}: tracker folder or file not found", t.display());
        }
    }
    for (i, t) in a.tracker.iter().enumerate() {
        let same = |u: &PathBuf| match (std::fs::canonicalize(t), std::fs::canonicalize(u)) {
            (Ok(x), Ok(y)) => x == y,
            _ => t == u,
        };
        if let Some(u) = a.tracker[..i].iter().find(|u| same(u)) {
            bail!(
                "--tracker {} and --tracker {} are one tracker; give each result once",
                u.display(),
                t.display()
            );
        }
    }
    tracing::info!(
        sequences = seqs.len(),
        trackers = a.tracker.len(),
        "evaluating"
    );
    if a.breakdown && (a.protocol == Protocol::Motmetrics || matches!(a.format, Format::Csv)) {
        bail!("--breakdown is given by the TrackEval protocol, as a table or JSON (not CSV)");
    }
    let mut gts = tnt_mot::eval::load_all_gt(&seqs)?;
    let opts = EvalOptions {
        benchmark: a.benchmark,
        frames: a.frames,
        numbering: match a.tracker_numbering {
            NumberingArg::Auto => Numbering::Auto,
            NumberingArg::Original => Numbering::Original,
            NumberingArg::FromOne => Numbering::FromOne,
        },
        block_frames: a.bootstrap.and(a.blocks.scored_blocks()),
        timeline: a.timeline.is_some(),
        breakdown: a.breakdown,
    };
    if let Some(det) = &a.det {
        tnt_mot::eval::load_all_detections(&mut gts, det, &opts)
            .with_context(|| format!("--det {}", det.display()))?;
    }
    // Files that cannot be written stop the run before the scoring, naming them.
    for p in [&a.plot, &a.out].into_iter().flatten() {
        crate::outputs::check_writable(p)?;
    }
    let jobs = (gts.len() * a.tracker.len()) as u64;
    let bar = if jobs >= 8 {
        report::progress(jobs, "{bar:30} {pos}/{len} sequences scored")
    } else {
        indicatif::ProgressBar::hidden()
    };
    if a.protocol == Protocol::Motmetrics {
        if a.per_alpha
            || a.plot.is_some()
            || a.trackeval_out.is_some()
            || a.timeline.is_some()
            || a.benchmark.is_some()
        {
            bail!(
                "--per-alpha, --plot, --trackeval-out, --timeline and --benchmark belong to the \
                 TrackEval protocol; py-motmetrics has no HOTA and no benchmark preprocessing"
            );
        }
        let results = tnt_mot::eval::evaluate_motmetrics(&gts, &a.tracker, &opts, &|| bar.inc(1))?;
        bar.finish_and_clear();
        let text = match a.format {
            Format::Table => report::mm_table(&results),
            Format::Json => report::mm_json(&results),
            Format::Csv => report::mm_csv(&results),
        };
        return emit(a.out.as_deref(), &text);
    }
    let mut results = tnt_mot::evaluate(&gts, &a.tracker, &opts, &|| bar.inc(1))?;
    bar.finish_and_clear();
    for r in &results {
        for s in &r.sequences {
            if s.numbering == Numbering::FromOne {
                tracing::info!(tracker = %r.tracker, seq = %s.name, "tracker file read as renumbered from 1");
            }
        }
    }
    let intervals = match a.bootstrap {
        Some(n) => {
            // The blocks are moved out: no report reads them.
            let blocks: Vec<Vec<Vec<tnt_mot::Metrics>>> = results
                .iter_mut()
                .map(|r| {
                    r.sequences
                        .iter_mut()
                        .map(|s| a.blocks.units(&s.metrics, std::mem::take(&mut s.blocks)))
                        .collect()
                })
                .collect();
            let combined: Vec<&tnt_mot::Metrics> = results.iter().map(|r| &r.combined).collect();
            Some(Intervals::draw(&blocks, &combined, n, &a.blocks)?)
        }
        None => None,
    };
    let names: Vec<String> = results.iter().map(|r| r.tracker.clone()).collect();
    let text = match a.format {
        Format::Table => {
            let mut t = report::to_table(&results);
            if let Some(i) = &intervals {
                t.push('\n');
                t.push_str(&i.table("tracker", &names));
            }
            if a.breakdown {
                t.push_str(&crate::breakdown_report::table(&results));
            }
            t
        }
        Format::Json => report::to_json(
            &results,
            a.per_alpha,
            intervals.as_ref().map(|i| i.json(&names)),
        ),
        Format::Csv => report::to_csv(&results, a.per_alpha, intervals.as_ref()),
    };
    if let Some(p) = &a.plot {
        let caption = format!(
            "{} sequence{} of {}, frames: {}",
            seqs.len(),
            if seqs.len() == 1 { "" } else { "s" },
            a.gt.display(),
            a.frames
        );
        tnt_mot::records::write_atomic(p, crate::plot::to_svg(&results, &caption).as_bytes())?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(dir) = &a.timeline {
        write_timelines(dir, &a.frames, &gts, &results)?;
    }
    if let Some(dir) = &a.trackeval_out {
        for p in crate::trackeval_files::write_all(dir, &results)? {
            eprintln!("wrote {}", p.display());
        }
    }
    emit(a.out.as_deref(), &text)
}

/// The `--timeline` folder of `tracker`'s pictures against `base`'s.
fn comparison_dir(tracker: &str, base: &str) -> String {
    format!("{tracker}-vs-{base}")
}

/// Writes `--timeline`'s pictures into `dir`: one per tracker and sequence, one per sequence for
/// each tracker after the first against the first, and `index.html` listing them.
fn write_timelines(
    dir: &Path,
    frames: &FrameSel,
    gts: &[tnt_mot::GtSeq],
    results: &[tnt_mot::TrackerResult],
) -> Result<()> {
    use crate::timeline_plot::IndexCell;
    use crate::trackeval_files::folder_name;
    crate::trackeval_files::distinct_names(results, "the timelines")?;
    let Some((base, rest)) = results.split_first() else {
        return Ok(());
    };
    for r in rest {
        let sub = comparison_dir(&r.tracker, &base.tracker);
        if results
            .iter()
            .any(|t| folder_name(&t.tracker) == folder_name(&sub))
        {
            bail!(
                "--timeline: a tracker is named {sub}, the folder of {} against {}; rename it",
                r.tracker,
                base.tracker
            );
        }
    }
    // Each sequence's first scored frame, in its own numbering (the pictures' axes).
    let firsts = gts
        .iter()
        .map(|gt| Ok(frames.resolve(gt.seq.info.seq_length)?.0))
        .collect::<Result<Vec<u32>>>()?;
    let mut rows: Vec<(String, Vec<IndexCell>)> = base
        .sequences
        .iter()
        .map(|s| (s.name.clone(), Vec::new()))
        .collect();
    let mut columns = Vec::new();
    let write = |sub: &str, seq: &str, svg: String| -> Result<String> {
        let sub = folder_name(sub);
        let href = format!("{sub}/{seq}.svg");
        let p = dir.join(sub).join(format!("{seq}.svg"));
        tnt_mot::records::write_atomic(&p, svg.as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
        Ok(href)
    };
    for r in results {
        columns.push(r.tracker.clone());
        for ((&first, s), row) in firsts.iter().zip(&r.sequences).zip(&mut rows) {
            let tl = s
                .timeline
                .as_ref()
                .context("built with EvalOptions::timeline")?;
            let title = format!("{}, {} ({frames})", s.name, r.tracker);
            let id = &s.metrics.identity;
            let svg = crate::timeline_plot::to_svg(tl, &title, first, id.idf1);
            row.1.push(IndexCell {
                href: write(&r.tracker, &s.name, svg)?,
                text: format!("IDF1 {:.2}, IDSW {}", 100.0 * id.idf1, s.metrics.clear.idsw),
            });
        }
        eprintln!(
            "wrote {} identity timelines to {}",
            gts.len(),
            dir.join(folder_name(&r.tracker)).display()
        );
    }
    // Each tracker after the first against the first, box by box.
    for r in rest {
        let sub = comparison_dir(&r.tracker, &base.tracker);
        columns.push(format!("{} against {}", r.tracker, base.tracker));
        for (((&first, sa), sb), row) in firsts
            .iter()
            .zip(&base.sequences)
            .zip(&r.sequences)
            .zip(&mut rows)
        {
            let (Some(ta), Some(tb)) = (&sa.timeline, &sb.timeline) else {
                bail!("{}: no timeline built", sa.name);
            };
            let c = ta
                .compare(tb)
                .with_context(|| format!("{}: the two trackers' gt boxes differ", sa.name))?;
            let title = format!(
                "{}, {} against {} ({frames})",
                sa.name, r.tracker, base.tracker
            );
            let svg = crate::timeline_plot::comparison_svg(
                &c,
                &title,
                first,
                (sa.metrics.identity.idf1, sb.metrics.identity.idf1),
                (&base.tracker, &r.tracker),
            );
            use tnt_mot::metrics::timeline::Change;
            row.1.push(IndexCell {
                href: write(&sub, &sa.name, svg)?,
                text: format!(
                    "boxes kept +{} / -{}",
                    c.count(Change::Gained),
                    c.count(Change::Lost)
                ),
            });
        }
        eprintln!(
            "wrote {} comparisons of {} against {} to {}",
            gts.len(),
            r.tracker,
            base.tracker,
            dir.join(&sub).display()
        );
    }
    let caption = format!(
        "{} sequence{}, frames: {frames}; IDF1 and IDSW per tracker, and the boxes whose identity each tracker after the first keeps (+) and loses (-) against the first",
        rows.len(),
        if rows.len() == 1 { "" } else { "s" }
    );
    let p = dir.join("index.html");
    let html = crate::timeline_plot::index_html(&caption, &columns, &rows);
    tnt_mot::records::write_atomic(&p, html.as_bytes())
        .with_context(|| format!("writing {}", p.display()))?;
    eprintln!("wrote {}", p.display());
    Ok(())
}

/// Writes the report to `out` (atomically), or prints it.
fn emit(out: Option<&Path>, text: &str) -> Result<()> {
    match out {
        Some(p) => tnt_mot::records::write_atomic(p, text.as_bytes())?,
        None => print!("{text}"),
    }
    Ok(())
}
