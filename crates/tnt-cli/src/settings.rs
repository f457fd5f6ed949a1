//! Tracker settings: defaults, then a TOML file (`[tracker]` table), then `--set key=value` overrides.

use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use tnt_track::TrackerConfig;

/// A named set of settings and edge model, applied before `--config` and `--set`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Preset {
    /// The defaults: chosen on the MOT17 first halves, and kept only where they also held on
    /// PETS09-S2L1 and its moving-camera versions.
    #[default]
    Default,
    /// MOT17-style data (tuned on the MOT17 first halves alone): `iou_thresh = 0.6`, `hold = 15`,
    /// and the linear edge model whose extrapolation errors grow with the sequence's jitter
    /// (`models/edge-linear-mot17.toml`). It loses on PETS09-S2L1.
    Mot17,
}

impl Preset {
    /// The preset's settings, as `key = TOML value`.
    pub fn settings(self) -> &'static [(&'static str, &'static str)] {
        match self {
            Preset::Default => &[],
            Preset::Mot17 => &[("iou_thresh", "0.6"), ("hold", "15")],
        }
    }

    /// The preset's built-in linear edge model: its TOML text and a name for errors.
    pub fn linear_model(self) -> (&'static str, &'static str) {
        match self {
            Preset::Default => (crate::nn::DEFAULT_LINEAR, "built-in linear model"),
            Preset::Mot17 => (crate::nn::MOT17_LINEAR, "built-in mot17 linear model"),
        }
    }

    /// The name `--preset` takes.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Default => "default",
            Preset::Mot17 => "mot17",
        }
    }
}

/// Loads the configuration: defaults ← `file` ← `overrides` (each `key=value`, value in TOML syntax).
pub fn load(file: Option<&Path>, overrides: &[String]) -> Result<TrackerConfig> {
    load_preset(Preset::Default, file, overrides)
}

/// Loads the configuration: defaults ← `preset` ← `file` ← `overrides`.
pub fn load_preset(
    preset: Preset,
    file: Option<&Path>,
    overrides: &[String],
) -> Result<TrackerConfig> {
    let labelled: Vec<(&str, &str)> = overrides.iter().map(|o| ("--set", o.as_str())).collect();
    load_labelled(preset, file, &labelled)
}

/// [`load_preset`] with each override `key=value` given with the option that named it (`--set`,
/// `--grid`, ...), for its errors.
pub fn load_labelled(
    preset: Preset,
    file: Option<&Path>,
    overrides: &[(&str, &str)],
) -> Result<TrackerConfig> {
    let defaults =
        toml::Table::try_from(TrackerConfig::default()).context("serialising defaults")?;
    let mut table = defaults.clone();
    // Where each changed setting came from, to name it when its value does not fit.
    let mut origin: Vec<(String, String)> = Vec::new();
    for (k, v) in preset.settings() {
        origin.push((format!("--preset {}: `{k}`", preset.name()), k.to_string()));
        table.insert(k.to_string(), toml_value(v));
    }
    if let Some(f) = file {
        let text =
            std::fs::read_to_string(f).with_context(|| format!("{}: cannot read", f.display()))?;
        let doc: toml::Table = text
            .parse()
            .with_context(|| format!("{}: not valid TOML", f.display()))?;
        let tracker = match doc.get("tracker") {
            Some(toml::Value::Table(t)) => t.clone(),
            Some(_) => bail!("{}: `tracker` must be a table", f.display()),
            None => doc.clone(),
        };
        for (k, v) in tracker {
            if !table.contains_key(&k) {
                if v.is_table() {
                    bail!(
                        "{}: unknown table `[{k}]`: settings go in a `[tracker]` table (or at the top level)",
                        f.display()
                    );
                }
                bail!(
                    "{}: unknown setting `{k}` (known: {})",
                    f.display(),
                    keys(&table)
                );
            }
            origin.push((format!("{}: `{k}`", f.display()), k.clone()));
            table.insert(k, v);
        }
    }
    for (flag, o) in overrides {
        let (k, v) = o
            .split_once('=')
            .ok_or_else(|| anyhow!("{flag} {o}: expected key=value"))?;
        let k = setting_name(k);
        if !table.contains_key(&k) {
            bail!(
                "{flag} {o}: unknown setting `{k}` (known: {})",
                keys(&table)
            );
        }
        origin.push((format!("{flag} {o}"), k.clone()));
        table.insert(k, toml_value(v));
    }
    let parse = |t: toml::Table| -> std::result::Result<TrackerConfig, toml::de::Error> {
        toml::Value::Table(t).try_into()
    };
    let cfg = parse(table.clone()).map_err(|e| {
        // Name the first setting whose value alone does not fit its type.
        for (label, k) in &origin {
            let mut one = defaults.clone();
            if let Some(v) = table.get(k) {
                one.insert(k.clone(), v.clone());
            }
            if let Err(e) = parse(one) {
                return anyhow!("{label}: {}", e.message());
            }
        }
        anyhow!("invalid setting: {}", e.message())
    })?;
    cfg.validate()
        .map_err(|e| match origin.iter().find(|(_, k)| k == e.name) {
            Some((label, _)) => anyhow!("{label}: {e}"),
            None => anyhow!("{e}"),
        })?;
    Ok(cfg)
}

