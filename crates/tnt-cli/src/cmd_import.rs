//! `tnt import`: a MOTChallenge sequence folder (img1/, seqinfo.ini, det/det.txt) made from a
//! video, its frames decoded by the `ffmpeg` binary, so that `tnt track`, `tnt embed` and
//! `tnt render` work on a user's own footage and detections.

use std::io::{BufRead as _, Read as _};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{bail, Context, Result};
use clap::Args;

/// Arguments of `tnt import`.
#[derive(Args, Debug)]
#[command(after_help = "\
Examples:
  tnt import street.mp4 --det street-dets.txt --out seqs/street
  tnt track seqs/street --out out/street
  tnt render seqs/street --tracker out/street --out out/street.mp4

Every decoded frame of the video's first video stream becomes img1/000001.jpg, 000002.jpg, ...
(no frame dropped or repeated, as OpenCV's reader returns them, so detections made from the video
line up). seqinfo.ini gets the frame count, the image size and the frame rate (the video's, or
--fps). --det copies a MOTChallenge detection file (frame,id,x,y,w,h,score,...) into det/det.txt
after checking every line and that no frame lies past the video's end. The folder is assembled
under a temporary name and renamed when complete. Needs the `ffmpeg` binary on PATH.")]
pub struct ImportArgs {
    /// The video file (anything ffmpeg reads: .mp4, .mkv, .avi, .mov, ...).
    pub video: PathBuf,
    /// The sequence folder to create (it must not exist yet).
    #[arg(long)]
    pub out: PathBuf,
    /// A MOTChallenge detection file for the video, copied to det/det.txt.
    #[arg(long)]
    pub det: Option<PathBuf>,
    /// The sequence name in seqinfo.ini (default: the --out folder's name).
    #[arg(long)]
    pub name: Option<String>,
    /// Frame rate for seqinfo.ini, in place of the video's own.
    #[arg(long, value_parser = parse_fps)]
    pub fps: Option<f64>,
    /// Write lossless PNG frames instead of JPEG (larger, exact pixels).
    #[arg(long)]
    pub png: bool,
}

/// Parses `--fps`: a finite number above 0.
fn parse_fps(s: &str) -> std::result::Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v > 0.0)
        .ok_or_else(|| format!("expected a frame rate above 0, got `{s}`"))
}

/// The frame rate in ffmpeg's description of a video stream (`..., 25 fps, 25 tbr, ...`), else
/// its `tbr`.
fn stream_fps(log: &str) -> Option<f64> {
    let line = log.lines().find(|l| l.contains("Video:"))?;
    let field = |unit: &str| {
        line.split(',').find_map(|f| {
            let v = f.trim().strip_suffix(unit)?.trim();
            let v = match v.strip_suffix('k') {
                Some(k) => k.parse::<f64>().ok()? * 1000.0,
                None => v.parse::<f64>().ok()?,
            };
            (v.is_finite() && v > 0.0).then_some(v)
        })
    };
    field(" fps").or_else(|| field(" tbr"))
}

/// Runs `ffmpeg` to write every frame of `video` into `img1` as `%06d.<ext>`; returns its log.
/// An ffmpeg older than 5.1 lacks `-fps_mode` and is asked with its older `-vsync` instead.
fn decode_frames(video: &Path, img1: &Path, ext: &str) -> Result<String> {
    match run_ffmpeg(video, img1, ext, "-fps_mode") {
        Err(e) if e.to_string().contains("fps_mode") => run_ffmpeg(video, img1, ext, "-vsync"),
        r => r,
    }
}

