//! Scoring trackers against ground truth: loading, frame selection, preprocessing and every metric,
//! parallel over sequences and trackers.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::benchmark::{FrameSel, SeqDir};
use crate::error::{MotError, Result};
use crate::metrics::breakdown::Breakdown;
use crate::metrics::timeline::Timeline;
use crate::metrics::{preprocess, Benchmark, Metrics, SeqData};
use crate::motmetrics::MmCounts;
use crate::records::{load_detections, load_gt, load_tracks, GtLayout, GtRecord, TrackRecord};

/// How frame numbers in a tracker file relate to the selected frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Numbering {
    /// Decide per file: renumbered when every frame fits the selection's length and some frame lies
    /// before the selection's first frame; otherwise original.
    #[default]
    Auto,
    /// Frames numbered as in the full sequence.
    Original,
    /// Frames renumbered so that the selection's first frame is 1.
    FromOne,
}

/// Options for an evaluation.
#[derive(Debug, Clone, Copy, Default)]
pub struct EvalOptions {
    /// Preprocessing rules; `None` picks MOT15 for MOT15-layout ground truth, else MOT17.
    pub benchmark: Option<Benchmark>,
    /// Frames to score.
    pub frames: FrameSel,
    /// Tracker frame numbering.
    pub numbering: Numbering,
    /// Also score the selection cut into consecutive blocks of this many frames, each on its own
    /// ([`block_ranges`]; [`SeqResult::blocks`], for the [`crate::bootstrap`] intervals).
    pub block_frames: Option<u32>,
    /// Also build each sequence's identity timeline ([`SeqResult::timeline`]).
    pub timeline: bool,
    /// Also class every box by where the IDF1 loses it ([`SeqResult::breakdown`]).
    pub breakdown: bool,
}

/// Ground truth of one sequence, loaded once and shared by every tracker scored on it.
#[derive(Debug, Clone)]
pub struct GtSeq {
    /// The sequence.
    pub seq: SeqDir,
    /// Its boxes, sorted by frame in file order.
    pub records: Vec<GtRecord>,
    /// The layout the file used.
    pub layout: GtLayout,
    /// Which gt boxes the sequence's detections cover, if loaded ([`GtSeq::load_detections`]):
    /// the breakdown then says which missed boxes a detection covers.
    pub covered: Option<Covered>,
}

/// Which gt boxes of a frame selection a detection covers (CLEAR's one-to-one matching of the
/// detections, IoU >= 0.5): computed once per sequence, for every tracker scored on it.
#[derive(Debug, Clone)]
pub struct Covered {
    /// The selected frames `(first, last)`, in the sequence's numbering.
    pub frames: (u32, u32),
    /// Per preprocessed gt box of those frames (timestep order, then file order).
    pub boxes: Vec<bool>,
}

impl GtSeq {
    /// Loads `gt/gt.txt` of a sequence.
    pub fn load(seq: &SeqDir) -> Result<GtSeq> {
        let (records, layout) = load_gt(&seq.gt_path(), None, Some(seq.info.seq_length))?;
        Ok(GtSeq {
            seq: seq.clone(),
            records,
            layout,
            covered: None,
        })
    }

    /// Loads the detection file `det` (relative to the sequence folder, e.g. `det/det.txt`) and
    /// finds which gt boxes of `opts.frames` (preprocessed by `opts.benchmark`'s rules) a
    /// detection covers; the detections themselves are not kept.
    pub fn load_detections(&mut self, det: &Path, opts: &EvalOptions) -> Result<()> {
        let len = self.seq.info.seq_length;
        let dets = load_detections(&self.seq.dir.join(det), Some(len))?;
        let (first, last) = opts.frames.resolve(len)?;
        // Each detection is a tracker box of its own identity, renumbered like the gt.
        let recs: Vec<TrackRecord> = dets
            .iter()
            .filter(|d| (first..=last).contains(&d.frame))
            .enumerate()
            .map(|(k, d)| TrackRecord {
                frame: d.frame - (first - 1),
                id: k as i64 + 1,
                bbox: d.bbox,
                score: d.score,
            })
            .collect();
        let g = crate::records::gt_window(&self.records, first, last);
        let dd = prepare(self, &g, &recs, last - first + 1, opts)?;
        self.covered = Some(Covered {
            frames: (first, last),
            boxes: Breakdown::covered(&dd),
        });
        Ok(())
    }

