//! `tnt synth`: sequences generated from real ones. `moving-camera` makes a moving-camera version
//! of a sequence with images: a virtual camera pans, zooms, shakes and tilts across every frame (a
//! known transform per frame, by seed and speed); frames are resampled through it and ground truth
//! and every detection file carried by it. `occlude` makes copies of sequences with ground truth
//! in which each person loses their detections over random runs of frames, as if hidden.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use rayon::prelude::*;
use tnt_geom::synth::{camera_path, clip_visible, warp_box, warp_image, VirtualCamera};
use tnt_geom::Mat3;
use tnt_mot::{BBox, SeqDir};

/// `tnt synth` subcommands.
#[derive(Subcommand, Debug)]
pub enum SynthCmd {
    /// Turn a sequence with images into a moving-camera version of itself.
    MovingCamera(MovingCameraArgs),
    /// Copies of sequences in which every gt person loses their detections over random runs of
    /// frames, as if hidden (the copies `tnt tune --occlude` tracks, as MOTChallenge folders).
    Occlude(OccludeArgs),
}

/// How occluded copies hide people (shared by `tnt synth occlude` and `tnt tune --occlude`).
#[derive(Args, Debug, Clone)]
pub struct OcclusionArgs {
    /// Mean number of hidden runs per 100 frames of a person's span (first to last detected
    /// frame), 0 to 100.
    #[arg(long, default_value_t = 1.0, value_parser = parse_rate, allow_negative_numbers = true)]
    pub occlude_rate: f64,
    /// Shortest and longest hidden run, in frames (A..B).
    #[arg(long, default_value = "5..40", value_parser = parse_runs)]
    pub occlude_frames: (u32, u32),
    /// Seed of the runs (each copy of each sequence draws its own from it).
    #[arg(long, default_value_t = 0)]
    pub occlude_seed: u64,
}

impl OcclusionArgs {
    /// The settings as `tnt_mot::occlude` takes them.
    pub fn occlusion(&self) -> tnt_mot::occlude::Occlusion {
        tnt_mot::occlude::Occlusion {
            rate: self.occlude_rate,
            frames: self.occlude_frames,
        }
    }

    /// `n` occluded copies of the detections in `seq`'s `det` file, hiding the people of `gt`;
    /// returns the detections read and the copies.
    pub fn copies_of(
        &self,
        seq: &SeqDir,
        gt: &[tnt_mot::GtRecord],
        det: &Path,
        n: usize,
    ) -> Result<(Vec<tnt_mot::Detection>, Vec<Vec<tnt_mot::Detection>>)> {
        let path = seq.dir.join(det);
        let dets = tnt_mot::records::load_detections(&path, Some(seq.info.seq_length))?;
        let occ = self.occlusion();
        let copies = tnt_mot::occlude::copies(&dets, gt, &occ, self.occlude_seed, seq.name(), n);
        Ok((dets, copies))
    }
}

/// Parses `--occlude-rate`: runs per 100 frames, from 0 to 100 (one run per frame).
fn parse_rate(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if (0.0..=100.0).contains(&v) => Ok(v),
        _ => Err(format!(
            "expected a number from 0 to 100 (runs per 100 frames), got `{s}`"
        )),
    }
}

/// Parses `--occlude-frames` `A..B` (1 <= A <= B).
fn parse_runs(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("expected A..B, two whole numbers with 1 <= A <= B, got `{s}`");
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let a: u32 = a.trim().parse().map_err(|_| bad())?;
    let b: u32 = b.trim().parse().map_err(|_| bad())?;
    if a == 0 || a > b {
        return Err(bad());
    }
    Ok((a, b))
}

/// Arguments of `tnt synth occlude`.
#[derive(Args, Debug)]
#[command(after_help = "\
Example:
  tnt synth occlude ../shared/data/MOT17/train --out data/occluded --copies 6

