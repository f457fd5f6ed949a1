//! `tnt render`: a tracker's result drawn on a sequence's frames: one colour per identity, its
//! number, a trail of its recent positions and optionally the ground truth, written as JPEG frames
//! or, through the `ffmpeg` binary, as an MP4 video.

use std::collections::HashMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{bail, Context, Result};
use clap::Args;
use rayon::prelude::*;
use tnt_mot::records::{load_gt, load_tracks, TrackRecord};
use tnt_mot::{BBox, FrameSel, SeqDir};

/// Arguments of `tnt render`.
#[derive(Args, Debug)]
#[command(after_help = "\
Examples:
  tnt track ../shared/data/MOT15/train/PETS09-S2L1 --out out/pets
  tnt render ../shared/data/MOT15/train/PETS09-S2L1 --tracker out/pets --gt --out out/pets-frames
  tnt render ../shared/data/MOT15/train/PETS09-S2L1 --tracker out/pets --out out/pets.mp4

Each identity gets its own colour (the same in every frame), its number above the box and a trail
of its box's bottom centre over the last --trail frames. --gt adds the ground-truth boxes as thin
white outlines. A sequence without frame images is drawn on a dark canvas of its seqinfo.ini size.
An --out ending in .mp4 (or .mkv, .mov, .avi, .m4v) is encoded by the `ffmpeg` binary (H.264, the sequence's
frame rate); any other --out is a new folder of JPEG frames named like img1/.")]
pub struct RenderArgs {
    /// The sequence folder (seqinfo.ini, and img1/ when it has frames).
    pub sequence: PathBuf,
    /// The tracker's result: a MOTChallenge file, or a folder holding `<SEQ>.txt`.
    #[arg(long)]
    pub tracker: PathBuf,
    /// Also draw the sequence's ground truth (gt/gt.txt).
    #[arg(long)]
    pub gt: bool,
    /// Frames to draw: all, first-half, second-half, or A..B (inclusive, in the sequence's numbering).
    #[arg(long, default_value = "all", value_parser = FrameSel::parse)]
    pub frames: FrameSel,
    /// A new folder for JPEG frames, or a video file (.mp4, .mkv, .mov, .avi, .m4v).
    #[arg(long)]
    pub out: PathBuf,
    /// Frames of trail behind each identity (0 = none).
    #[arg(long, default_value_t = 30)]
    pub trail: u32,
    /// JPEG quality of written frames (1-100).
    #[arg(long, default_value_t = 90, value_parser = clap::value_parser!(u8).range(1..=100))]
    pub quality: u8,
}

/// An RGB canvas.
struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = 3 * (y as usize * self.w + x as usize);
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }

    fn fill(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        for y in y0.max(0)..y1.min(self.h as i64) {
            for x in x0.max(0)..x1.min(self.w as i64) {
                self.put(x, y, c);
            }
        }
    }

    /// The outline of `b`, `t` pixels thick (inside the box).
    fn rect(&mut self, b: &BBox, t: i64, c: [u8; 3]) {
        let (x0, y0) = (b.x.round() as i64, b.y.round() as i64);
        let (x1, y1) = ((b.x + b.w).round() as i64, (b.y + b.h).round() as i64);
        self.fill(x0, y0, x1, y0 + t, c);
        self.fill(x0, y1 - t, x1, y1, c);
        self.fill(x0, y0, x0 + t, y1, c);
        self.fill(x1 - t, y0, x1, y1, c);
    }

    /// `n` in a 3x5 digit font scaled by `s`, on a black label whose bottom-left corner is (x, y).
    fn number(&mut self, n: i64, x: i64, y: i64, s: i64, c: [u8; 3]) {
        let text = n.to_string();
        let (cw, ch) = (4 * s, 5 * s);
        let top = (y - ch - 2 * s).max(0);
        self.fill(
            x,
            top,
            x + cw * text.len() as i64 + s,
            top + ch + 2 * s,
            [0, 0, 0],
        );
        for (k, d) in text.bytes().enumerate() {
            let Some(rows) = d.checked_sub(b'0').and_then(|i| DIGITS.get(i as usize)) else {
                continue;
            };
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..3 {
                    if bits >> (2 - col) & 1 == 1 {
                        let px = x + s + k as i64 * cw + col * s;
                        let py = top + s + r as i64 * s;
                        self.fill(px, py, px + s, py + s, c);
                    }
                }
            }
        }
    }
}

/// Rows of the digits 0-9, three bits each (left bit first).
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

