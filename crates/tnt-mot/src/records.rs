//! MOTChallenge record files: detections (`det/det.txt`), ground truth (`gt/gt.txt`) and tracker results.

use std::io::Write;
use std::path::Path;

use crate::error::{LineError, MotError, Result};
use crate::text::{for_each_record, need, whole, ColumnNames};

/// An axis-aligned box in pixels: top-left corner, width and height (MOTChallenge `x,y,w,h`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BBox {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

impl BBox {
    /// Makes a box from `x, y, w, h`.
    pub const fn new(x: f64, y: f64, w: f64, h: f64) -> Self {
        BBox { x, y, w, h }
    }
    /// Right edge.
    pub fn x2(&self) -> f64 {
        self.x + self.w
    }
    /// Bottom edge.
    pub fn y2(&self) -> f64 {
        self.y + self.h
    }
    /// Area `w * h`.
    pub fn area(&self) -> f64 {
        self.w * self.h
    }
    /// Intersection over union with `o` (0 when either box is empty).
    pub fn iou(&self, o: &BBox) -> f64 {
        crate::metrics::similarity::iou_xywh(self, o)
    }
}

/// One public detection (`frame,-1,x,y,w,h,score[,wx,wy,wz]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// 1-based frame.
    pub frame: u32,
    /// The box.
    pub bbox: BBox,
    /// Detector confidence.
    pub score: f64,
}

/// Which ground-truth layout a `gt.txt` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GtLayout {
    /// MOT16/17/20: `frame,id,x,y,w,h,consider,class,visibility`.
    Mot17,
    /// MOT15: `frame,id,x,y,w,h,conf,wx,wy,wz` (no classes).
    Mot15,
}

/// One ground-truth box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GtRecord {
    /// 1-based frame.
    pub frame: u32,
    /// Object identity.
    pub id: i64,
    /// The box.
    pub bbox: BBox,
    /// Column 7 as written: the consider flag (see [`GtRecord::consider`]; py-motmetrics keeps a
    /// row when it is at least 1).
    pub mark: f64,
    /// Object class (MOT17 column 8; MOT15 files have none and get [`PEDESTRIAN`]).
    pub class: i64,
    /// Visible fraction (MOT17 column 9; 1 for MOT15).
    pub visibility: f64,
}

impl GtRecord {
    /// False where the box is marked 0 ("ignore") in column 7: TrackEval's rule, the mark
    /// truncated to an integer is 0.
    pub fn consider(&self) -> bool {
        self.mark.trunc() != 0.0
    }

    /// Whether this box is a target that training and link scoring use: a pedestrian marked
    /// consider=1.
    pub fn is_target(&self) -> bool {
        self.consider() && self.class == PEDESTRIAN
    }
}

/// One tracker output box (`frame,id,x,y,w,h,conf,...`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackRecord {
    /// 1-based frame.
    pub frame: u32,
    /// Track identity.
    pub id: i64,
    /// The box.
    pub bbox: BBox,
    /// Confidence (1 when the file has no such column).
    pub score: f64,
}

/// The MOTChallenge pedestrian class id.
pub const PEDESTRIAN: i64 = 1;

const DET_NAMES: ColumnNames = &["frame", "id", "x", "y", "w", "h", "score", "wx", "wy", "wz"];
const GT17_NAMES: ColumnNames = &[
    "frame",
    "id",
    "x",
    "y",
    "w",
    "h",
    "consider",
    "class",
    "visibility",
];
const GT15_NAMES: ColumnNames = &["frame", "id", "x", "y", "w", "h", "conf", "wx", "wy", "wz"];
const TRK_NAMES: ColumnNames = &[
    "frame", "id", "x", "y", "w", "h", "conf", "class", "wy", "wz",
];

/// Ground-truth records of frames `first..=last`, renumbered so that `first` becomes frame 1.
pub fn gt_window(gt: &[GtRecord], first: u32, last: u32) -> Vec<GtRecord> {
    gt.iter()
        .filter(|r| r.frame >= first && r.frame <= last)
        .map(|r| GtRecord {
            frame: r.frame - (first - 1),
            ..*r
        })
        .collect()
}