/// One `ffmpeg` run of [`decode_frames`], with `sync` (`-fps_mode` or `-vsync`) passthrough.
fn run_ffmpeg(video: &Path, img1: &Path, ext: &str, sync: &str) -> Result<String> {
    let mut cmd = Command::new("ffmpeg");
    cmd.args(["-hide_banner", "-nostdin", "-nostats", "-loglevel", "info"])
        .arg("-i")
        .arg(video)
        .args(["-map", "0:v:0", sync, "passthrough", "-start_number", "1"]);
    if ext == "jpg" {
        cmd.args(["-q:v", "2"]);
    }
    cmd.args(["-progress", "pipe:1"])
        .arg(img1.join(format!("%06d.{ext}")))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = cmd.spawn().map_err(|e| {
        anyhow::anyhow!(
            "cannot run `ffmpeg` to decode {} ({e}); install ffmpeg (it must be on PATH)",
            video.display()
        )
    })?;
    // ffmpeg's log on stderr is read on its own thread, so neither pipe fills and stalls it.
    let mut stderr = child.stderr.take().context("ffmpeg's log pipe")?;
    let log = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });
    let bar = crate::report::progress(0, "{spinner} {pos} frames decoded {per_sec}");
    if let Some(out) = child.stdout.take() {
        for line in std::io::BufReader::new(out).lines().map_while(|l| l.ok()) {
            if let Some(n) = line
                .strip_prefix("frame=")
                .and_then(|n| n.trim().parse().ok())
            {
                bar.set_position(n);
            }
        }
    }
    bar.finish_and_clear();
    let status = child.wait().context("waiting for ffmpeg")?;
    let log = log.join().unwrap_or_default();
    if !status.success() {
        let lines: Vec<&str> = log.lines().collect();
        bail!(
            "ffmpeg could not decode {} ({status}): {}",
            video.display(),
            lines[lines.len().saturating_sub(3)..].join(" / ")
        );
    }
    Ok(log)
}

/// The number of frames written as `000001.<ext>`, `000002.<ext>`, ... in `img1`, checking that
/// they run without a hole.
fn count_frames(img1: &Path, ext: &str) -> Result<u32> {
    let suffix = format!(".{ext}");
    let mut n = 0u32;
    for e in std::fs::read_dir(img1).with_context(|| format!("reading {}", img1.display()))? {
        if e?.file_name().to_string_lossy().ends_with(&suffix) {
            n += 1;
        }
    }
    if n >= 1 && !img1.join(format!("{n:06}.{ext}")).is_file() {
        bail!(
            "{}: the decoded frames are not numbered 1..{n}",
            img1.display()
        );
    }
    Ok(n)
}

/// Runs `tnt import`.
pub fn run(a: ImportArgs) -> Result<()> {
    let summary = make_sequence(&a)?;
    println!("wrote {} ({summary})", a.out.display());
    println!("track it with: tnt track {} --out <dir>", a.out.display());
    Ok(())
}

/// Makes the sequence folder `a.out` from `a.video` (assembled under a temporary name, renamed
/// when complete); returns a summary line (frames, size, rate, detections).
pub fn make_sequence(a: &ImportArgs) -> Result<String> {
    if !a.video.is_file() {
        bail!("{}: no such video file", a.video.display());
    }
    if a.out.exists() {
        bail!(
            "{} already exists; --out must name a new sequence folder",
            a.out.display()
        );
    }
    let name = match &a.name {
        Some(n) => n.clone(),
        None => a
            .out
            .file_name()
            .context("--out needs a folder name")?
            .to_string_lossy()
            .into_owned(),
    };
    if name.trim().is_empty() || name.contains(['\n', '\r']) {
        bail!("--name `{name}`: a sequence name must be one non-empty line");
    }
    let parent = tnt_mot::records::folder_of(&a.out).to_path_buf();
    tnt_mot::records::create_dir(&parent)?;
    let tmp: PathBuf = parent.join(format!(".{name}.import-{}.tmp", std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp)?;
    }
    match assemble(a, &name, &tmp) {
        Ok(summary) => {
            std::fs::rename(&tmp, &a.out)
                .with_context(|| format!("moving into {}", a.out.display()))?;
            Ok(summary)
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            Err(e)
        }
    }
}

