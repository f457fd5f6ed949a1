//! Block scoring and the paired block bootstrap on real data (the MOT17 second halves and the
//! SORT fixture): blocks cover the selection frame for frame, one block is the whole selection,
//! a tracker differs from itself by exactly zero, a copy with a third of its identities removed
//! is found worse, and the draws repeat for a seed.

mod common;

use common::{fixtures, shared_data};
use tnt_mot::bootstrap::{paired, BootstrapOptions, MetricFn, Spread, Unit};
use tnt_mot::eval::{block_ranges, eval_records, tracker_file, GtSeq};
use tnt_mot::metrics::mean;
use tnt_mot::records::load_tracks;
use tnt_mot::{discover, EvalOptions, FrameSel, Metrics, Numbering, TrackRecord};

const SEQS: [&str; 3] = ["MOT17-02-FRCNN", "MOT17-05-FRCNN", "MOT17-09-FRCNN"];

/// Per sequence: ground truth, the SORT fixture's records and the second half's frames.
fn load() -> Vec<(GtSeq, Vec<TrackRecord>, u32, u32)> {
    let only: Vec<String> = SEQS.iter().map(|s| s.to_string()).collect();
    let seqs = discover(&shared_data().join("MOT17/train"), Some(&only)).unwrap();
    assert_eq!(seqs.len(), SEQS.len());
    seqs.iter()
        .map(|s| {
            let gt = GtSeq::load(s).unwrap();
            let len = s.info.seq_length;
            let file = tracker_file(&fixtures().join("trackers/sort"), s.name()).unwrap();
            let tracks = load_tracks(&file, Some(len)).unwrap();
            let (first, last) = FrameSel::SecondHalf.resolve(len).unwrap();
            (gt, tracks, first, last)
        })
        .collect()
}

fn opts(block_frames: Option<u32>) -> EvalOptions {
    EvalOptions {
        frames: FrameSel::SecondHalf,
        numbering: Numbering::Original,
        block_frames,
        timeline: false,
        ..Default::default()
    }
}

/// `blocks[s]` of `tracks` on every loaded sequence, and the metrics of the whole selections
/// combined.
fn blocks_of(
    data: &[(GtSeq, Vec<TrackRecord>, u32, u32)],
    keep: impl Fn(&TrackRecord) -> bool,
) -> (Vec<Vec<Metrics>>, Metrics) {
    let (blocks, whole) = scored(data, keep);
    (blocks, Metrics::combine(&whole))
}

/// Per sequence: the blocks of `tracks` (those `keep` keeps), and the whole selection's metrics.
fn scored(
    data: &[(GtSeq, Vec<TrackRecord>, u32, u32)],
    keep: impl Fn(&TrackRecord) -> bool,
) -> (Vec<Vec<Metrics>>, Vec<Metrics>) {
    let mut blocks = Vec::new();
    let mut whole = Vec::new();
    for (gt, tracks, first, last) in data {
        let t: Vec<TrackRecord> = tracks.iter().copied().filter(|r| keep(r)).collect();
        let r = eval_records(gt, &t, "sort.txt".as_ref(), &opts(Some(100)), *first, *last).unwrap();
        blocks.push(r.blocks);
        whole.push(r.metrics);
    }
    (blocks, whole)
}

fn hota(m: &Metrics) -> f64 {
    mean(&m.hota.hota)
}

fn idf1(m: &Metrics) -> f64 {
    m.identity.idf1
}

const FNS: [MetricFn; 2] = [hota, idf1];

fn draw(
    blocks: &[Vec<Vec<Metrics>>],
    whole: &[&Metrics],
    resamples: usize,
    seed: u64,
) -> Vec<Spread> {
    draw_units(blocks, whole, resamples, seed, Unit::Blocks)
}

fn draw_units(
    blocks: &[Vec<Vec<Metrics>>],
    whole: &[&Metrics],
    resamples: usize,
    seed: u64,
    unit: Unit,
) -> Vec<Spread> {
    let point: Vec<Vec<f64>> = whole
        .iter()
        .map(|m| FNS.iter().map(|f| f(m)).collect())
        .collect();
    let o = BootstrapOptions {
        unit,
        resamples,
        seed,
        level: 0.95,
    };
    paired(blocks, &point, &FNS, &o).unwrap()
}