/// Reads a whole file, transparently gunzipping names ending in `.gz`.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    let bytes = std::fs::read(path).map_err(|e| MotError::io(path, e))?;
    if path.extension().is_some_and(|e| e == "gz") {
        use std::io::Read;
        let mut out = Vec::with_capacity(bytes.len() * 4);
        flate2::read::GzDecoder::new(&bytes[..])
            .read_to_end(&mut out)
            .map_err(|e| MotError::io(path, e))?;
        return Ok(out);
    }
    Ok(bytes)
}

fn line_err(path: &Path) -> impl Fn((usize, LineError)) -> MotError + '_ {
    move |(line, kind)| MotError::Line {
        path: path.to_path_buf(),
        line,
        kind,
    }
}

fn frame_of(v: f64, seq_length: Option<u32>, names: ColumnNames) -> Result<u32, LineError> {
    let f = whole(v, 0, names)?;
    if seq_length.is_none() && f > i64::from(crate::MAX_FRAMES) {
        return Err(LineError::FrameTooLarge {
            frame: f,
            max: crate::MAX_FRAMES,
        });
    }
    let max = seq_length.map_or(i64::from(crate::MAX_FRAMES), i64::from);
    if f < 1 || f > max {
        return Err(LineError::FrameOutOfRange {
            frame: f,
            seq_length: seq_length.unwrap_or(crate::MAX_FRAMES),
        });
    }
    Ok(f as u32)
}

fn bbox_of(f: &[f64]) -> Result<BBox, LineError> {
    let b = BBox::new(f[2], f[3], f[4], f[5]);
    if !(b.w > 0.0 && b.h > 0.0) {
        return Err(LineError::NonPositiveSize { w: b.w, h: b.h });
    }
    Ok(b)
}

/// Sorts records by frame, keeping file order within a frame (TrackEval's order, which matters for ties).
fn stable_by_frame<T>(v: &mut [T], frame: impl Fn(&T) -> u32) {
    v.sort_by_key(|r| frame(r));
}

/// Fails on the first (frame, id) pair that occurs twice.
fn check_unique(keys: &mut [(u32, i64, usize)]) -> Result<(), (usize, LineError)> {
    keys.sort_unstable();
    for w in keys.windows(2) {
        if w[0].0 == w[1].0 && w[0].1 == w[1].1 {
            let (first, second) = (w[0].2.min(w[1].2), w[0].2.max(w[1].2));
            return Err((
                second,
                LineError::DuplicateId {
                    id: w[0].1,
                    frame: w[0].0,
                    first_line: first,
                },
            ));
        }
    }
    Ok(())
}

/// Parses detections from bytes (7 or more columns). `seq_length` bounds the frame numbers when known.
pub fn parse_detections(
    bytes: &[u8],
    path: &Path,
    seq_length: Option<u32>,
) -> Result<Vec<Detection>> {
    let mut out = Vec::with_capacity(bytes.len() / 40);
    for_each_record(bytes, DET_NAMES, 7, |_, f| {
        need(f, 7, "frame,id,x,y,w,h,score")?;
        out.push(Detection {
            frame: frame_of(f[0], seq_length, DET_NAMES)?,
            bbox: bbox_of(f)?,
            score: f[6],
        });
        Ok(())
    })
    .map_err(line_err(path))?;
    stable_by_frame(&mut out, |d| d.frame);
    Ok(out)
}

/// Reads a detection file.
pub fn load_detections(path: &Path, seq_length: Option<u32>) -> Result<Vec<Detection>> {
    parse_detections(&read_file(path)?, path, seq_length)
}

/// Guesses the layout of a `gt.txt` from its first record: 10 or more columns is MOT15, else MOT17.
pub fn detect_gt_layout(bytes: &[u8]) -> GtLayout {
    let first = bytes
        .split(|&b| b == b'\n')
        .map(|l| String::from_utf8_lossy(l).trim().to_string())
        .find(|l| !l.is_empty());
    match first {
        Some(l) => {
            let n = if l.contains(',') {
                l.trim_end_matches(',').split(',').count()
            } else {
                l.split_ascii_whitespace().count()
            };
            if n >= 10 {
                GtLayout::Mot15
            } else {
                GtLayout::Mot17
            }
        }
        None => GtLayout::Mot17,
    }
}

