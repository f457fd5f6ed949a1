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
            return Err(MotError::Layout {
                path: root.to_path_buf(),
                msg: "not a folder".into(),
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
            msg: "no sequence found (a sequence is a folder with a seqinfo.ini)".into(),
        });
    }
    let seqs = dirs
        .iter()
        .map(|d| SeqDir::open(d))
        .collect::<Result<Vec<_>>>()?;
    match only {
        None => Ok(seqs),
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
            .collect(),
    }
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
        assert!(FrameSel::FirstHalf.resolve(1).is_err());
        assert_eq!(FrameSel::parse("10..20").unwrap(), FrameSel::Range(10, 20));
        assert!(FrameSel::Range(5, 900).resolve(600).is_err());
        assert!(FrameSel::parse("x").is_err());
    }
}
