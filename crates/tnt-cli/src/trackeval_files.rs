//! TrackEval's own result files (`pedestrian_summary.txt`, `pedestrian_detailed.csv`), written as
//! TrackEval 1.3.0 writes them, so scripts that read TrackEval's output read `tnt eval`'s.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use tnt_mot::metrics::numpy::pairwise_sum;
use tnt_mot::{Metrics, TrackerResult, Value};

use crate::report::g5;

/// The summary file's fields, in TrackEval's fixed order (`utils.write_summary_results`).
const SUMMARY_FIELDS: [&str; 39] = [
    "HOTA",
    "DetA",
    "AssA",
    "DetRe",
    "DetPr",
    "AssRe",
    "AssPr",
    "LocA",
    "OWTA",
    "HOTA(0)",
    "LocA(0)",
    "HOTALocA(0)",
    "MOTA",
    "MOTP",
    "MODA",
    "CLR_Re",
    "CLR_Pr",
    "MTR",
    "PTR",
    "MLR",
    "CLR_TP",
    "CLR_FN",
    "CLR_FP",
    "IDSW",
    "MT",
    "PT",
    "ML",
    "Frag",
    "sMOTA",
    "IDF1",
    "IDR",
    "IDP",
    "IDTP",
    "IDFN",
    "IDFP",
    "Dets",
    "GT_Dets",
    "IDs",
    "GT_IDs",
];

/// The detailed file's scalar fields after HOTA's arrays: CLEAR, Identity and Count, each metric's
/// float fields before its integer ones, as TrackEval's `detailed_results` lists them. That is
/// [`Metrics::summary`]'s order after the HOTA family, without Count's per-sequence `Frames`.
fn detailed_scalars(m: &Metrics) -> Vec<&'static str> {
    m.summary()
        .into_iter()
        .map(|(name, _)| name)
        .skip_while(|name| *name != "MOTA")
        .filter(|name| *name != "Frames")
        .collect()
}

/// HOTA's float fields, written before its arrays in the detailed file.
const HOTA_SCALARS: [&str; 3] = ["HOTA(0)", "LocA(0)", "HOTALocA(0)"];

/// `np.mean` of a per-alpha array (numpy's pairwise sum, then the division).
fn np_mean(a: &[f64]) -> f64 {
    pairwise_sum(a) / a.len() as f64
}

/// Python's `repr` of a float: the shortest digits that read back to the same value, in fixed
/// notation for decimal exponents -5 < e < 16 (with `.0` when whole), else as `1.5e-05`.
pub fn py_repr(v: f64) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    if v == 0.0 {
        return if v.is_sign_negative() { "-0.0" } else { "0.0" }.into();
    }
    let sci = format!("{:e}", v.abs());
    let (mant, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let digits: String = mant.chars().filter(|c| *c != '.').collect();
    let sign = if v < 0.0 { "-" } else { "" };
    let n = digits.len() as i32;
    let point = exp + 1; // digits before the decimal point
    let body = if -4 < point && point <= 16 {
        if point <= 0 {
            format!("0.{}{digits}", "0".repeat((-point) as usize))
        } else if point < n {
            format!(
                "{}.{}",
                &digits[..point as usize],
                &digits[point as usize..]
            )
        } else {
            format!("{digits}{}.0", "0".repeat((point - n) as usize))
        }
    } else {
        let (first, rest) = digits.split_at(1);
        let frac = if rest.is_empty() {
            String::new()
        } else {
            format!(".{rest}")
        };
        let es = if exp < 0 { '-' } else { '+' };
        format!("{first}{frac}e{es}{:02}", exp.abs())
    };
    format!("{sign}{body}")
}

/// One named scalar of `m`, written as TrackEval's detailed file holds it: floats by `repr`,
/// counts as integers, except `Frag`, which TrackEval keeps as a float (`812.0`).
fn detailed_cell(m: &Metrics, name: &str) -> String {
    match (name, m.get(name)) {
        ("Frag", Some(v)) => py_repr(v.as_f64()),
        (_, Some(Value::Int(i))) => i.to_string(),
        (_, Some(Value::Float(f))) => py_repr(f),
        (_, None) => String::new(),
    }
}

