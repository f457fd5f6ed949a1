//! Benchmark layouts: finding sequences under a root, seqmap files, and frame selections such as halves.

use std::path::{Path, PathBuf};

use crate::error::{MotError, Result};
use crate::seqinfo::SeqInfo;

/// One sequence folder (`seqinfo.ini`, `det/`, `gt/`, `img1/`).
#[derive(Debug, Clone)]
pub struct SeqDir {
    /// The folder.
    pub dir: PathBuf,
    /// Its `seqinfo.ini`.
    pub info: SeqInfo,
}

impl SeqDir {
    /// Opens a sequence folder by reading its `seqinfo.ini`.
    pub fn open(dir: &Path) -> Result<SeqDir> {
        Ok(SeqDir {
            dir: dir.to_path_buf(),
            info: SeqInfo::load(dir)?,
        })
    }
    /// Sequence name.
    pub fn name(&self) -> &str {
        &self.info.name
    }
    /// `gt/gt.txt`.
    pub fn gt_path(&self) -> PathBuf {
        self.dir.join("gt").join("gt.txt")
    }
    /// `det/det.txt`.
    pub fn det_path(&self) -> PathBuf {
        self.dir.join("det").join("det.txt")
    }
    /// The sequence a detection file given on its own stands for, and the file's path relative to
    /// the returned folder. A file in the `det/` folder of a sequence folder (one with a
    /// `seqinfo.ini`) is that sequence. Any other file is a sequence of its own in the file's
    /// folder, as long as its last detected frame, without an image size: named after the file,
    /// or after its folder when the file is `det.txt`, or after the folder above `det/` when the
    /// file sits in one.
    pub fn for_detections(file: &Path) -> Result<(SeqDir, PathBuf)> {
        let name = file.file_name().map(PathBuf::from).unwrap_or_default();
        let folder = file.parent().filter(|p| !p.as_os_str().is_empty());
        let folder = folder.unwrap_or(Path::new("."));
        let in_det = folder.file_name().is_some_and(|f| f == "det");
        if let Some(seq) = folder.parent().filter(|s| in_det && is_seq(s)) {
            return Ok((SeqDir::open(seq)?, Path::new("det").join(name)));
        }
        let dets = crate::records::load_detections(file, None)?;
        let Some(last) = dets.iter().map(|d| d.frame).max() else {
            return Err(MotError::Layout {
                path: file.to_path_buf(),
                msg: "holds no detection, so the sequence length is unknown (a sequence folder \
                      with a seqinfo.ini gives it)"
                    .into(),
            });
        };
        let stem = file.file_stem().map(|s| s.to_string_lossy().into_owned());
        let folder_name = |p: &Path| {
            std::fs::canonicalize(p)
                .ok()
                .and_then(|p| p.file_name().map(|f| f.to_string_lossy().into_owned()))
        };
        let seq_name = match (in_det, stem) {
            (true, _) => folder.parent().and_then(folder_name),
            (false, Some(s)) if s == "det" => folder_name(folder),
            (false, s) => s,
        }
        .unwrap_or_else(|| "detections".into());
        let info = SeqInfo {
            name: seq_name,
            seq_length: last,
            frame_rate: None,
            im_width: None,
            im_height: None,
            im_dir: "img1".into(),
            im_ext: ".jpg".into(),
            path: file.to_path_buf(),
        };
        let seq = SeqDir {
            dir: folder.to_path_buf(),
            info,
        };
        Ok((seq, name))
    }
    /// The image of 1-based frame `frame`, as `seqinfo.ini` names it.
    pub fn image_path(&self, frame: u32) -> PathBuf {
        self.dir
            .join(&self.info.im_dir)
            .join(format!("{frame:06}{}", self.info.im_ext))
    }
}

fn is_seq(dir: &Path) -> bool {
    dir.join("seqinfo.ini").is_file()
}

/// The error text for a folder that holds no sequence, with a way on when it looks like a sequence without seqinfo.ini.
fn no_sequence_msg(root: &Path) -> String {
    let base = "no sequence found (a sequence is a folder with a seqinfo.ini)";
    let det = root.join("det/det.txt");
    let seqinfo =
        "write a seqinfo.ini ([Sequence] with name, seqLength, frameRate, imWidth, imHeight)";
    if det.is_file() {
        format!(
            "{base}; this folder has det/det.txt but no seqinfo.ini: track the file itself \
             (`tnt track {} --image-size WxH`), or {seqinfo}",
            det.display()
        )
    } else if root.join("gt/gt.txt").is_file() {
        format!("{base}; this folder has gt/gt.txt but no seqinfo.ini: {seqinfo}")
    } else if let Some(hint) = folders_of_sequences(root) {
        format!("{base}; {hint}")
    } else {
        base.into()
    }
}