Writes <out>/<SEQ>-occ<k>/ for k = 1..=--copies: seqinfo.ini (its name changed), gt/gt.txt as it
was, and the --det file with the hidden detections left out. Each detection is matched one to one
to the gt targets of its frame (pedestrians marked consider, IoU >= 0.5); every matched person then
draws a Poisson number of runs (--occlude-rate per 100 frames of their span), each of a length
uniform in --occlude-frames, and loses their matched detections inside them. False positives and
detections of other classes are kept. Frame images are not copied: the copies are location only.
The same inputs and seed give the same files.")]
pub struct OccludeArgs {
    /// Benchmark roots or sequence folders with gt/gt.txt (one or more).
    #[arg(required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Only these sequences, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub seqs: Option<Vec<String>>,
    /// Output folder (each copy is written into a subfolder).
    #[arg(long)]
    pub out: PathBuf,
    /// Detection file, relative to each sequence folder.
    #[arg(long, default_value = "det/det.txt")]
    pub det: PathBuf,
    /// Copies per sequence.
    #[arg(long, default_value_t = 6, value_parser = crate::at_least::<usize>(1))]
    pub copies: usize,
    /// How the runs are drawn.
    #[command(flatten)]
    pub occlusion: OcclusionArgs,
}

/// Arguments of `tnt synth moving-camera`.
#[derive(Args, Debug)]
#[command(after_help = "\
Example:
  tnt synth moving-camera ../shared/data/MOT15/train/PETS09-S2L1 --out data/synth --speed 4

