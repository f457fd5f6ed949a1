//! `tnt eval --timeline`: one SVG picture per sequence and tracker of where identities are kept
//! and lost. Each gt identity is a row over the scored frames: green where the tracker identity
//! that the IDF1 matching gives it covers it (its IDTP), orange where only another tracker
//! identity does (CLEAR's match), grey where it is missed, and a black tick at each identity
//! switch.

use std::fmt::Write as _;

use tnt_mot::metrics::timeline::{BoxState, Timeline};

use crate::plot::esc;

/// The colours of the three states.
const TRUE: &str = "#2ca02c";
const OTHER: &str = "#ff7f0e";
const MISSED: &str = "#d4d4d4";

/// Width of the frames' axis, and the margins around it.
const WIDTH: f64 = 960.0;
const LEFT: f64 = 56.0;
const RIGHT: f64 = 24.0;
const HEAD: f64 = 64.0;
const FOOT: f64 = 40.0;

fn colour(s: BoxState) -> &'static str {
    match s {
        BoxState::True => TRUE,
        BoxState::Other => OTHER,
        BoxState::Missed => MISSED,
    }
}

/// The timeline `tl` as SVG: `title` on top (sequence and tracker), `first` the original number
/// of the first scored frame (for the axis), `idf1` the sequence's IDF1 (a fraction).
pub fn to_svg(tl: &Timeline, title: &str, first: u32, idf1: f64) -> String {
    let rows = tl.tracks.len().max(1);
    // Rows from 10 units high (few identities) down to 2 (hundreds), the picture at most ~900 high.
    let h = (900.0 / rows as f64).clamp(2.0, 10.0);
    let height = HEAD + h * rows as f64 + FOOT;
    let frames = tl.frames.max(1) as f64;
    let x = |t: f64| LEFT + t / frames * WIDTH;
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{height:.0}" font-family="sans-serif"><rect width="100%" height="100%" fill="white"/>"#,
        LEFT + WIDTH + RIGHT
    );
    let (t, o, m) = (
        tl.count(BoxState::True),
        tl.count(BoxState::Other),
        tl.count(BoxState::Missed),
    );
    let _ = write!(
        svg,
        r#"<text x="{LEFT}" y="20" font-size="14">{}: IDF1 {:.2}, {} gt identities, {} gt boxes</text>"#,
        esc(title),
        100.0 * idf1,
        tl.tracks.len(),
        t + o + m
    );
    // The legend, with the counts.
    let mut lx = LEFT;
    for (c, label) in [
        (TRUE, format!("identity kept (IDTP): {t}")),
        (OTHER, format!("covered under another identity: {o}")),
        (MISSED, format!("missed: {m}")),
        ("#000", format!("identity switch: {}", tl.switches())),
    ] {
        let _ = write!(
            svg,
            r#"<rect x="{lx}" y="32" width="12" height="12" fill="{c}"/><text x="{}" y="42" font-size="12">{}</text>"#,
            lx + 16.0,
            esc(&label)
        );
        lx += 28.0 + 7.0 * label.len() as f64;
    }
    // Frame ticks: six (fewer for a few frames, one per frame number), in the original numbering.
    let bottom = HEAD + h * rows as f64;
    let mut ticks: Vec<f64> = (0..=5)
        .map(|k| (k as f64 / 5.0 * (frames - 1.0).max(0.0)).round())
        .collect();
    ticks.dedup();
    for t in ticks {
        let _ = write!(
            svg,
            r##"<line x1="{0:.1}" y1="{HEAD}" x2="{0:.1}" y2="{1:.1}" stroke="#eee"/><text x="{0:.1}" y="{2:.1}" font-size="11" text-anchor="middle">{3}</text>"##,
            x(t + 0.5),
            bottom,
            bottom + 14.0,
            first + t as u32
        );
    }
    let _ = write!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">frame</text><text x="14" y="{:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 14 {:.1})">gt identity (by first frame)</text>"#,
        LEFT + WIDTH / 2.0,
        bottom + 32.0,
        HEAD + h * rows as f64 / 2.0,
        HEAD + h * rows as f64 / 2.0
    );
    // Label every k-th row, so that labels stay at least 10 units apart.
    let every = (10.0 / h).ceil().max(1.0) as usize;
    for (r, g) in tl.tracks.iter().enumerate() {
        let y = HEAD + r as f64 * h;
        if r % every == 0 {
            let _ = write!(
                svg,
                r#"<text x="{:.1}" y="{:.1}" font-size="{:.0}" text-anchor="end">{}</text>"#,
                LEFT - 4.0,
                y + h.max(8.0) - 1.0,
                h.clamp(8.0, 10.0),
                g.id
            );
        }
        // Runs of consecutive frames in one state, one rectangle each.
        let mut k = 0;
        while k < g.boxes.len() {
            let (t0, s) = g.boxes[k];
            let mut e = k;
            while e + 1 < g.boxes.len()
                && g.boxes[e + 1].1 == s
                && g.boxes[e + 1].0 == g.boxes[e].0 + 1
            {
                e += 1;
            }
            let t1 = g.boxes[e].0 + 1;
            let _ = write!(
                svg,
                r#"<rect x="{:.2}" y="{y:.2}" width="{:.2}" height="{:.2}" fill="{}"/>"#,
                x(t0 as f64),
                (x(t1 as f64) - x(t0 as f64)).max(0.5),
                (h - 0.5).max(1.0),
                colour(s)
            );
            k = e + 1;
        }
        for &t in &g.switches {
            let _ = write!(
                svg,
                r#"<rect x="{:.2}" y="{y:.2}" width="1.5" height="{h:.2}" fill="black"/>"#,
                x(t as f64) - 0.75
            );
        }
    }
    svg.push_str("</svg>\n");
    svg
}

#[cfg(test)]
mod tests {
    use super::*;
    use tnt_mot::metrics::timeline::GtTimeline;

    #[test]
    fn runs_of_one_state_are_one_rectangle_and_switches_are_ticked() {
        use BoxState::*;
        let tl = Timeline {
            frames: 10,
            tracks: vec![
                GtTimeline {
                    id: 7,
                    assigned: Some(1),
                    // Frames 0-2 kept, 3-4 under another identity, 5 missed, 8-9 kept (a gap).
                    boxes: vec![
                        (0, True),
                        (1, True),
                        (2, True),
                        (3, Other),
                        (4, Other),
                        (5, Missed),
                        (8, True),
                        (9, True),
                    ],
                    switches: vec![3],
                },
                GtTimeline {
                    id: 12,
                    assigned: None,
                    boxes: vec![(4, Missed)],
                    switches: vec![],
                },
            ],
        };
        let svg = to_svg(&tl, "MOT17-09 <tnt>", 526, 0.5);
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert_eq!(svg.matches(&format!(r#"fill="{TRUE}"/>"#)).count(), 2 + 1);
        assert_eq!(svg.matches(&format!(r#"fill="{OTHER}"/>"#)).count(), 1 + 1);
        assert_eq!(svg.matches(&format!(r#"fill="{MISSED}"/>"#)).count(), 2 + 1);
        assert_eq!(svg.matches(r#"fill="black"/>"#).count(), 1);
        assert!(svg.contains("MOT17-09 &lt;tnt&gt;: IDF1 50.00, 2 gt identities, 9 gt boxes"));
        assert!(svg.contains("identity kept (IDTP): 5") && svg.contains("missed: 2"));
        // The axis counts frames from the first scored one.
        assert!(
            svg.contains(">526</text>") && svg.contains(">535</text>"),
            "{svg}"
        );
    }
}