/// A bright colour per identity: hues spread by the golden ratio.
pub fn id_colour(id: i64) -> [u8; 3] {
    let h = (id.unsigned_abs() as f64 * 0.618_033_988_75).fract() * 6.0;
    let (s, v) = (0.85, 1.0);
    let f = h.fract();
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    let (r, g, b) = match h as u32 {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    [(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8]
}

fn tracker_file(tracker: &Path, seq: &SeqDir) -> PathBuf {
    if tracker.is_dir() {
        tracker.join(format!("{}.txt", seq.name()))
    } else {
        tracker.to_path_buf()
    }
}

/// Where the frames go: JPEG files in the folder `tmp`, or into `ffmpeg` writing the file `tmp`;
/// `tmp` becomes `out` once everything is written.
struct Sink {
    tmp: PathBuf,
    out: PathBuf,
    ffmpeg: Option<std::process::Child>,
}

/// The containers `tnt render` writes H.264 into.
const VIDEO_EXTS: [&str; 5] = ["mp4", "mkv", "mov", "avi", "m4v"];

fn is_video(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| VIDEO_EXTS.contains(&e.to_ascii_lowercase().as_str()))
}

fn open_sink(out: &Path, w: usize, h: usize, fps: f64) -> Result<Sink> {
    if !is_video(out) && crate::cmd_import::is_video(out) {
        bail!(
            "{}: tnt render writes H.264 video as .{}; or give --out a folder for JPEG frames",
            out.display(),
            VIDEO_EXTS.join(", .")
        );
    }
    let parent = tnt_mot::records::folder_of(out);
    tnt_mot::records::create_dir(parent)?;
    let name = out
        .file_name()
        .context("--out needs a file or folder name")?
        .to_string_lossy()
        .into_owned();
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    if is_video(out) {
        let tmp = tmp.with_extension(out.extension().unwrap_or_default());
        let child = Command::new("ffmpeg")
            .args(["-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24"])
            .args(["-s", &format!("{w}x{h}"), "-r", &format!("{fps}"), "-i", "-"])
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264"])
            .args(["-pix_fmt", "yuv420p"])
            .arg(&tmp)
            .stdin(Stdio::piped())
            .spawn()
            .map_err(|e| {
                anyhow::anyhow!(
                    "cannot run `ffmpeg` for {} ({e}); install ffmpeg, or give --out a folder for JPEG frames",
                    out.display()
                )
            })?;
        return Ok(Sink {
            tmp,
            out: out.to_path_buf(),
            ffmpeg: Some(child),
        });
    }
    if out.exists() {
        bail!(
            "{} already exists; --out must name a new folder (or a video file such as .mp4)",
            out.display()
        );
    }
    tnt_mot::records::create_dir(&tmp)?;
    Ok(Sink {
        tmp,
        out: out.to_path_buf(),
        ffmpeg: None,
    })
}

/// Runs `tnt render`.
pub fn run(a: RenderArgs) -> Result<()> {
    let seqs = tnt_mot::discover(&a.sequence, None)?;
    let [seq] = seqs.as_slice() else {
        bail!(
            "{}: give one sequence folder, not a benchmark root ({} sequences)",
            a.sequence.display(),
            seqs.len()
        );
    };
    let len = seq.info.seq_length;
    let (first, last) = a.frames.resolve(len)?;
    let path = tracker_file(&a.tracker, seq);
    let tracks = load_tracks(&path, Some(len))?;
    let gt = if a.gt {
        load_gt(&seq.gt_path(), None, Some(len))?.0
    } else {
        Vec::new()
    };
    let images = tnt_reid::has_images(seq);
    let (w, h) = match seq.info.image_size() {
        Ok((w, h)) => (w as usize, h as usize),
        Err(e) if images => {
            let (w, h, _) = tnt_reid::decode(&seq.image_path(first))?;
            tracing::debug!("{e}; size taken from the first frame");
            (w as usize, h as usize)
        }
        Err(e) => return Err(e.into()),
    };
    // Records by frame, and every identity's bottom centres in frame order (for trails).
    let mut by_frame: Vec<Vec<&TrackRecord>> = vec![Vec::new(); len as usize + 1];
    let mut paths: HashMap<i64, Vec<(u32, [f64; 2])>> = HashMap::new();
    for r in &tracks {
        by_frame[r.frame as usize].push(r);
        paths
            .entry(r.id)
            .or_default()
            .push((r.frame, [r.bbox.x + r.bbox.w / 2.0, r.bbox.y + r.bbox.h]));
    }
    for p in paths.values_mut() {
        p.sort_by_key(|e| e.0);
    }
    let mut gt_by_frame: Vec<Vec<BBox>> = vec![Vec::new(); len as usize + 1];
    for g in gt.iter().filter(|g| g.consider()) {
        gt_by_frame[g.frame as usize].push(g.bbox);
    }
    let scale = ((h as i64) / 300).max(2);
    let draw = |f: u32| -> Result<Canvas> {
        let mut c = if images {
            let (iw, ih, px) = tnt_reid::decode(&seq.image_path(f))?;
            if (iw as usize, ih as usize) != (w, h) {
                bail!(
                    "{}: {iw}x{ih}, expected {w}x{h} like the sequence",
                    seq.image_path(f).display()
                );
            }
            Canvas { w, h, px }
        } else {
            Canvas {
                w,
                h,
                px: vec![40; 3 * w * h],
            }
        };
        for b in &gt_by_frame[f as usize] {
            c.rect(b, 1, [255, 255, 255]);
        }
        for r in &by_frame[f as usize] {
            let col = id_colour(r.id);
            if a.trail > 0 {
                let p = &paths[&r.id];
                let lo = p.partition_point(|e| e.0 + a.trail <= f);
                let hi = p.partition_point(|e| e.0 <= f);
                for e in &p[lo..hi] {
                    let (x, y) = (e.1[0].round() as i64, e.1[1].round() as i64);
                    c.fill(x - 1, y - 1, x + 2, y + 2, col);
                }
            }
            c.rect(&r.bbox, scale.min(3), col);
            c.number(
                r.id,
                r.bbox.x.round() as i64,
                r.bbox.y.round() as i64,
                scale,
                col,
            );
        }
        c.number(i64::from(f), 4, 6 * scale + 4, scale, [255, 255, 255]);
        Ok(c)
    };
    let mut sink = open_sink(&a.out, w, h, seq.info.fps())?;
    let bar = crate::report::progress(
        u64::from(last + 1 - first),
        "{bar:30} {pos}/{len} frames drawn {per_sec} {eta}",
    );
    let result = (|| -> Result<()> {
        for start in (first..=last).step_by(32) {
            let chunk: Vec<u32> = (start..=last.min(start + 31)).collect();
            let canvases: Vec<Canvas> =
                chunk.par_iter().map(|&f| draw(f)).collect::<Result<_>>()?;
            match &mut sink.ffmpeg {
                None => {
                    let tmp = &sink.tmp;
                    chunk
                        .par_iter()
                        .zip(&canvases)
                        .try_for_each(|(f, c)| -> Result<()> {
                            let p = tmp.join(format!("{f:06}.jpg"));
                            let file = std::fs::File::create(&p)
                                .with_context(|| format!("writing {}", p.display()))?;
                            let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(
                                std::io::BufWriter::new(file),
                                a.quality,
                            );
                            enc.encode(&c.px, w as u32, h as u32, image::ExtendedColorType::Rgb8)
                                .with_context(|| format!("writing {}", p.display()))?;
                            Ok(())
                        })?;
                }
                Some(child) => {
                    let stdin = child.stdin.as_mut().context("ffmpeg's input closed")?;
                    for c in &canvases {
                        stdin
                            .write_all(&c.px)
                            .context("ffmpeg stopped reading frames")?;
                    }
                }
            }
            bar.inc(chunk.len() as u64);
        }
        Ok(())
    })();
    bar.finish_and_clear();
    let Sink { tmp, out, ffmpeg } = sink;
    let result = match ffmpeg {
        Some(mut child) => {
            drop(child.stdin.take());
            let status = child.wait().context("waiting for ffmpeg");
            result.and(status.and_then(|s| {
                if s.success() {
                    Ok(())
                } else {
                    Err(anyhow::anyhow!(
                        "ffmpeg failed ({s}) writing {}",
                        out.display()
                    ))
                }
            }))
        }
        None => result,
    };
    if let Err(e) = result {
        let _ = if tmp.is_dir() {
            std::fs::remove_dir_all(&tmp)
        } else {
            std::fs::remove_file(&tmp)
        };
        return Err(e);
    }
    std::fs::rename(&tmp, &out)
        .with_context(|| format!("moving {} to {}", tmp.display(), out.display()))?;
    eprintln!(
        "wrote {} frames ({first}-{last}) to {}",
        last + 1 - first,
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identities_get_distinct_stable_colours() {
        assert_eq!(id_colour(7), id_colour(7));
        let c: std::collections::HashSet<[u8; 3]> = (1..=20).map(id_colour).collect();
        assert_eq!(c.len(), 20);
    }

    #[test]
    fn boxes_and_numbers_land_where_drawn() {
        let mut c = Canvas {
            w: 40,
            h: 30,
            px: vec![0; 3 * 40 * 30],
        };
        c.rect(&BBox::new(10.0, 5.0, 10.0, 10.0), 1, [255, 0, 0]);
        let at = |c: &Canvas, x: usize, y: usize| c.px[3 * (y * 40 + x)];
        assert_eq!(at(&c, 10, 5), 255);
        assert_eq!(at(&c, 19, 14), 255);
        assert_eq!(at(&c, 15, 10), 0, "the inside stays untouched");
        // "1" at scale 1: the top row of a 1 is its middle bit.
        c.number(1, 0, 29, 1, [0, 255, 0]);
        let g = |x: usize, y: usize| c.px[3 * (y * 40 + x) + 1];
        assert_eq!((g(1, 23), g(2, 23), g(3, 23)), (0, 255, 0));
        // Drawing off the canvas is clipped, not a panic.
        c.rect(&BBox::new(-50.0, -50.0, 500.0, 500.0), 2, [1, 1, 1]);
    }
}