/// `pedestrian_summary.txt`: a line of field names and a line of the combined values, x100 with 5
/// significant digits for scores (HOTA's arrays as their mean over alphas), counts as integers;
/// lines end in CRLF, as Python's `csv.writer` ends them.
pub fn summary_txt(r: &TrackerResult) -> String {
    let m = &r.combined;
    let arrays = m.hota.arrays();
    let values: Vec<String> = SUMMARY_FIELDS
        .iter()
        .map(|&f| {
            if let Some((_, a)) = arrays.iter().find(|(n, _)| *n == f) {
                return g5(100.0 * np_mean(*a));
            }
            match m.get(f) {
                Some(Value::Int(i)) => i.to_string(),
                Some(Value::Float(v)) => g5(100.0 * v),
                None => String::new(),
            }
        })
        .collect();
    format!("{}\r\n{}\r\n", SUMMARY_FIELDS.join(" "), values.join(" "))
}

/// `pedestrian_detailed.csv`: one row per sequence (sorted by name) and a `COMBINED` row; HOTA's
/// arrays per alpha (`HOTA___5` .. `HOTA___95`) with their mean as `___AUC`; raw values.
pub fn detailed_csv(r: &TrackerResult) -> String {
    let mut header = vec!["seq".to_string()];
    header.extend(HOTA_SCALARS.iter().map(|s| s.to_string()));
    for (name, a) in r.combined.hota.arrays() {
        header.extend((1..=a.len()).map(|k| format!("{name}___{}", 5 * k)));
        header.push(format!("{name}___AUC"));
    }
    let scalars = detailed_scalars(&r.combined);
    header.extend(scalars.iter().map(|s| s.to_string()));
    let mut out = header.join(",");
    out.push_str("\r\n");
    let mut seqs: Vec<(&str, &Metrics)> = r
        .sequences
        .iter()
        .map(|s| (s.name.as_str(), &s.metrics))
        .collect();
    seqs.sort_by(|a, b| a.0.cmp(b.0));
    for (name, m) in seqs
        .into_iter()
        .chain(std::iter::once(("COMBINED", &r.combined)))
    {
        out.push_str(name);
        for f in HOTA_SCALARS {
            let _ = write!(out, ",{}", detailed_cell(m, f));
        }
        for (_, a) in m.hota.arrays() {
            for v in a {
                let _ = write!(out, ",{}", py_repr(*v));
            }
            let _ = write!(out, ",{}", py_repr(np_mean(a)));
        }
        for &f in &scalars {
            let _ = write!(out, ",{}", detailed_cell(m, f));
        }
        out.push_str("\r\n");
    }
    out
}

/// The folder of a tracker's files under an output folder: its name, with the `/` that
/// joins the parent folders of two trackers of one basename ([`tnt_mot::tracker_labels`]) as `_`.
pub(crate) fn folder_name(tracker: &str) -> String {
    tracker.replace(['/', '\\'], "_")
}

/// Refuses two trackers whose files (`what`) would go to one folder ([`folder_name`]).
pub(crate) fn distinct_names(results: &[TrackerResult], what: &str) -> Result<()> {
    let mut names: Vec<(String, &str)> = results
        .iter()
        .map(|r| (folder_name(&r.tracker), r.tracker.as_str()))
        .collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0].0 == w[1].0) {
        bail!(
            "the trackers `{}` and `{}`: {what} would go to one folder, `{}`, so give the result \
             folders different names",
            w[0].1,
            w[1].1,
            w[0].0
        );
    }
    Ok(())
}

/// Writes `dir/<TRACKER>/pedestrian_summary.txt` and `pedestrian_detailed.csv` for every tracker
/// (atomically); returns the files written. Two trackers of one name would overwrite each other's
/// files, so they are refused.
pub fn write_all(dir: &Path, results: &[TrackerResult]) -> Result<Vec<PathBuf>> {
    distinct_names(results, "TrackEval's files")?;
    let mut written = Vec::new();
    for r in results {
        let folder = dir.join(folder_name(&r.tracker));
        for (file, text) in [
            ("pedestrian_summary.txt", summary_txt(r)),
            ("pedestrian_detailed.csv", detailed_csv(r)),
        ] {
            let path = folder.join(file);
            tnt_mot::records::write_atomic(&path, text.as_bytes())?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::py_repr;

    #[test]
    fn python_float_repr() {
        for (v, want) in [
            (0.4988505679616584, "0.4988505679616584"),
            (812.0, "812.0"),
            (1.0, "1.0"),
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (0.0001, "0.0001"),
            (0.00001, "1e-05"),
            (1.5e-7, "1.5e-07"),
            (-2.5, "-2.5"),
            (49979.75355576405, "49979.75355576405"),
            (1e16, "1e+16"),
            (1234567890123456.0, "1234567890123456.0"),
            (123.456e20, "1.23456e+22"),
            (f64::NAN, "nan"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(py_repr(v), want, "{v:e}");
        }
    }
}