/// The subfolders of `root` that hold sequences (TrackEval's `mot_challenge/` holds `MOT17-train`
/// and the like), or whose `train/` does, as a hint naming them with their counts; `None` if there
/// are none.
fn folders_of_sequences(root: &Path) -> Option<String> {
    let mut found: Vec<(String, usize)> = std::fs::read_dir(root)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .filter_map(|p| {
            let name = p.file_name()?.to_string_lossy().into_owned();
            // A benchmark root (`MOT17/` with `train/`) is a folder down too.
            [
                (p.clone(), name.clone()),
                (p.join("train"), format!("{name}/train")),
            ]
            .into_iter()
            .filter(|(d, _)| d.is_dir())
            .map(|(d, name)| (name, child_seqs(&d).map_or(0, |v| v.len())))
            .find(|&(_, n)| n > 0)
        })
        .collect();
    if found.is_empty() {
        return None;
    }
    found.sort();
    let list: Vec<String> = found
        .iter()
        .map(|(name, n)| format!("{name} ({n})"))
        .collect();
    Some(format!(
        "sequences lie in {} under it: give one of those folders",
        list.join(", ")
    ))
}

fn child_seqs(dir: &Path) -> Result<Vec<PathBuf>> {
    let rd = std::fs::read_dir(dir).map_err(|e| MotError::io(dir, e))?;
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir() && is_seq(p))
        .collect();
    v.sort();
    Ok(v)
}

/// Finds the sequences under `root`: `root` itself if it is a sequence, else its sequence subfolders,
/// else those of `root/train`. `only` restricts (and orders) them by name.
pub fn discover(root: &Path, only: Option<&[String]>) -> Result<Vec<SeqDir>> {
    let dirs = if is_seq(root) {
        vec![root.to_path_buf()]
    } else {
        if !root.is_dir() {
            let msg = if root.exists() {
                "not a folder"
            } else {
                "not found (no such file or folder)"
            };
            return Err(MotError::Layout {
                path: root.to_path_buf(),
                msg: msg.into(),
            });
        }
        let mut v = child_seqs(root)?;
        if v.is_empty() && root.join("train").is_dir() {
            v = child_seqs(&root.join("train"))?;
        }
        v
    };
    if dirs.is_empty() {
        return Err(MotError::Layout {
            path: root.to_path_buf(),
            msg: no_sequence_msg(root),
        });
    }
    let seqs = dirs
        .iter()
        .map(|d| SeqDir::open(d))
        .collect::<Result<Vec<_>>>()?;
    let mut chosen = match only {
        None => seqs,
        Some(names) => names
            .iter()
            .map(|n| {
                seqs.iter()
                    .find(|s| s.name() == n || s.dir.file_name().is_some_and(|f| f == n.as_str()))
                    .cloned()
                    .ok_or_else(|| MotError::Layout {
                        path: root.to_path_buf(),
                        msg: format!(
                            "sequence `{n}` not found; available: {}",
                            seqs.iter()
                                .map(|s| s.name().to_string())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    })
            })
            .collect::<Result<Vec<_>>>()?,
    };
    // A sequence named twice in `only` is tracked once.
    let mut seen = std::collections::HashSet::new();
    chosen.retain(|s| seen.insert(s.dir.clone()));
    // Results are written as `<name>.txt`: two folders of one name would overwrite each other.
    for (i, a) in chosen.iter().enumerate() {
        if let Some(b) = chosen[..i].iter().find(|b| b.name() == a.name()) {
            return Err(MotError::Layout {
                path: root.to_path_buf(),
                msg: format!(
                    "two sequences are named `{}` (the name in their seqinfo.ini): {} and {}; \
                     their results would be one file",
                    a.name(),
                    b.dir.display(),
                    a.dir.display()
                ),
            });
        }
    }
    Ok(chosen)
}

/// Reads a TrackEval seqmap: a `name` header line, then one sequence name per line.
pub fn read_seqmap(path: &Path) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(path).map_err(|e| MotError::io(path, e))?;
    let names: Vec<String> = text
        .lines()
        .map(|l| l.split(',').next().unwrap_or("").trim().to_string())
        .filter(|l| !l.is_empty())
        .enumerate()
        .filter(|(i, l)| !(*i == 0 && l == "name"))
        .map(|(_, l)| l)
        .collect();
    if names.is_empty() {
        return Err(MotError::Layout {
            path: path.to_path_buf(),
            msg: "seqmap lists no sequence".into(),
        });
    }
    Ok(names)
}

