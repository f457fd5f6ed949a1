//! Output paths checked before a command spends its time, so that a result that cannot be saved
//! stops the run at once, not after it.

use anyhow::{bail, Context, Result};

/// Makes sure the file `path` can be written (its folder created if missing) before any work.
pub fn check_writable(path: &std::path::Path) -> Result<()> {
    let dir = tnt_mot::records::folder_of(path);
    tnt_mot::records::create_dir(dir)
        .with_context(|| format!("{}: cannot create its folder", path.display()))?;
    if path.is_dir() {
        bail!("{}: is a folder, expected a file name", path.display());
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let probe = dir.join(format!(".{name}.probe{}", std::process::id()));
    std::fs::File::create(&probe)
        .with_context(|| format!("{}: cannot write in {}", path.display(), dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}