    /// The detection coverage of the gt boxes of `data` (frames `first..=last`), if loaded; an
    /// error if it was found for other frames or other gt boxes.
    fn covered_for(&self, data: &SeqData, frames: (u32, u32)) -> Result<Option<&[bool]>> {
        let Some(c) = &self.covered else {
            return Ok(None);
        };
        if c.frames != frames || c.boxes.len() != data.num_gt_dets {
            return Err(MotError::Invalid(format!(
                "{}: the detections were matched to other gt boxes (frames {}..={}) than those scored",
                self.seq.gt_path().display(),
                c.frames.0,
                c.frames.1
            )));
        }
        Ok(Some(&c.boxes))
    }

    /// The benchmark rules that apply, given an explicit choice or none.
    pub fn benchmark(&self, explicit: Option<Benchmark>) -> Benchmark {
        explicit.unwrap_or(match self.layout {
            GtLayout::Mot15 => Benchmark::Mot15,
            GtLayout::Mot17 => Benchmark::Mot17,
        })
    }
}

/// The result for one sequence.
#[derive(Debug, Clone)]
pub struct SeqResult {
    /// Sequence name.
    pub name: String,
    /// Its metrics.
    pub metrics: Metrics,
    /// The numbering that was used for the tracker file.
    pub numbering: Numbering,
    /// With [`EvalOptions::block_frames`], the metrics of each block, in frame order (else empty).
    pub blocks: Vec<Metrics>,
    /// With [`EvalOptions::timeline`], where identities are kept and lost (else `None`).
    pub timeline: Option<Timeline>,
    /// With [`EvalOptions::breakdown`], every box's class (else `None`).
    pub breakdown: Option<Breakdown>,
}

/// The result of one tracker over a set of sequences.
#[derive(Debug, Clone)]
pub struct TrackerResult {
    /// Tracker name ([`tracker_labels`]: its folder's name, with parents where two share it).
    pub tracker: String,
    /// Per sequence, in the order given.
    pub sequences: Vec<SeqResult>,
    /// All sequences combined as TrackEval combines them.
    pub combined: Metrics,
}

/// Picks the numbering for a tracker file whose frames (original-range validated) are `frames`.
fn decide_numbering(mode: Numbering, first: u32, last: u32, tracks: &[TrackRecord]) -> Numbering {
    match mode {
        Numbering::Auto => {
            if first == 1 || tracks.is_empty() {
                return Numbering::Original;
            }
            let n = last - first + 1;
            let (lo, hi) = tracks.iter().fold((u32::MAX, 0), |(lo, hi), r| {
                (lo.min(r.frame), hi.max(r.frame))
            });
            if hi <= n && lo < first {
                Numbering::FromOne
            } else {
                Numbering::Original
            }
        }
        m => m,
    }
}

/// Preprocesses `gt`'s selected records `g` and the tracker's `trk` over `n` frames; an invalid
/// record is named with the gt file.
fn prepare(
    gt: &GtSeq,
    g: &[GtRecord],
    trk: &[TrackRecord],
    n: u32,
    opts: &EvalOptions,
) -> Result<SeqData> {
    preprocess(g, trk, n as usize, gt.benchmark(opts.benchmark)).map_err(|e| match e {
        MotError::Invalid(m) => MotError::Invalid(format!("{}: {m}", gt.seq.gt_path().display())),
        e => e,
    })
}

/// Scores one tracker file on one sequence.
pub fn eval_sequence(gt: &GtSeq, tracker_file: &Path, opts: &EvalOptions) -> Result<SeqResult> {
    let (tracks, first, last) = load_selected(gt, tracker_file, opts)?;
    eval_records(gt, &tracks, tracker_file, opts, first, last)
}

/// A tracker file's records, and the frames `first..=last` that `opts` selects of `gt`'s sequence.
fn load_selected(
    gt: &GtSeq,
    tracker_file: &Path,
    opts: &EvalOptions,
) -> Result<(Vec<TrackRecord>, u32, u32)> {
    let len = gt.seq.info.seq_length;
    let (first, last) = opts.frames.resolve(len)?;
    Ok((load_tracks(tracker_file, Some(len))?, first, last))
}