/// Parses ground truth in the given layout, checking frames against `seq_length` and ids for duplicates.
pub fn parse_gt(
    bytes: &[u8],
    path: &Path,
    layout: GtLayout,
    seq_length: Option<u32>,
) -> Result<Vec<GtRecord>> {
    let names = match layout {
        GtLayout::Mot17 => GT17_NAMES,
        GtLayout::Mot15 => GT15_NAMES,
    };
    let mut out = Vec::with_capacity(bytes.len() / 30);
    let mut keys = Vec::with_capacity(bytes.len() / 30);
    for_each_record(bytes, names, 10, |line, f| {
        let frame = frame_of(f[0], seq_length, names)?;
        let rec = match layout {
            GtLayout::Mot17 => {
                need(f, 9, "frame,id,x,y,w,h,consider,class,visibility")?;
                GtRecord {
                    frame,
                    id: whole(f[1], 1, names)?,
                    bbox: bbox_of(f)?,
                    mark: f[6],
                    class: whole(f[7], 7, names)?,
                    visibility: f[8],
                }
            }
            GtLayout::Mot15 => {
                need(f, 7, "frame,id,x,y,w,h,conf[,wx,wy,wz]")?;
                GtRecord {
                    frame,
                    id: whole(f[1], 1, names)?,
                    bbox: bbox_of(f)?,
                    mark: f[6],
                    class: PEDESTRIAN,
                    visibility: 1.0,
                }
            }
        };
        keys.push((rec.frame, rec.id, line));
        out.push(rec);
        Ok(())
    })
    .map_err(line_err(path))?;
    check_unique(&mut keys).map_err(line_err(path))?;
    stable_by_frame(&mut out, |r| r.frame);
    Ok(out)
}

/// Reads a `gt.txt`; `layout` None detects it from the column count.
pub fn load_gt(
    path: &Path,
    layout: Option<GtLayout>,
    seq_length: Option<u32>,
) -> Result<(Vec<GtRecord>, GtLayout)> {
    let bytes = read_file(path)?;
    let layout = layout.unwrap_or_else(|| detect_gt_layout(&bytes));
    Ok((parse_gt(&bytes, path, layout, seq_length)?, layout))
}

/// Parses tracker results (at least 6 columns; conf defaults to 1), rejecting duplicate ids in a frame.
pub fn parse_tracks(
    bytes: &[u8],
    path: &Path,
    seq_length: Option<u32>,
) -> Result<Vec<TrackRecord>> {
    let mut out = Vec::with_capacity(bytes.len() / 40);
    let mut keys = Vec::with_capacity(bytes.len() / 40);
    for_each_record(bytes, TRK_NAMES, 10, |line, f| {
        need(f, 6, "frame,id,x,y,w,h[,conf,...]")?;
        if f.len() >= 8 {
            let class = whole(f[7].trunc(), 7, TRK_NAMES)?;
            if class > PEDESTRIAN {
                return Err(LineError::NonPedestrianClass { class });
            }
        }
        let rec = TrackRecord {
            frame: frame_of(f[0], seq_length, TRK_NAMES)?,
            id: whole(f[1], 1, TRK_NAMES)?,
            bbox: bbox_of(f)?,
            score: f.get(6).copied().unwrap_or(1.0),
        };
        keys.push((rec.frame, rec.id, line));
        out.push(rec);
        Ok(())
    })
    .map_err(line_err(path))?;
    check_unique(&mut keys).map_err(line_err(path))?;
    stable_by_frame(&mut out, |r| r.frame);
    Ok(out)
}

/// Reads a tracker result file.
pub fn load_tracks(path: &Path, seq_length: Option<u32>) -> Result<Vec<TrackRecord>> {
    parse_tracks(&read_file(path)?, path, seq_length)
}

/// Formats a coordinate with at most 3 decimals and no trailing zeros.
fn push_num(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    let r = (v * 1000.0).round() / 1000.0;
    if r.fract() == 0.0 && r.abs() < 1e15 {
        let _ = write!(out, "{}", r as i64);
    } else {
        let s = format!("{r:.3}");
        out.push_str(s.trim_end_matches('0').trim_end_matches('.'));
    }
}