/// Whether ffmpeg's log shows that it took its input for text (the `tty` demuxer, which renders
/// any text file, a detection file say, as frames of coloured characters).
fn read_as_text(log: &str) -> bool {
    log.lines()
        .any(|l| l.trim_start().starts_with("Input #0, tty,"))
}

/// Whether `path` names a video file by its extension (what `tnt track` decodes with ffmpeg).
pub fn is_video(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| {
        [
            "mp4", "mkv", "avi", "mov", "webm", "m4v", "mpg", "mpeg", "wmv", "flv", "ts",
        ]
        .contains(&e.to_ascii_lowercase().as_str())
    })
}

/// Fills the temporary folder `tmp`: frames, seqinfo.ini and det/det.txt; returns a summary line.
fn assemble(a: &ImportArgs, name: &str, tmp: &Path) -> Result<String> {
    let img1 = tmp.join("img1");
    tnt_mot::records::create_dir(&img1)?;
    let ext = if a.png { "png" } else { "jpg" };
    let log = decode_frames(&a.video, &img1, ext)?;
    if read_as_text(&log) {
        bail!(
            "{}: ffmpeg reads this file as text drawn on a screen (its `tty` input), not as a \
             video; give the video file (detections go to --det)",
            a.video.display()
        );
    }
    let len = count_frames(&img1, ext)?;
    if len == 0 {
        bail!("{}: ffmpeg decoded no video frames", a.video.display());
    }
    let first = img1.join(format!("{:06}.{ext}", 1));
    let (w, h) = image::image_dimensions(&first)
        .with_context(|| format!("{}: cannot read the first frame", first.display()))?;
    let fps = match a.fps.or_else(|| stream_fps(&log)) {
        Some(f) => f,
        None => {
            tracing::warn!(
                "{}: ffmpeg gives no frame rate; seqinfo.ini says 30 (use --fps)",
                a.video.display()
            );
            30.0
        }
    };
    let mut summary = format!("{len} frames, {w}x{h}, {fps} fps");
    if let Some(det) = &a.det {
        // Read once: the checked bytes are the ones copied (decompressed, if the file was .gz).
        let bytes = tnt_mot::records::read_file(det)?;
        let dets = tnt_mot::records::parse_detections(&bytes, det, Some(len))
            .with_context(|| format!("checking --det against the video's {len} frames"))?;
        std::fs::create_dir_all(tmp.join("det"))?;
        tnt_mot::records::write_atomic(&tmp.join("det/det.txt"), &bytes)?;
        summary.push_str(&format!(", {} detections", dets.len()));
    }
    let ini = format!(
        "[Sequence]\nname={name}\nimDir=img1\nframeRate={fps}\nseqLength={len}\nimWidth={w}\nimHeight={h}\nimExt=.{ext}\n"
    );
    tnt_mot::records::write_atomic(&tmp.join("seqinfo.ini"), ini.as_bytes())?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_rate_is_read_from_ffmpegs_stream_line() {
        let log = "Input #0, mov,mp4, from 'v.mp4':\n  Duration: 00:00:01.00\n  \
                   Stream #0:0[0x1](und): Video: h264 (High) (avc1 / 0x31637661), yuv420p(progressive), \
                   640x480, 311 kb/s, 29.97 fps, 29.97 tbr, 30k tbn (default)\n";
        assert_eq!(stream_fps(log), Some(29.97));
        let tbr_only = "  Stream #0:0: Video: mjpeg, yuvj420p, 64x48, 7 tbr, 7 tbn\n";
        assert_eq!(stream_fps(tbr_only), Some(7.0));
        assert_eq!(stream_fps("  Stream #0:0: Audio: aac, 44100 Hz\n"), None);
        assert!(!read_as_text(log));
        assert!(read_as_text(
            "Input #0, tty, from 'det.txt':\n  Stream #0:0: Video: ansi, pal8, 640x400, 25 fps\n"
        ));
        assert_eq!(parse_fps("25"), Ok(25.0));
        for bad in ["0", "-3", "nan", "x"] {
            assert!(parse_fps(bad).is_err(), "{bad}");
        }
    }
}
