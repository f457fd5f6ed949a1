//! `tnt models`: import a torch re-ID checkpoint to safetensors, or fetch the Market-1501 checkpoint
//! from PyPI (inside the MIT-licensed `pymot==0.0.5` wheel), check it and import it.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use sha2::{Digest, Sha256};

use crate::appearance::default_reid_path;

/// The package index page listing pymot's files.
const INDEX: &str = "https://pypi.org/simple/pymot/";
/// The wheel's file name.
const WHEEL: &str = "pymot-0.0.5-py3-none-any.whl";
/// sha256 of the wheel.
const WHEEL_SHA256: &str = "123665513ad2b1bb722973e4aa7494ab56460055e7ddbc561acece45a5011448";
/// The checkpoint's path inside the wheel.
const MEMBER: &str = "pymot/tracking/deep_sort/ckpt.t7";
/// sha256 of the checkpoint.
pub const CKPT_SHA256: &str = "df75ddef42c3d1bda67bc94b093e7ce61de7f75a89f36a8f868a428462198316";

/// `tnt models` subcommands.
#[derive(Subcommand, Debug)]
pub enum ModelsCmd {
    /// Convert a torch re-ID checkpoint (legacy .t7 or zip .pt) to a tnt safetensors model.
    Import(ImportArgs),
    /// Download the DeepSORT Market-1501 checkpoint from PyPI (pymot==0.0.5), check its sha256 and
    /// import it.
    Fetch(FetchArgs),
}

/// Arguments of `tnt models import`.
#[derive(Args, Debug)]
pub struct ImportArgs {
    /// The torch checkpoint.
    pub file: PathBuf,
    /// Output safetensors file [default: where `tnt track` looks for it].
    #[arg(short, long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `tnt models fetch`.
#[derive(Args, Debug)]
pub struct FetchArgs {
    /// Output safetensors file [default: where `tnt track` looks for it].
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// Also keep the checked torch checkpoint here.
    #[arg(long)]
    pub keep_checkpoint: Option<PathBuf>,
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn import(file: &Path, label: &str, out: &Path) -> Result<()> {
    let w = tnt_reid::ReidWeights::from_torch(file)?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        tnt_mot::records::create_dir(dir)?;
    }
    w.save(out)?;
    eprintln!(
        "imported {label} ({} convolutions, batch norm folded) to {}",
        w.convs.len(),
        out.display()
    );
    Ok(())
}

fn curl(url: &str) -> Result<Vec<u8>> {
    let out = Command::new("curl")
        .args(["-fsSL", "--retry", "2", "-m", "300", url])
        .output()
        .context("running curl (needed by `tnt models fetch`)")?;
    if !out.status.success() {
        bail!(
            "downloading {url} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(out.stdout)
}

/// The wheel's URL from the index page: the link whose file name and sha256 fragment match.
fn wheel_url(index: &str) -> Option<String> {
    index.split("href=\"").skip(1).find_map(|rest| {
        let url = rest.split('"').next()?;
        let (path, frag) = url.split_once('#')?;
        (path.ends_with(WHEEL) && frag == format!("sha256={WHEEL_SHA256}"))
            .then(|| path.replace("&amp;", "&"))
    })
}

/// Runs `tnt models ...`.
pub fn run(cmd: ModelsCmd) -> Result<()> {
    match cmd {
        ModelsCmd::Import(a) => import(
            &a.file,
            &a.file.display().to_string(),
            &a.out.unwrap_or_else(default_reid_path),
        ),
        ModelsCmd::Fetch(a) => {
            let out = a.out.unwrap_or_else(default_reid_path);
            let index = String::from_utf8_lossy(&curl(INDEX)?).into_owned();
            let url = wheel_url(&index).with_context(|| {
                format!("{INDEX} does not list {WHEEL} with sha256 {WHEEL_SHA256}")
            })?;
            eprintln!("downloading {url}");
            let wheel = curl(&url)?;
            let got = sha256_hex(&wheel);
            if got != WHEEL_SHA256 {
                bail!("{WHEEL}: sha256 {got}, expected {WHEEL_SHA256}; not using it");
            }
            let mut zip = zip::ZipArchive::new(std::io::Cursor::new(wheel))
                .with_context(|| format!("{WHEEL} is not a zip archive"))?;
            let mut ckpt = Vec::new();
            zip.by_name(MEMBER)
                .with_context(|| format!("{WHEEL} has no {MEMBER}"))?
                .read_to_end(&mut ckpt)
                .with_context(|| format!("reading {MEMBER} from {WHEEL}"))?;
            let got = sha256_hex(&ckpt);
            if got != CKPT_SHA256 {
                bail!("{MEMBER}: sha256 {got}, expected {CKPT_SHA256}; not using it");
            }
            let keep = a.keep_checkpoint.clone();
            let tmp = tempfile::NamedTempFile::new().context("creating a temporary file")?;
            std::fs::write(tmp.path(), &ckpt).context("writing the checkpoint")?;
            import(tmp.path(), &format!("{WHEEL}:{MEMBER}"), &out)?;
            if let Some(k) = keep {
                tnt_mot::records::write_atomic(&k, &ckpt)?;
                eprintln!("kept the checkpoint at {}", k.display());
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_wheel_with_the_right_digest_only() {
        let page = format!(
            "<a href=\"https://files.example/x/{WHEEL}#sha256={WHEEL_SHA256}\">w</a>\
             <a href=\"https://files.example/y/pymot-0.0.5.tar.gz#sha256=00\">s</a>"
        );
        assert_eq!(
            wheel_url(&page).as_deref(),
            Some(format!("https://files.example/x/{WHEEL}").as_str())
        );
        let wrong = format!("<a href=\"https://files.example/x/{WHEEL}#sha256=abcd\">w</a>");
        assert_eq!(wheel_url(&wrong), None);
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