/// Renders results as MOTChallenge text: 10 columns, frames ascending then ids, one line per box.
pub fn format_tracks(records: &[TrackRecord]) -> String {
    let mut sorted: Vec<&TrackRecord> = records.iter().collect();
    sorted.sort_by_key(|r| (r.frame, r.id));
    let mut out = String::with_capacity(records.len() * 40);
    for r in sorted {
        use std::fmt::Write as _;
        let _ = write!(out, "{},{},", r.frame, r.id);
        for v in [r.bbox.x, r.bbox.y, r.bbox.w, r.bbox.h, r.score] {
            push_num(&mut out, v);
            out.push(',');
        }
        out.push_str("-1,-1,-1\n");
    }
    out
}

/// Writes results to `path` atomically (a temporary file in the same folder, then a rename).
pub fn write_tracks(path: &Path, records: &[TrackRecord]) -> Result<()> {
    write_atomic(path, format_tracks(records).as_bytes())
}

/// The folder that `path` lies in (`.` for a bare file name).
pub fn folder_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Creates the folder `dir` and its parents. When a part of the path is a file, the error names
/// that part (`out.txt: a file, not a folder`) instead of the system's "File exists".
pub fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| match dir.ancestors().find(|a| a.exists()) {
        Some(a) if !a.is_dir() => MotError::io(a, std::io::Error::other("a file, not a folder")),
        _ => MotError::io(dir, e),
    })
}

/// [`write_atomic`], gzipped when the name ends in `.gz`, so that [`read_file`] reads back
/// `bytes`.
pub fn write_atomic_named(path: &Path, bytes: &[u8]) -> Result<()> {
    if path.extension().is_none_or(|e| e != "gz") {
        return write_atomic(path, bytes);
    }
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    let packed = gz
        .write_all(bytes)
        .and_then(|_| gz.finish())
        .map_err(|e| MotError::io(path, e))?;
    write_atomic(path, &packed)
}