/// Which frames of each sequence to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrameSel {
    /// Every frame.
    #[default]
    All,
    /// Frames `1..=floor(L/2)`.
    FirstHalf,
    /// Frames `floor(L/2)+1..=L` (the MOT17 half-val protocol's test half).
    SecondHalf,
    /// Frames `a..=b` (1-based, inclusive).
    Range(u32, u32),
}

impl FrameSel {
    /// Parses `all`, `first-half`, `second-half` or `A..B` / `A..=B` (inclusive).
    pub fn parse(s: &str) -> std::result::Result<FrameSel, String> {
        match s {
            "all" => Ok(FrameSel::All),
            "first-half" => Ok(FrameSel::FirstHalf),
            "second-half" => Ok(FrameSel::SecondHalf),
            _ => {
                let (a, b) = s
                    .split_once("..=")
                    .or_else(|| s.split_once(".."))
                    .ok_or_else(|| {
                        format!("`{s}`: expected all, first-half, second-half or A..B")
                    })?;
                let a: u32 = a
                    .trim()
                    .parse()
                    .map_err(|_| format!("`{s}`: `{a}` is not a frame number"))?;
                let b: u32 = b
                    .trim()
                    .parse()
                    .map_err(|_| format!("`{s}`: `{b}` is not a frame number"))?;
                if a < 1 || b < a {
                    return Err(format!("`{s}`: need 1 <= A <= B"));
                }
                Ok(FrameSel::Range(a, b))
            }
        }
    }

    /// The inclusive 1-based frame range for a sequence of `len` frames.
    pub fn resolve(self, len: u32) -> Result<(u32, u32)> {
        let h = len / 2;
        let r = match self {
            FrameSel::All => (1, len),
            FrameSel::FirstHalf => (1, h),
            FrameSel::SecondHalf => (h + 1, len),
            FrameSel::Range(a, b) => (a, b),
        };
        if r.1 < r.0 && matches!(self, FrameSel::FirstHalf) {
            return Err(MotError::Invalid(format!(
                "a sequence of {len} frame has no first half (its second half is frame {len})"
            )));
        }
        if r.0 < 1 || r.1 < r.0 || r.1 > len {
            return Err(MotError::Invalid(format!(
                "frames {}..={} do not fit a sequence of {len} frames",
                r.0, r.1
            )));
        }
        Ok(r)
    }
}