/// A setting's value written in TOML syntax (`0.6`, `"links"`, `true`), or else the bare text as
/// a string (`--set linking=links`).
pub fn toml_value(v: &str) -> toml::Value {
    match format!("v = {}", v.trim()).parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(v.trim().into())),
        Err(_) => toml::Value::String(v.trim().into()),
    }
}

/// The setting a `--set` key names (trimmed, `-` read as `_`).
pub fn setting_name(key: &str) -> String {
    key.trim().replace('-', "_")
}

/// Whether the `--set` overrides name setting `name`.
pub fn overrides_name(overrides: &[String], name: &str) -> bool {
    overrides
        .iter()
        .filter_map(|o| o.split_once('='))
        .any(|(k, _)| setting_name(k) == name)
}

fn keys(t: &toml::Table) -> String {
    t.keys().cloned().collect::<Vec<_>>().join(", ")
}

/// The settings of `preset` as a commented TOML document (for `tnt track --print-config`).
pub fn defaults_toml(preset: Preset) -> String {
    let cfg = load_preset(preset, None, &[]).unwrap_or_default();
    let t = toml::Table::try_from(cfg).unwrap_or_default();
    let mut out = format!(
        "# tnt tracker settings ({}). Use with --config FILE; override with --set key=value.\n[tracker]\n",
        match preset {
            Preset::Default => "defaults".to_string(),
            p => format!("defaults with --preset {}", p.name()),
        }
    );
    out.push_str(&toml::to_string(&t).unwrap_or_default());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_and_errors() {
        let c = load(
            None,
            &[
                "iou_thresh=0.3".into(),
                "matcher=hungarian".into(),
                "interpolate=false".into(),
            ],
        )
        .unwrap();
        assert_eq!(c.iou_thresh, 0.3);
        assert_eq!(c.matcher, tnt_track::config::Matcher::Hungarian);
        assert!(!c.interpolate);
        assert!(load(None, &["nope=1".into()])
            .unwrap_err()
            .to_string()
            .contains("unknown setting `nope`"));
        let bad = load(None, &["max_gap=30".into(), "iou_thresh=abc".into()])
            .unwrap_err()
            .to_string();
        assert!(bad.starts_with("--set iou_thresh=abc: "), "{bad}");
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("c.toml");
        std::fs::write(&f, "[tracker]\nmax_gap = 30\n").unwrap();
        assert_eq!(load(Some(&f), &[]).unwrap().max_gap, 30);
        assert_eq!(load(Some(&f), &["max_gap=10".into()]).unwrap().max_gap, 10);
        std::fs::write(&f, "[trackr]\nmax_gap = 30\n").unwrap();
        let bad = load(Some(&f), &[]).unwrap_err().to_string();
        assert!(bad.contains("c.toml: unknown table `[trackr]`"), "{bad}");
        std::fs::write(&f, "[tracker]\nmax_gap = -3\n").unwrap();
        let bad = load(Some(&f), &[]).unwrap_err().to_string();
        assert!(bad.contains("c.toml: `max_gap`: "), "{bad}");
        let bad = load(None, &["iou_thresh=2".into()])
            .unwrap_err()
            .to_string();
        assert_eq!(
            bad,
            "--set iou_thresh=2: setting `iou_thresh` = 2: expected a number in (0, 1]"
        );
    }
}