/// Writes `bytes` to `path` so that readers see either the old file or the whole new one, never a part.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    // A rename would replace what `path` names: a device or pipe (`/dev/null`, `/dev/stdout`, a
    // FIFO) is written in place instead, and a symbolic link has its target replaced, not itself.
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        return std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|mut f| f.write_all(bytes))
            .map_err(|e| MotError::io(path, e));
    }
    let resolved;
    let path = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() && path.exists() => {
            resolved = std::fs::canonicalize(path).map_err(|e| MotError::io(path, e))?;
            resolved.as_path()
        }
        _ => path,
    };
    let dir = folder_of(path).to_path_buf();
    create_dir(&dir)?;
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Unique per process and per call, so that two threads writing one path never share a
    // temporary (the last rename wins, whole).
    static SERIAL: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let serial = SERIAL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.{}-{serial}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(MotError::io(path, e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn p() -> PathBuf {
        PathBuf::from("t.txt")
    }

    #[test]
    fn a_gz_name_is_written_gzipped_and_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let text = b"1,-1,10,20,30,40,0.9\n";
        let gz = dir.path().join("det.txt.gz");
        write_atomic_named(&gz, text).unwrap();
        assert_ne!(std::fs::read(&gz).unwrap(), text, "stored gzipped");
        assert_eq!(read_file(&gz).unwrap(), text);
        let plain = dir.path().join("det.txt");
        write_atomic_named(&plain, text).unwrap();
        assert_eq!(std::fs::read(&plain).unwrap(), text);
    }

    #[test]
    fn atomic_writes_keep_links_and_special_files() {
        let dir = tempfile::tempdir().unwrap();
        // A plain file is replaced whole.
        let file = dir.path().join("out.txt");
        write_atomic(&file, b"old").unwrap();
        write_atomic(&file, b"new").unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"new");
        // Threads writing one path at once each leave a whole file and no temporary behind.
        let bodies: Vec<Vec<u8>> = (0..8u8).map(|k| vec![b'a' + k; 100_000]).collect();
        std::thread::scope(|s| {
            for b in &bodies {
                let file = &file;
                s.spawn(move || write_atomic(file, b).unwrap());
            }
        });
        assert!(bodies.contains(&std::fs::read(&file).unwrap()));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // A symbolic link stays a link; its target gets the bytes.
        #[cfg(unix)]
        {
            let link = dir.path().join("link.txt");
            std::os::unix::fs::symlink(&file, &link).unwrap();
            write_atomic(&link, b"through").unwrap();
            assert!(std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
            assert_eq!(std::fs::read(&file).unwrap(), b"through");
        }
        // A named pipe (as /dev/stdout or /dev/null would be) is written into, not replaced by a
        // regular file. The reader is joined only once the pipe is known to be still there.
        #[cfg(unix)]
        if std::process::Command::new("mkfifo")
            .arg(dir.path().join("pipe"))
            .status()
            .is_ok_and(|s| s.success())
        {
            use std::os::unix::fs::FileTypeExt;
            let pipe = dir.path().join("pipe");
            let reader = {
                let pipe = pipe.clone();
                std::thread::spawn(move || std::fs::read(pipe).unwrap())
            };
            write_atomic(&pipe, b"piped").unwrap();
            assert!(std::fs::metadata(&pipe).unwrap().file_type().is_fifo());
            assert_eq!(reader.join().unwrap(), b"piped");
        }
    }

    #[test]
    fn a_file_in_an_output_path_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("out.txt");
        std::fs::write(&file, "").unwrap();
        let nested = dir.path().join("new/deeper");
        create_dir(&nested).unwrap();
        assert!(nested.is_dir());
        let err = write_atomic(&file.join("sub/res.txt"), b"x")
            .unwrap_err()
            .to_string();
        assert_eq!(err, format!("{}: a file, not a folder", file.display()));
    }

    #[test]
    fn detections_7_and_10_columns() {
        let d = parse_detections(
            b"2,-1,1,2,3,4,0.9\n1,-1,5,6,7,8,0.5,-1,-1,-1\n",
            &p(),
            Some(2),
        )
        .unwrap();
        assert_eq!(d.len(), 2);
        assert_eq!(d[0].frame, 1);
        assert_eq!(d[1].bbox, BBox::new(1., 2., 3., 4.));
    }

    #[test]
    fn gt_layouts() {
        let b = b"1,3,1,2,3,4,0,7,0.5\n";
        assert_eq!(detect_gt_layout(b), GtLayout::Mot17);
        let g = parse_gt(b, &p(), GtLayout::Mot17, Some(1)).unwrap();
        assert!(!g[0].consider());
        assert_eq!(g[0].class, 7);
        let b = b"1,9,499,158,31.03,75.17,1,-4.1554,-7.3591,0\n";
        assert_eq!(detect_gt_layout(b), GtLayout::Mot15);
        let g = parse_gt(b, &p(), GtLayout::Mot15, Some(1)).unwrap();
        assert!(g[0].consider());
        assert_eq!(g[0].class, PEDESTRIAN);
    }

    #[test]
    fn file_order_kept_within_frame() {
        let t = parse_tracks(b"2,5,0,0,1,1\n1,9,0,0,1,1\n2,1,0,0,1,1\n", &p(), None).unwrap();
        let ids: Vec<i64> = t.iter().map(|r| r.id).collect();
        assert_eq!(ids, vec![9, 5, 1]);
    }

    #[test]
    fn write_is_sorted_and_round_trips() {
        let recs = vec![
            TrackRecord {
                frame: 2,
                id: 1,
                bbox: BBox::new(1.5, 2.0, 3.25, 4.0),
                score: 1.0,
            },
            TrackRecord {
                frame: 1,
                id: 7,
                bbox: BBox::new(-3.0, 0.1, 10.0, 20.0),
                score: 0.5,
            },
        ];
        let s = format_tracks(&recs);
        assert_eq!(
            s,
            "1,7,-3,0.1,10,20,0.5,-1,-1,-1\n2,1,1.5,2,3.25,4,1,-1,-1,-1\n"
        );
        let back = parse_tracks(s.as_bytes(), &p(), Some(2)).unwrap();
        assert_eq!(back[0], recs[1]);
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("sub/x.txt");
        write_tracks(&f, &recs).unwrap();
        assert_eq!(std::fs::read_to_string(&f).unwrap(), s);
        assert_eq!(
            std::fs::read_dir(f.parent().unwrap()).unwrap().count(),
            1,
            "no temp file left"
        );
    }
}