/// Scores in-memory tracker records on one sequence (frames as in `tracker_file`'s numbering).
pub fn eval_records(
    gt: &GtSeq,
    tracks: &[TrackRecord],
    tracker_file: &Path,
    opts: &EvalOptions,
    first: u32,
    last: u32,
) -> Result<SeqResult> {
    let (g, trk, numbering) = select(gt, tracks, tracker_file, opts, first, last)?;
    let n = last - first + 1;
    let score = |g: &[GtRecord], trk: &[TrackRecord], n: u32| -> Result<Metrics> {
        Ok(Metrics::eval(&prepare(gt, g, trk, n, opts)?))
    };
    let data = prepare(gt, &g, &trk, n, opts)?;
    let metrics = Metrics::eval(&data);
    let timeline = opts.timeline.then(|| Timeline::eval(&data));
    let breakdown = match opts.breakdown {
        true => {
            let covered = gt.covered_for(&data, (first, last))?;
            Some(Breakdown::eval(&data, covered))
        }
        false => None,
    };
    drop(data);
    let blocks = match opts.block_frames {
        Some(k) => {
            // Every record goes to its block in one pass, renumbered from the block's first frame.
            let ranges = block_ranges(n, k);
            let at = |frame: u32| (((frame - 1) / k.max(1)) as usize).min(ranges.len() - 1);
            let mut gb: Vec<Vec<GtRecord>> = vec![Vec::new(); ranges.len()];
            for r in &g {
                let b = at(r.frame);
                let frame = r.frame - (ranges[b].0 - 1);
                gb[b].push(GtRecord { frame, ..*r });
            }
            let mut tb: Vec<Vec<TrackRecord>> = vec![Vec::new(); ranges.len()];
            for r in &trk {
                let b = at(r.frame);
                let frame = r.frame - (ranges[b].0 - 1);
                tb[b].push(TrackRecord { frame, ..*r });
            }
            ranges
                .iter()
                .zip(gb.iter().zip(&tb))
                .map(|(&(b0, b1), (g, t))| score(g, t, b1 - b0 + 1))
                .collect::<Result<Vec<_>>>()?
        }
        None => Vec::new(),
    };
    Ok(SeqResult {
        name: gt.seq.name().to_string(),
        metrics,
        numbering,
        blocks,
        timeline,
        breakdown,
    })
}

/// Frames `1..=n` cut into consecutive blocks `(first, last)` of `k` frames (`k` >= 1); a last
/// block shorter than half of `k` joins the one before it, so no block is a sliver.
pub fn block_ranges(n: u32, k: u32) -> Vec<(u32, u32)> {
    let k = k.max(1);
    let mut out: Vec<(u32, u32)> = Vec::new();
    let mut b0 = 1;
    while b0 <= n {
        let b1 = (b0 + k - 1).min(n);
        match out.last_mut() {
            Some(prev) if (b1 - b0 + 1) * 2 < k => prev.1 = b1,
            _ => out.push((b0, b1)),
        }
        b0 = b1 + 1;
    }
    out
}

/// The ground truth and tracker records of frames `first..=last`, both renumbered from 1, and the
/// numbering the tracker file was read with (`opts.numbering`, decided per file when `Auto`).
fn select(
    gt: &GtSeq,
    tracks: &[TrackRecord],
    tracker_file: &Path,
    opts: &EvalOptions,
    first: u32,
    last: u32,
) -> Result<(Vec<GtRecord>, Vec<TrackRecord>, Numbering)> {
    let n = last - first + 1;
    let numbering = decide_numbering(opts.numbering, first, last, tracks);
    let shift = match numbering {
        Numbering::FromOne => {
            if let Some(r) = tracks.iter().find(|r| r.frame > n) {
                return Err(MotError::Invalid(format!(
                    "{}: frame {} is beyond the {n} selected frames, but the file is read as renumbered from 1 \
                     (use --tracker-numbering original)",
                    tracker_file.display(),
                    r.frame
                )));
            }
            0
        }
        _ => first - 1,
    };
    let trk: Vec<TrackRecord> = tracks
        .iter()
        .filter(|r| r.frame > shift && r.frame <= shift + n)
        .map(|r| TrackRecord {
            frame: r.frame - shift,
            ..*r
        })
        .collect();
    let g = crate::records::gt_window(&gt.records, first, last);
    Ok((g, trk, numbering))
}

