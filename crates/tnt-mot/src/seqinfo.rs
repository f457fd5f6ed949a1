//! `seqinfo.ini`: the per-sequence description (name, length, frame rate, image size).

use std::path::{Path, PathBuf};

use crate::error::{MotError, Result};

/// The contents of a sequence's `seqinfo.ini`.
#[derive(Debug, Clone, PartialEq)]
pub struct SeqInfo {
    /// Sequence name (`name`; the folder name when absent).
    pub name: String,
    /// Number of frames (`seqLength`, required).
    pub seq_length: u32,
    /// Frames per second (`frameRate`), if given.
    pub frame_rate: Option<f64>,
    /// Image width in pixels (`imWidth`), if given.
    pub im_width: Option<u32>,
    /// Image height in pixels (`imHeight`), if given.
    pub im_height: Option<u32>,
    /// Image folder relative to the sequence (`imDir`, default `img1`).
    pub im_dir: String,
    /// Image file extension including the dot (`imExt`, default `.jpg`).
    pub im_ext: String,
    /// Where this was read from.
    pub path: PathBuf,
}

impl SeqInfo {
    /// Reads `<seq_dir>/seqinfo.ini`.
    pub fn load(seq_dir: &Path) -> Result<SeqInfo> {
        let path = seq_dir.join("seqinfo.ini");
        let bytes = std::fs::read(&path).map_err(|e| MotError::io(&path, e))?;
        let fallback = seq_dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::parse(&bytes, &path, &fallback)
    }

