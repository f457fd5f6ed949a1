//! Helpers shared by the `tnt` end-to-end tests.

#![allow(dead_code)]

use std::path::PathBuf;

use assert_cmd::Command;

/// `../shared/data` beside the repository (or `$TNT_SHARED_DATA`); panics with a clear message if absent.
pub fn shared() -> PathBuf {
    let p = std::env::var_os("TNT_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"));
    assert!(
        p.join("MOT17/train").is_dir() && p.join("MOT15/train/PETS09-S2L1").is_dir(),
        "shared data missing at {}",
        p.display()
    );
    p
}

/// The `tnt` binary under test.
pub fn tnt() -> Command {
    Command::cargo_bin("tnt").unwrap()
}

/// A checked-in tracker fixture of tnt-mot, decompressed.
pub fn fixture_tracker(name: &str, seq: &str) -> Vec<u8> {
    let f = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tnt-mot/tests/data/trackers")
        .join(name)
        .join(format!("{seq}.txt.gz"));
    tnt_mot::records::read_file(&f).unwrap()
}

/// Runs a `tnt` command that prints JSON, asserting success (stderr shown on failure).
pub fn json_output(cmd: &mut Command) -> serde_json::Value {
    serde_json::from_str(&success_stdout(cmd)).unwrap()
}

/// Runs a `tnt` command that must succeed (its stderr shown if not); returns its stdout.
pub fn success_stdout(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs a `tnt` command that must fail; returns its stderr.
pub fn failure_stderr(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(!out.status.success(), "expected a failure");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Writes `text` as `<dir>/<name>/<seq>.txt`, a one-sequence tracker folder; returns the folder.
pub fn tracker_dir(
    dir: &std::path::Path,
    name: &str,
    seq: &str,
    text: impl AsRef<[u8]>,
) -> PathBuf {
    let t = dir.join(name);
    std::fs::create_dir_all(&t).unwrap();
    std::fs::write(t.join(format!("{seq}.txt")), text).unwrap();
    t
}