/// Where a tracker keeps its result for a sequence: `<dir>/<SEQ>.txt`, TrackEval's `<dir>/data/<SEQ>.txt`,
/// or either gzipped (`.txt.gz`); `dir` itself when it is a file (a result for one sequence).
pub fn tracker_file(dir: &Path, seq: &str) -> Result<PathBuf> {
    if dir.is_file() {
        return Ok(dir.to_path_buf());
    }
    let direct = dir.join(format!("{seq}.txt"));
    for name in [format!("{seq}.txt"), format!("{seq}.txt.gz")] {
        for p in [dir.join(&name), dir.join("data").join(&name)] {
            if p.is_file() {
                return Ok(p);
            }
        }
    }
    Err(MotError::Layout {
        path: direct,
        msg: format!("no result for sequence {seq} (expected this file)"),
    })
}

/// Runs `score(gt, tracker file)` for every (tracker, sequence) pair in parallel, calling
/// `progress` after each; returns, per tracker in order, its results per sequence in order.
fn score_pairs<T: Send>(
    gts: &[GtSeq],
    trackers: &[PathBuf],
    progress: &(dyn Fn() + Sync),
    score: impl Fn(&GtSeq, &Path) -> Result<T> + Sync,
) -> Result<Vec<Vec<T>>> {
    let jobs: Vec<(usize, usize)> = (0..trackers.len())
        .flat_map(|t| (0..gts.len()).map(move |s| (t, s)))
        .collect();
    let results: Vec<Result<T>> = jobs
        .par_iter()
        .map(|&(t, s)| {
            let file = tracker_file(&trackers[t], gts[s].seq.name())?;
            let r = score(&gts[s], &file);
            progress();
            r
        })
        .collect();
    let mut it = results.into_iter();
    trackers
        .iter()
        .map(|_| {
            (0..gts.len())
                .map(|_| it.next().expect("one result per job"))
                .collect()
        })
        .collect()
}