Writes <out>/<NAME>/ (default NAME: <SEQ>-cam<speed>) with img1/, seqinfo.ini, gt/gt.txt, every
det/*.txt, and camera.txt: per frame, the 3x3 transform from source to output pixels (row order).
Boxes are the axis-aligned hull of their warped corners, clipped to the frame; a box with less than
30% of itself in view is dropped.")]
pub struct MovingCameraArgs {
    /// The source sequence folder (needs img1/ and seqinfo.ini).
    pub input: PathBuf,
    /// Output folder (the sequence is written into a subfolder).
    #[arg(long)]
    pub out: PathBuf,
    /// Pan speed in output pixels per frame.
    #[arg(long, default_value_t = 4.0)]
    pub speed: f64,
    /// Seed of the camera path (phases and shake).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Mean zoom (> 1).
    #[arg(long, default_value_t = 1.5)]
    pub zoom: f64,
    /// Name of the generated sequence.
    #[arg(long)]
    pub name: Option<String>,
    /// JPEG quality of the frames (1-100).
    #[arg(long, default_value_t = 92, value_parser = clap::value_parser!(u8).range(1..=100))]
    pub quality: u8,
}

/// Runs a `tnt synth` subcommand.
pub fn run(c: SynthCmd) -> Result<()> {
    match c {
        SynthCmd::MovingCamera(a) => moving_camera(a),
        SynthCmd::Occlude(a) => occlude(a),
    }
}

/// `tnt synth occlude`: writes each sequence's occluded copies.
fn occlude(a: OccludeArgs) -> Result<()> {
    let mut seqs: Vec<SeqDir> = Vec::new();
    for root in &a.data {
        seqs.extend(tnt_mot::discover(root, a.seqs.as_deref())?);
    }
    if seqs.is_empty() {
        bail!("no sequences found");
    }
    for seq in &seqs {
        // The gt file is read once: parsed here, and copied into every copy as it was.
        let gt_path = seq.gt_path();
        let gt_text = tnt_mot::records::read_file(&gt_path)
            .context("tnt synth occlude hides the people of gt/gt.txt")?;
        let layout = tnt_mot::records::detect_gt_layout(&gt_text);
        let len = Some(seq.info.seq_length);
        let gt = tnt_mot::records::parse_gt(&gt_text, &gt_path, layout, len)?;
        let (dets, copies) = a.occlusion.copies_of(seq, &gt, &a.det, a.copies)?;
        for (k, kept) in copies.iter().enumerate() {
            let name = format!("{}-occ{}", seq.name(), k + 1);
            let final_dir = a.out.join(&name);
            let tmp = a.out.join(format!(".{name}.{}.tmp", std::process::id()));
            if tmp.exists() {
                std::fs::remove_dir_all(&tmp)?;
            }
            let mut det_text = String::with_capacity(kept.len() * 48);
            for d in kept {
                use std::fmt::Write as _;
                let b = d.bbox;
                let _ = writeln!(
                    det_text,
                    "{},-1,{},{},{},{},{},-1,-1,-1",
                    d.frame, b.x, b.y, b.w, b.h, d.score
                );
            }
            // A `.gz` --det is written gzipped, so the copy reads as its sequence does.
            let write = |rel: &Path, bytes: &[u8]| -> Result<()> {
                let p = tmp.join(rel);
                if let Some(dir) = p.parent() {
                    tnt_mot::records::create_dir(dir)?;
                }
                Ok(tnt_mot::records::write_atomic_named(&p, bytes)?)
            };
            write(Path::new("seqinfo.ini"), seq.info.to_ini(&name).as_bytes())?;
            write(Path::new("gt/gt.txt"), &gt_text)?;
            write(&a.det, det_text.as_bytes())?;
            if final_dir.exists() {
                std::fs::remove_dir_all(&final_dir)
                    .with_context(|| format!("replacing {}", final_dir.display()))?;
            }
            std::fs::rename(&tmp, &final_dir)
                .with_context(|| format!("moving into {}", final_dir.display()))?;
        }
        let kept: usize = copies.iter().map(Vec::len).sum();
        println!(
            "{}: wrote {} copies to {} (they keep {:.1}% of its {} detections)",
            seq.name(),
            a.copies,
            a.out.display(),
            100.0 * kept as f64 / (dets.len() * a.copies).max(1) as f64,
            dets.len()
        );
    }
    Ok(())
}

/// Carries every box row of a MOT text file through the per-frame transforms.
fn warp_rows(path: &Path, text: &str, path_m: &[Mat3], size: (f64, f64)) -> Result<String> {
    let mut out = String::with_capacity(text.len());
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let cols: Vec<&str> = line.split(',').map(str::trim).collect();
        let num = |i: usize| -> Result<f64> {
            cols.get(i)
                .and_then(|v| v.parse::<f64>().ok())
                .with_context(|| {
                    format!(
                        "{}:{}: expected a number in column {} (frame,id,x,y,w,h,...), got `{line}`",
                        path.display(),
                        ln + 1,
                        i + 1
                    )
                })
        };
        let frame = num(0)?;
        let b = BBox::new(num(2)?, num(3)?, num(4)?, num(5)?);
        let f = frame as usize;
        if frame < 1.0 || f > path_m.len() {
            bail!(
                "{}:{}: frame {frame} outside 1..={}",
                path.display(),
                ln + 1,
                path_m.len()
            );
        }
        let Some(w) = warp_box(&path_m[f - 1], &b) else {
            continue;
        };
        let Some(c) = clip_visible(&w, size.0, size.1, 0.3) else {
            continue;
        };
        let rest = cols[6..].join(",");
        out.push_str(&format!(
            "{},{},{:.2},{:.2},{:.2},{:.2}{}{}\n",
            cols[0],
            cols[1],
            c.x,
            c.y,
            c.w,
            c.h,
            if rest.is_empty() { "" } else { "," },
            rest
        ));
    }
    Ok(out)
}

fn moving_camera(a: MovingCameraArgs) -> Result<()> {
    let seq = SeqDir::open(&a.input)?;
    if !tnt_reid::has_images(&seq) {
        bail!(
            "{}: no frame images (img1/000001{})",
            a.input.display(),
            seq.info.im_ext
        );
    }
    // Written so that NaN fails too.
    if !(a.zoom > 1.0 && a.zoom.is_finite() && a.speed >= 0.0 && a.speed.is_finite()) {
        bail!(
            "--zoom {} --speed {}: --zoom must be a finite number above 1 and --speed a finite \
             number >= 0",
            a.zoom,
            a.speed
        );
    }
    let (w, h) = seq.info.image_size()?;
    let len = seq.info.seq_length as usize;
    let cam = VirtualCamera {
        speed: a.speed,
        zoom: a.zoom,
        seed: a.seed,
        ..Default::default()
    };
    let path_m = camera_path(w as f64, h as f64, len, &cam);
    let name = a
        .name
        .clone()
        .unwrap_or_else(|| format!("{}-cam{}", seq.name(), a.speed));
    let final_dir = a.out.join(&name);
    let tmp = a.out.join(format!(".{name}.{}.tmp", std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp)?;
    }
    tnt_mot::records::create_dir(&tmp.join("img1"))?;
    let bar = crate::report::progress(
        len as u64,
        "{bar:30} {pos}/{len} frames warped {per_sec} {eta}",
    );
    (1..=len).into_par_iter().try_for_each(|f| -> Result<()> {
        let src = seq.image_path(f as u32);
        let img = image::open(&src)
            .with_context(|| format!("{}: cannot read frame", src.display()))?
            .to_rgb8();
        if (img.width(), img.height()) != (w, h) {
            bail!(
                "{}: {}x{} but seqinfo.ini says {w}x{h}",
                src.display(),
                img.width(),
                img.height()
            );
        }
        let out = warp_image(img.as_raw(), w as usize, h as usize, &path_m[f - 1]);
        let dst = tmp.join("img1").join(format!("{f:06}.jpg"));
        let file =
            std::fs::File::create(&dst).with_context(|| format!("creating {}", dst.display()))?;
        let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(
            std::io::BufWriter::new(file),
            a.quality,
        );
        enc.encode(&out, w, h, image::ExtendedColorType::Rgb8)
            .with_context(|| format!("writing {}", dst.display()))?;
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    let size = (w as f64, h as f64);
    let mut files: Vec<PathBuf> = vec![PathBuf::from("gt/gt.txt")];
    if let Ok(rd) = std::fs::read_dir(seq.dir.join("det")) {
        let mut dets: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "txt"))
            .filter_map(|p| p.file_name().map(|n| PathBuf::from("det").join(n)))
            .collect();
        dets.sort();
        files.extend(dets);
    }
    for rel in &files {
        let src = seq.dir.join(rel);
        let Ok(text) = std::fs::read_to_string(&src) else {
            continue;
        };
        let warped = warp_rows(&src, &text, &path_m, size)?;
        tnt_mot::records::write_atomic(&tmp.join(rel), warped.as_bytes())?;
    }
    let ini = format!(
        "[Sequence]\nname={name}\nimDir=img1\nframeRate={}\nseqLength={len}\nimWidth={w}\nimHeight={h}\nimExt=.jpg\n",
        seq.info.fps()
    );
    tnt_mot::records::write_atomic(&tmp.join("seqinfo.ini"), ini.as_bytes())?;
    let mut cam_txt = String::from("# frame, M (source to output pixels, 3x3 row order)\n");
    for (i, m) in path_m.iter().enumerate() {
        let v: Vec<String> = (0..3)
            .flat_map(|r| (0..3).map(move |c| (r, c)))
            .map(|(r, c)| format!("{:.12e}", m[(r, c)]))
            .collect();
        cam_txt.push_str(&format!("{},{}\n", i + 1, v.join(",")));
    }
    tnt_mot::records::write_atomic(&tmp.join("camera.txt"), cam_txt.as_bytes())?;
    if final_dir.exists() {
        std::fs::remove_dir_all(&final_dir)
            .with_context(|| format!("replacing {}", final_dir.display()))?;
    }
    std::fs::rename(&tmp, &final_dir)
        .with_context(|| format!("moving into {}", final_dir.display()))?;
    println!(
        "wrote {} ({len} frames, speed {} px/frame, zoom {}, seed {})",
        final_dir.display(),
        a.speed,
        a.zoom,
        a.seed
    );
    Ok(())
}

/// Reads a generated sequence's `camera.txt`: per frame (1, 2, ...), the 3x3 source-to-output transform.
pub(crate) fn read_camera_txt(path: &Path) -> Result<Vec<Mat3>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut out = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = line
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .with_context(|| format!("{}:{}: expected numbers", path.display(), ln + 1))?;
        if v.len() != 10 || v[0] as usize != out.len() + 1 {
            bail!(
                "{}:{}: expected `frame,m11,...,m33` for frame {}, got {} fields",
                path.display(),
                ln + 1,
                out.len() + 1,
                v.len()
            );
        }
        out.push(Mat3::from_row_slice(&v[1..]));
    }
    Ok(out)
}