impl std::fmt::Display for FrameSel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FrameSel::All => write!(f, "all"),
            FrameSel::FirstHalf => write!(f, "first-half"),
            FrameSel::SecondHalf => write!(f, "second-half"),
            FrameSel::Range(a, b) => write!(f, "{a}..={b}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halves() {
        assert_eq!(FrameSel::FirstHalf.resolve(600).unwrap(), (1, 300));
        assert_eq!(FrameSel::SecondHalf.resolve(600).unwrap(), (301, 600));
        assert_eq!(FrameSel::SecondHalf.resolve(795).unwrap(), (398, 795));
        assert_eq!(FrameSel::FirstHalf.resolve(795).unwrap(), (1, 397));
        let e = FrameSel::FirstHalf.resolve(1).unwrap_err().to_string();
        assert!(e.contains("a sequence of 1 frame has no first half"), "{e}");
        assert_eq!(FrameSel::SecondHalf.resolve(1).unwrap(), (1, 1));
        assert_eq!(FrameSel::parse("10..20").unwrap(), FrameSel::Range(10, 20));
        assert!(FrameSel::Range(5, 900).resolve(600).is_err());
        assert!(FrameSel::parse("x").is_err());
    }

    #[test]
    fn a_detection_file_alone_is_a_sequence() {
        let dir = tempfile::tempdir().unwrap();
        let dets = "3,-1,10,10,20,40,0.9\n7,-1,12,10,20,40,0.8\n";
        // A file anywhere: named after itself, as long as its last frame, no image size.
        let f = dir.path().join("cam1.txt");
        std::fs::write(&f, dets).unwrap();
        let (seq, det) = SeqDir::for_detections(&f).unwrap();
        assert_eq!((seq.name(), seq.info.seq_length), ("cam1", 7));
        assert!(seq.info.image_size().is_err());
        assert_eq!(seq.dir.join(&det), f);
        // In a det/ folder without seqinfo.ini: named after the folder above.
        let f = dir.path().join("street/det/det.txt");
        std::fs::create_dir_all(f.parent().unwrap()).unwrap();
        std::fs::write(&f, dets).unwrap();
        let (seq, det) = SeqDir::for_detections(&f).unwrap();
        assert_eq!((seq.name(), seq.info.seq_length), ("street", 7));
        assert_eq!(seq.dir.join(&det), f);
        // `det.txt` in any other folder: named after that folder.
        let f2 = dir.path().join("street/det.txt");
        std::fs::write(&f2, dets).unwrap();
        let (seq, det) = SeqDir::for_detections(&f2).unwrap();
        assert_eq!(seq.name(), "street");
        assert_eq!(seq.dir.join(&det), f2);
        // In the det/ folder of a sequence: that sequence, seqinfo.ini and all.
        std::fs::write(
            dir.path().join("street/seqinfo.ini"),
            "[Sequence]\nname=S2\nseqLength=10\nimWidth=64\nimHeight=48\n",
        )
        .unwrap();
        let (seq, det) = SeqDir::for_detections(&f).unwrap();
        assert_eq!((seq.name(), seq.info.seq_length), ("S2", 10));
        assert_eq!(det, Path::new("det/det.txt"));
        assert_eq!(seq.info.image_size().unwrap(), (64, 48));
        // Nothing to measure the length by.
        let empty = dir.path().join("empty.txt");
        std::fs::write(&empty, "\n").unwrap();
        let e = SeqDir::for_detections(&empty).unwrap_err().to_string();
        assert!(e.contains("empty.txt: holds no detection"), "{e}");
    }

    #[test]
    fn a_root_without_sequences_names_the_folders_that_hold_them() {
        let dir = tempfile::tempdir().unwrap();
        // TrackEval's layout: mot_challenge/MOT17-train/<SEQ>/.
        let root = dir.path().join("mot_challenge");
        let seq_at = |seq: &Path| {
            std::fs::create_dir_all(seq).unwrap();
            std::fs::write(seq.join("seqinfo.ini"), "[Sequence]\nseqLength=5\n").unwrap();
        };
        for seq in ["MOT17-train/A", "MOT17-train/B", "MOT17-test/C"] {
            seq_at(&root.join(seq));
        }
        std::fs::create_dir_all(root.join("empty")).unwrap();
        // A folder of benchmark roots: MOT15/train/<SEQ>/.
        seq_at(&dir.path().join("data/MOT15/train/P"));
        assert_eq!(discover(&root.join("MOT17-train"), None).unwrap().len(), 2);
        for (path, says) in [
            (
                dir.path().join("data"),
                "in MOT15/train (1) under it: give one of those folders",
            ),
            (
                root.clone(),
                "sequences lie in MOT17-test (1), MOT17-train (2) under it: give one of those folders",
            ),
            (root.join("empty"), "a folder with a seqinfo.ini)"),
            (
                dir.path().join("missing"),
                "missing: not found (no such file or folder)",
            ),
        ] {
            let e = discover(&path, None).unwrap_err().to_string();
            assert!(e.ends_with(says), "{e}");
        }
    }

    #[test]
    fn a_sequence_named_twice_is_one_and_two_of_one_name_are_an_error() {
        let dir = tempfile::tempdir().unwrap();
        for (folder, ini) in [("A", "seqLength=5\n"), ("B", "seqLength=5\n")] {
            std::fs::create_dir_all(dir.path().join(folder)).unwrap();
            std::fs::write(dir.path().join(folder).join("seqinfo.ini"), ini).unwrap();
        }
        let twice = ["A".to_string(), "B".to_string(), "A".to_string()];
        let names: Vec<String> = discover(dir.path(), Some(&twice))
            .unwrap()
            .iter()
            .map(|s| s.name().to_string())
            .collect();
        assert_eq!(names, ["A", "B"]);
        // A copied folder whose seqinfo.ini still holds the old name.
        std::fs::write(dir.path().join("B/seqinfo.ini"), "name=A\nseqLength=5\n").unwrap();
        let e = discover(dir.path(), None).unwrap_err().to_string();
        assert!(
            e.contains("two sequences are named `A`") && e.contains("results would be one file"),
            "{e}"
        );
    }
}