#[test]
fn blocks_cover_the_selection_and_one_block_is_the_whole() {
    assert_eq!(block_ranges(250, 100), [(1, 100), (101, 200), (201, 250)]);
    assert_eq!(block_ranges(240, 100), [(1, 100), (101, 240)]);
    assert_eq!(block_ranges(50, 100), [(1, 50)]);
    assert_eq!(block_ranges(3, 1), [(1, 1), (2, 2), (3, 3)]);
    for (gt, tracks, first, last) in load() {
        let n = last - first + 1;
        let name = gt.seq.name().to_string();
        let one =
            eval_records(&gt, &tracks, "t.txt".as_ref(), &opts(Some(n)), first, last).unwrap();
        assert_eq!(one.blocks, vec![one.metrics.clone()], "{name}");
        let plain = eval_records(&gt, &tracks, "t.txt".as_ref(), &opts(None), first, last).unwrap();
        assert!(plain.blocks.is_empty());
        assert_eq!(plain.metrics, one.metrics);
        let cut =
            eval_records(&gt, &tracks, "t.txt".as_ref(), &opts(Some(50)), first, last).unwrap();
        assert_eq!(cut.blocks.len(), block_ranges(n, 50).len(), "{name}");
        // Boxes are counted frame by frame, so the blocks hold every box of the selection once.
        let sum = |f: fn(&Metrics) -> i64| cut.blocks.iter().map(f).sum::<i64>();
        assert_eq!(
            sum(|m| m.count.gt_dets),
            one.metrics.count.gt_dets,
            "{name}"
        );
        assert_eq!(sum(|m| m.count.dets), one.metrics.count.dets, "{name}");
        assert_eq!(sum(|m| m.clear.frames), n as i64, "{name}");
    }
}

#[test]
fn the_bootstrap_is_paired_finds_a_worse_copy_and_repeats_for_a_seed() {
    let data = load();
    let (full, whole) = blocks_of(&data, |_| true);
    let (thin, thin_whole) = blocks_of(&data, |r| r.id % 3 != 0);
    assert!(
        full.iter().all(|s| s.len() >= 2),
        "every sequence gives blocks"
    );
    let blocks = vec![full.clone(), full, thin];
    let whole = [&whole, &whole, &thin_whole];
    let s = draw(&blocks, &whole, 400, 7);
    for (m, f) in FNS.iter().enumerate() {
        let v = s[0].value[m];
        let p = f(whole[0]);
        assert!(
            v.lo < p && p < v.hi && v.hi - v.lo > 0.005,
            "{v:?} around {p}"
        );
        // The same tracker twice: every resample draws both alike.
        assert_eq!(
            (s[1].diff[m].lo, s[1].diff[m].hi, s[1].above[m]),
            (0.0, 0.0, 0.0)
        );
        assert_eq!(s[1].value[m], v);
        // A third of the identities removed: worse in (nearly) every resample.
        let d = s[2].diff[m];
        assert!(d.hi < 0.0 && d.contains(f(whole[2]) - p), "{d:?}");
        assert!(s[2].above[m] < 0.01);
    }
    assert_eq!(
        draw(&blocks, &whole, 400, 7),
        s,
        "same seed, same intervals"
    );
    assert_ne!(draw(&blocks, &whole, 400, 8)[0].value, s[0].value);
}

#[test]
fn whole_sequences_can_be_the_unit() {
    let data = load();
    let (_, full) = scored(&data, |_| true);
    let (_, thin) = scored(&data, |r| r.id % 3 != 0);
    // Each sequence is one unit: its whole selection's metrics.
    let units = |w: &[Metrics]| w.iter().map(|m| vec![m.clone()]).collect::<Vec<_>>();
    let blocks = vec![units(&full), units(&full), units(&thin)];
    let (a, b) = (Metrics::combine(&full), Metrics::combine(&thin));
    let whole = [&a, &a, &b];
    let s = draw_units(&blocks, &whole, 400, 3, Unit::Sequences);
    for (m, f) in FNS.iter().enumerate() {
        let v = s[0].value[m];
        assert!(v.lo <= f(&a) && f(&a) <= v.hi && v.hi > v.lo, "{v:?}");
        assert_eq!((s[1].diff[m].lo, s[1].diff[m].hi), (0.0, 0.0));
        assert!(s[2].diff[m].hi < 0.0, "{:?}", s[2].diff[m]);
    }
    // With one unit per sequence, redrawing within each sequence changes nothing.
    let fixed = draw_units(&blocks, &whole, 400, 3, Unit::Blocks);
    assert_eq!(
        (fixed[0].value[0].lo, fixed[0].value[0].hi),
        (hota(&a), hota(&a))
    );
}