/// Scores several trackers (result folders, or result files when there is one sequence) on several
/// sequences, in parallel over every (tracker, sequence) pair. `progress` is called once per
/// finished pair.
pub fn evaluate(
    gts: &[GtSeq],
    trackers: &[PathBuf],
    opts: &EvalOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<TrackerResult>> {
    let per_tracker = score_pairs(gts, trackers, progress, |gt, file| {
        eval_sequence(gt, file, opts)
    })?;
    Ok(tracker_labels(trackers)
        .into_iter()
        .zip(per_tracker)
        .map(|(tracker, sequences)| {
            let all: Vec<Metrics> = sequences.iter().map(|s| s.metrics.clone()).collect();
            TrackerResult {
                tracker,
                combined: Metrics::combine(&all),
                sequences,
            }
        })
        .collect())
}

/// One tracker's py-motmetrics counts per sequence (in the order given) and overall.
#[derive(Debug, Clone)]
pub struct MmTrackerResult {
    /// Tracker name ([`tracker_labels`]: its folder's name, with parents where two share it).
    pub tracker: String,
    /// (sequence name, its counts).
    pub sequences: Vec<(String, MmCounts)>,
    /// All sequences summed, as `compute_many(..., generate_overall=True)` sums them.
    pub combined: MmCounts,
}

/// Scores trackers as py-motmetrics' `eval_motchallenge` does ([`crate::motmetrics`]) instead of
/// TrackEval, over the same files, frame selection and numbering rules as [`evaluate`].
pub fn evaluate_motmetrics(
    gts: &[GtSeq],
    trackers: &[PathBuf],
    opts: &EvalOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<MmTrackerResult>> {
    let per_tracker = score_pairs(gts, trackers, progress, |gt, file| {
        let (tracks, first, last) = load_selected(gt, file, opts)?;
        let (g, trk, _) = select(gt, &tracks, file, opts, first, last)?;
        Ok((
            gt.seq.name().to_string(),
            crate::motmetrics::eval_sequence(&g, &trk),
        ))
    })?;
    Ok(tracker_labels(trackers)
        .into_iter()
        .zip(per_tracker)
        .map(|(tracker, sequences)| MmTrackerResult {
            tracker,
            combined: MmCounts::combine(sequences.iter().map(|(_, c)| c)),
            sequences,
        })
        .collect())
}

/// The trackers' names in reports, one per path and in its order: each folder's name (a result
/// file's stem), lengthened by its parent folders (`runA/out`, `runB/out`) until no two trackers
/// share one. A path given twice keeps one name and gets ` (2)`, ` (3)`, ... after it.
pub fn tracker_labels(trackers: &[PathBuf]) -> Vec<String> {
    // Each path's components, the last one a file's stem.
    let parts: Vec<Vec<String>> = trackers
        .iter()
        .map(|t| {
            // The path as given, made absolute without following links (a link keeps its own
            // name), `..` taken away lexically.
            let full = std::path::absolute(t).unwrap_or_else(|_| t.clone());
            let mut names: Vec<String> = Vec::new();
            for c in full.components() {
                match c {
                    std::path::Component::Normal(n) => names.push(n.to_string_lossy().into_owned()),
                    std::path::Component::ParentDir => {
                        names.pop();
                    }
                    _ => {}
                }
            }
            if let (Some(last), false) = (names.last_mut(), t.is_dir()) {
                if let Some(stem) = Path::new(last.as_str()).file_stem() {
                    *last = stem.to_string_lossy().into_owned();
                }
            }
            if names.is_empty() {
                names.push(t.display().to_string());
            }
            names
        })
        .collect();
    // The last `k` components of path `i`.
    let label = |i: usize, k: usize| parts[i][parts[i].len() - k..].join("/");
    let mut depth = vec![1usize; trackers.len()];
    loop {
        let labels: Vec<String> = (0..trackers.len()).map(|i| label(i, depth[i])).collect();
        let mut grew = false;
        for i in 0..trackers.len() {
            let shared =
                (0..trackers.len()).any(|j| labels[j] == labels[i] && parts[j] != parts[i]);
            if shared && depth[i] < parts[i].len() {
                depth[i] += 1;
                grew = true;
            }
        }
        if !grew {
            let mut seen: HashMap<String, usize> = HashMap::new();
            return labels
                .into_iter()
                .map(|l| {
                    let n = seen.entry(l.clone()).or_insert(0);
                    *n += 1;
                    if *n == 1 {
                        l
                    } else {
                        format!("{l} ({n})")
                    }
                })
                .collect();
        }
    }
}

/// Loads the ground truth of several sequences in parallel.
pub fn load_all_gt(seqs: &[SeqDir]) -> Result<Vec<GtSeq>> {
    seqs.par_iter().map(GtSeq::load).collect()
}

/// Loads every sequence's detection file `det` (relative to its folder) and finds which gt boxes
/// of `opts.frames` it covers, in parallel ([`GtSeq::load_detections`]); an error names the
/// sequence.
pub fn load_all_detections(gts: &mut [GtSeq], det: &Path, opts: &EvalOptions) -> Result<()> {
    gts.par_iter_mut().try_for_each(|g| {
        g.load_detections(det, opts)
            .map_err(|e| MotError::Invalid(format!("the detections of {}: {e}", g.seq.name())))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_grow_by_parent_folders_until_they_differ() {
        let l = |ps: &[&str]| tracker_labels(&ps.iter().map(PathBuf::from).collect::<Vec<_>>());
        // Files (these need not exist) are named by their stems.
        assert_eq!(l(&["a/res.txt", "b/res.txt"]), ["a/res", "b/res"]);
        assert_eq!(l(&["a/res.txt", "b/../b/./res.txt"]), ["a/res", "b/res"]);
        assert_eq!(
            l(&["r/a/res.txt", "s/a/res.txt", "t.txt"]),
            ["r/a/res", "s/a/res", "t"]
        );
        assert_eq!(
            l(&["x/out.txt", "y/out.txt", "y/z.txt"]),
            ["x/out", "y/out", "z"]
        );
        // A path given twice keeps its name, numbered; one alone is its stem.
        assert_eq!(l(&["a/res.txt", "a/res.txt"]), ["res", "res (2)"]);
        assert_eq!(l(&["res.txt"]), ["res"]);
        assert_eq!(l(&["a/res.txt", "b/../a/res.txt"]), ["res", "res (2)"]);
    }

    #[cfg(unix)]
    #[test]
    fn a_link_keeps_its_own_name() {
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path().join("run42/out");
        std::fs::create_dir_all(&run).unwrap();
        std::os::unix::fs::symlink(&run, dir.path().join("latest")).unwrap();
        let l = tracker_labels(&[dir.path().join("latest"), dir.path().join("other/out")]);
        assert_eq!(l, ["latest", "out"]);
    }
}