    /// Parses the text of a `seqinfo.ini`; `fallback_name` is used when it has no `name`.
    pub fn parse(bytes: &[u8], path: &Path, fallback_name: &str) -> Result<SeqInfo> {
        let err = |msg: String| MotError::SeqInfo {
            path: path.to_path_buf(),
            msg,
        };
        let text = std::str::from_utf8(crate::text::strip_bom(bytes))
            .map_err(|_| err("not valid UTF-8 text".into()))?;
        let mut info = SeqInfo {
            name: fallback_name.to_string(),
            seq_length: 0,
            frame_rate: None,
            im_width: None,
            im_height: None,
            im_dir: "img1".into(),
            im_ext: ".jpg".into(),
            path: path.to_path_buf(),
        };
        let mut have_len = false;
        // The line of each key read so far (lower case), so that a repeated key is an error, as
        // Python's configparser makes it, not a silent choice between two values.
        let mut seen: Vec<(String, usize)> = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.starts_with('[') {
                // configparser's rule is per section.
                seen.clear();
                continue;
            }
            if line.is_empty() || line.starts_with(';') || line.starts_with('#') {
                continue;
            }
            let Some((key, value)) = line.split_once('=') else {
                return Err(err(format!(
                    "line {}: expected `key=value`, found `{line}`",
                    i + 1
                )));
            };
            let (key, value) = (key.trim(), value.trim());
            let lower = key.to_ascii_lowercase();
            if let Some((_, first)) = seen.iter().find(|(k, _)| *k == lower) {
                return Err(err(format!(
                    "line {}: `{key}` is given twice (first on line {first})",
                    i + 1
                )));
            }
            let num = |what: &str| -> Result<f64> {
                value
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(format!("line {}: {what}=`{value}` is not a number", i + 1)))
            };
            let positive_int = |what: &str| -> Result<u32> {
                let v = num(what)?;
                if v.fract() != 0.0 || v < 1.0 || v > u32::MAX as f64 {
                    return Err(err(format!(
                        "line {}: {what}=`{value}` must be a whole number >= 1",
                        i + 1
                    )));
                }
                Ok(v as u32)
            };
            match lower.as_str() {
                "name" => info.name = value.to_string(),
                "seqlength" => {
                    info.seq_length = positive_int("seqLength")?;
                    if info.seq_length > crate::MAX_FRAMES {
                        return Err(err(format!(
                            "line {}: seqLength={value} is more than {}, the most frames one \
                             sequence may have",
                            i + 1,
                            crate::MAX_FRAMES
                        )));
                    }
                    have_len = true;
                }
                "framerate" => {
                    let v = num("frameRate")?;
                    if v <= 0.0 {
                        return Err(err(format!("line {}: frameRate must be > 0", i + 1)));
                    }
                    info.frame_rate = Some(v);
                }
                "imwidth" => info.im_width = Some(positive_int("imWidth")?),
                "imheight" => info.im_height = Some(positive_int("imHeight")?),
                "imdir" => info.im_dir = value.to_string(),
                "imext" => info.im_ext = value.to_string(),
                _ => {}
            }
            seen.push((lower, i + 1));
        }
        if !have_len {
            return Err(err("missing required key `seqLength` in [Sequence]".into()));
        }
        if info.name.is_empty() {
            return Err(err("missing key `name` in [Sequence]".into()));
        }
        Ok(info)
    }

    /// Why a frame of `size` pixels does not fit this sequence (its detections are in the
    /// pixels `imWidth` x `imHeight` give), or None when it fits or the size is not given.
    pub fn frame_size_mismatch(&self, size: (u32, u32)) -> Option<String> {
        let want = self.image_size().ok()?;
        (size != want).then(|| {
            format!(
                "the frame is {}x{}, but {} gives imWidth={} imHeight={} (the detections' pixels)",
                size.0,
                size.1,
                self.path.display(),
                want.0,
                want.1
            )
        })
    }

    /// Image size `(width, height)`, or an error naming the missing key.
    pub fn image_size(&self) -> Result<(u32, u32)> {
        match (self.im_width, self.im_height) {
            (Some(w), Some(h)) => Ok((w, h)),
            (None, _) => Err(MotError::SeqInfo {
                path: self.path.clone(),
                msg: "missing key `imWidth` in [Sequence]".into(),
            }),
            (_, None) => Err(MotError::SeqInfo {
                path: self.path.clone(),
                msg: "missing key `imHeight` in [Sequence]".into(),
            }),
        }
    }

    /// Frame rate, or 30 when `seqinfo.ini` gives none.
    pub fn fps(&self) -> f64 {
        self.frame_rate.unwrap_or(30.0)
    }

    /// The `seqinfo.ini` text of this description under the name `name` (the keys it has; a copy
    /// of a sequence renamed, as `tnt synth occlude` writes it).
    pub fn to_ini(&self, name: &str) -> String {
        let mut ini = format!(
            "[Sequence]\nname={name}\nimDir={}\nseqLength={}\nimExt={}\n",
            self.im_dir, self.seq_length, self.im_ext
        );
        if let Some(r) = self.frame_rate {
            ini.push_str(&format!("frameRate={r}\n"));
        }
        if let (Some(w), Some(h)) = (self.im_width, self.im_height) {
            ini.push_str(&format!("imWidth={w}\nimHeight={h}\n"));
        }
        ini
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_mot17_style() {
        let s = b"[Sequence]\nname=MOT17-02-FRCNN\nimDir=img1\nframeRate=30\nseqLength=600\nimWidth=1920\nimHeight=1080\nimExt=.jpg\n";
        let i = SeqInfo::parse(s, Path::new("x/seqinfo.ini"), "x").unwrap();
        assert_eq!(i.name, "MOT17-02-FRCNN");
        assert_eq!(i.seq_length, 600);
        assert_eq!(i.image_size().unwrap(), (1920, 1080));
        assert_eq!(i.frame_size_mismatch((1920, 1080)), None);
        let why = i.frame_size_mismatch((640, 480)).unwrap();
        assert!(
            why.starts_with("the frame is 640x480, but x/seqinfo.ini gives imWidth=1920"),
            "{why}"
        );
    }

    #[test]
    fn to_ini_reads_back_as_the_same_description_renamed() {
        let s = b"[Sequence]\nname=MOT17-02-FRCNN\nimDir=img1\nframeRate=30\nseqLength=600\nimWidth=1920\nimHeight=1080\nimExt=.jpg\n";
        let p = Path::new("x/seqinfo.ini");
        let i = SeqInfo::parse(s, p, "x").unwrap();
        let back = SeqInfo::parse(i.to_ini("copy").as_bytes(), p, "x").unwrap();
        assert_eq!(
            back,
            SeqInfo {
                name: "copy".into(),
                ..i
            }
        );
        // Without a frame rate or image size, none is written.
        let bare = SeqInfo::parse(b"seqLength=7\n", p, "x").unwrap();
        let ini = bare.to_ini("x");
        assert!(
            !ini.contains("frameRate") && !ini.contains("imWidth"),
            "{ini}"
        );
        assert_eq!(SeqInfo::parse(ini.as_bytes(), p, "x").unwrap(), bare);
    }

    #[test]
    fn missing_and_bad_keys() {
        let e =
            SeqInfo::parse(b"[Sequence]\nname=a\n", Path::new("s/seqinfo.ini"), "a").unwrap_err();
        assert!(e.to_string().contains("seqLength"), "{e}");
        assert!(e.to_string().contains("s/seqinfo.ini"), "{e}");
        let e = SeqInfo::parse(b"seqLength=abc\n", Path::new("p"), "a").unwrap_err();
        assert!(e.to_string().contains("not a number"), "{e}");
        let e = SeqInfo::parse(b"seqLength=0\n", Path::new("p"), "a").unwrap_err();
        assert!(e.to_string().contains(">= 1"), "{e}");
        let e = SeqInfo::parse(b"name=a\nseqLength=20000001\n", Path::new("p"), "a").unwrap_err();
        assert!(
            e.to_string()
                .contains("line 2: seqLength=20000001 is more than"),
            "{e}"
        );
        let i = SeqInfo::parse(b"seqLength=5\n", Path::new("p"), "a").unwrap();
        assert!(i.image_size().unwrap_err().to_string().contains("imWidth"));
        let e = SeqInfo::parse(
            b"[Sequence]\nseqLength=5\nname=a\nSEQLENGTH=6\n",
            Path::new("p"),
            "a",
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("line 4: `SEQLENGTH` is given twice (first on line 2)"),
            "{e}"
        );
        // A byte-order mark before the first line is not part of the text.
        let i = SeqInfo::parse(
            b"\xEF\xBB\xBF[Sequence]\nseqLength=5\n",
            Path::new("p"),
            "a",
        )
        .unwrap();
        assert_eq!(i.seq_length, 5);
    }
}
