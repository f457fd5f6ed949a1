//! `tnt eval --timeline`: one SVG picture per sequence and tracker of where identities are kept
//! and lost. Each gt identity is a row over the scored frames: green where the tracker identity
//! that the IDF1 matching gives it covers it (its IDTP), orange where only another tracker
//! identity does (CLEAR's match), grey where it is missed, and a black tick at each identity
//! switch. With several trackers, also one picture per sequence of each tracker against the
//! first: blue where only it keeps a box's identity, red where only the first does.

use std::fmt::Write as _;

use tnt_mot::metrics::timeline::{BoxState, Change, Comparison, Timeline};

use crate::plot::esc;

/// The colours of the three states.
const TRUE: &str = "#2ca02c";
const OTHER: &str = "#ff7f0e";
const MISSED: &str = "#d4d4d4";

/// The colours of a comparison's four changes, and of its two kinds of switch tick.
const BOTH: &str = "#b5d9b5";
const GAINED: &str = "#1f77b4";
const LOST: &str = "#d62728";
const NEITHER: &str = "#ececec";
const NEW_SWITCH: &str = "#000";
const GONE_SWITCH: &str = "#8c8c8c";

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

fn change_colour(c: Change) -> &'static str {
    match c {
        Change::Both => BOTH,
        Change::Gained => GAINED,
        Change::Lost => LOST,
        Change::Neither => NEITHER,
    }
}

/// One row of a picture: a gt identity's id, the colour of each of its boxes (timestep, colour)
/// and its ticks (timestep, colour), in time order.
struct Row {
    id: i64,
    boxes: Vec<(u32, &'static str)>,
    ticks: Vec<(u32, &'static str)>,
}

/// The timeline `tl` as SVG: `title` on top (sequence and tracker), `first` the original number
/// of the first scored frame (for the axis), `idf1` the sequence's IDF1 (a fraction).
pub fn to_svg(tl: &Timeline, title: &str, first: u32, idf1: f64) -> String {
    let rows: Vec<Row> = tl
        .tracks
        .iter()
        .map(|g| Row {
            id: g.id,
            boxes: g.boxes.iter().map(|&(t, s)| (t, colour(s))).collect(),
            ticks: g.switches.iter().map(|&t| (t, "black")).collect(),
        })
        .collect();
    let (t, o, m) = (
        tl.count(BoxState::True),
        tl.count(BoxState::Other),
        tl.count(BoxState::Missed),
    );
    let title = format!(
        "{title}: IDF1 {:.2}, {} gt identities, {} gt boxes",
        100.0 * idf1,
        rows.len(),
        t + o + m
    );
    let legend = [
        (TRUE, format!("identity kept (IDTP): {t}")),
        (OTHER, format!("covered under another identity: {o}")),
        (MISSED, format!("missed: {m}")),
        ("#000", format!("identity switch: {}", tl.switches())),
    ];
    draw(&rows, tl.frames, first, &title, &legend)
}

/// The comparison `c` of two trackers' timelines as SVG: `title` on top (sequence and the two
/// trackers), `first` as in [`to_svg`], `idf1` the two trackers' IDF1 on the sequence (fractions,
/// the baseline first), `names` their names (the baseline first).
pub fn comparison_svg(
    c: &Comparison,
    title: &str,
    first: u32,
    idf1: (f64, f64),
    names: (&str, &str),
) -> String {
    let rows: Vec<Row> = c
        .tracks
        .iter()
        .map(|g| {
            let mut ticks: Vec<(u32, &'static str)> = g
                .new_switches
                .iter()
                .map(|&t| (t, NEW_SWITCH))
                .chain(g.gone_switches.iter().map(|&t| (t, GONE_SWITCH)))
                .collect();
            ticks.sort_unstable();
            Row {
                id: g.id,
                boxes: g
                    .boxes
                    .iter()
                    .map(|&(t, s)| (t, change_colour(s)))
                    .collect(),
                ticks,
            }
        })
        .collect();
    let n = |k| c.count(k);
    let boxes = n(Change::Both) + n(Change::Gained) + n(Change::Lost) + n(Change::Neither);
    let title = format!(
        "{title}: IDF1 {:.2} \u{2192} {:.2}, {} gt identities, {boxes} gt boxes",
        100.0 * idf1.0,
        100.0 * idf1.1,
        rows.len(),
    );
    let (new, gone) = c.switch_changes();
    let (a, b) = names;
    let legend = [
        (BOTH, format!("kept by both: {}", n(Change::Both))),
        (GAINED, format!("kept by {b} only: {}", n(Change::Gained))),
        (LOST, format!("kept by {a} only: {}", n(Change::Lost))),
        (NEITHER, format!("kept by neither: {}", n(Change::Neither))),
        (NEW_SWITCH, format!("switch in {b} only: {new}")),
        (GONE_SWITCH, format!("switch in {a} only: {gone}")),
    ];
    draw(&rows, c.frames, first, &title, &legend)
}

/// One cell of the timelines' index page: a picture's path relative to the page, and the text
/// its link shows.
pub struct IndexCell {
    /// The picture, relative to the index page.
    pub href: String,
    /// What the link says (the scores it shows).
    pub text: String,
}

/// The index page of a `--timeline` folder: a table of its pictures, one row per sequence and one
/// column per tracker (then per comparison), each cell a link, and below it every picture, a
/// sequence at a time. `caption` says what was scored.
pub fn index_html(caption: &str, columns: &[String], rows: &[(String, Vec<IndexCell>)]) -> String {
    let mut h = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>tnt identity timelines</title>\n<style>body{font-family:sans-serif;margin:1em 2em}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}img{max-width:100%;display:block;margin:0.5em 0}</style></head><body>\n",
    );
    let _ = writeln!(h, "<h1>Identity timelines</h1>\n<p>{}</p>", esc(caption));
    h.push_str("<table><tr><th>sequence</th>");
    for c in columns {
        let _ = write!(h, "<th>{}</th>", esc(c));
    }
    h.push_str("</tr>\n");
    for (seq, cells) in rows {
        let _ = write!(
            h,
            "<tr><td><a href=\"#{}\">{}</a></td>",
            url_path(seq),
            esc(seq)
        );
        for c in cells {
            let _ = write!(
                h,
                "<td><a href=\"{}\">{}</a></td>",
                url_path(&c.href),
                esc(&c.text)
            );
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    for (seq, cells) in rows {
        let _ = writeln!(h, "<h2 id=\"{0}\">{0}</h2>", esc(seq));
        for c in cells {
            let _ = writeln!(
                h,
                "<img src=\"{}\" alt=\"{}\">",
                url_path(&c.href),
                esc(&c.href)
            );
        }
    }
    h.push_str("</body></html>\n");
    h
}

/// A relative path as a URL: every byte but letters, digits, `-._~` and `/` percent-encoded (so
/// that a tracker folder named `a b#2` still links).
fn url_path(p: &str) -> String {
    let mut out = String::with_capacity(p.len());
    for b in p.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            out.push(b as char);
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// Draws `rows` over `frames` timesteps (the first numbered `first`), under `title` and a legend
/// of (colour, label) entries that wraps to the axis' width.
fn draw(rows: &[Row], frames: usize, first: u32, title: &str, legend: &[(&str, String)]) -> String {
    let n = rows.len().max(1);
    // Rows from 10 units high (few identities) down to 2 (hundreds), the picture at most ~900 high.
    let h = (900.0 / n as f64).clamp(2.0, 10.0);
    // The legend's entries, placed left to right and wrapped.
    let mut placed = Vec::with_capacity(legend.len());
    let (mut lx, mut ly) = (LEFT, 32.0);
    for (c, label) in legend {
        let w = 28.0 + 7.0 * label.chars().count() as f64;
        if lx > LEFT && lx + w > LEFT + WIDTH {
            (lx, ly) = (LEFT, ly + 18.0);
        }
        placed.push((lx, ly, *c, label));
        lx += w;
    }
    let head = HEAD + (ly - 32.0);
    let bottom = head + h * n as f64;
    let height = bottom + FOOT;
    let frames = frames.max(1) as f64;
    let x = |t: f64| LEFT + t / frames * WIDTH;
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{height:.0}" font-family="sans-serif"><rect width="100%" height="100%" fill="white"/>"#,
        LEFT + WIDTH + RIGHT
    );
    let _ = write!(
        svg,
        r#"<text x="{LEFT}" y="20" font-size="14">{}</text>"#,
        esc(title)
    );
    for (lx, ly, c, label) in placed {
        let _ = write!(
            svg,
            r#"<rect x="{lx}" y="{ly}" width="12" height="12" fill="{c}"/><text x="{}" y="{}" font-size="12">{}</text>"#,
            lx + 16.0,
            ly + 10.0,
            esc(label)
        );
    }
    // Frame ticks: six (fewer for a few frames, one per frame number), in the original numbering.
    let mut ticks: Vec<f64> = (0..=5)
        .map(|k| (k as f64 / 5.0 * (frames - 1.0).max(0.0)).round())
        .collect();
    ticks.dedup();
    for t in ticks {
        let _ = write!(
            svg,
            r##"<line x1="{0:.1}" y1="{head}" x2="{0:.1}" y2="{1:.1}" stroke="#eee"/><text x="{0:.1}" y="{2:.1}" font-size="11" text-anchor="middle">{3}</text>"##,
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
        head + h * n as f64 / 2.0,
        head + h * n as f64 / 2.0
    );
    // Label every k-th row, so that labels stay at least 10 units apart.
    let every = (10.0 / h).ceil().max(1.0) as usize;
    for (r, g) in rows.iter().enumerate() {
        let y = head + r as f64 * h;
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
        // Runs of consecutive frames in one colour, one rectangle each.
        let mut k = 0;
        while k < g.boxes.len() {
            let (t0, c) = g.boxes[k];
            let mut e = k;
            while e + 1 < g.boxes.len()
                && g.boxes[e + 1].1 == c
                && g.boxes[e + 1].0 == g.boxes[e].0 + 1
            {
                e += 1;
            }
            let t1 = g.boxes[e].0 + 1;
            let _ = write!(
                svg,
                r#"<rect x="{:.2}" y="{y:.2}" width="{:.2}" height="{:.2}" fill="{c}"/>"#,
                x(t0 as f64),
                (x(t1 as f64) - x(t0 as f64)).max(0.5),
                (h - 0.5).max(1.0),
            );
            k = e + 1;
        }
        for &(t, c) in &g.ticks {
            let _ = write!(
                svg,
                r#"<rect x="{:.2}" y="{y:.2}" width="1.5" height="{h:.2}" fill="{c}"/>"#,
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

    #[test]
    fn the_index_links_every_picture_with_its_name_encoded() {
        let cell = |href: &str, text: &str| IndexCell {
            href: href.into(),
            text: text.into(),
        };
        let rows = vec![(
            "MOT17-09".to_string(),
            vec![
                cell("a b#2/MOT17-09.svg", "IDF1 50.00, IDSW 3"),
                cell("c/MOT17-09.svg", "IDF1 <60>"),
            ],
        )];
        let h = index_html("2 trackers", &["a b#2".into(), "c".into()], &rows);
        assert!(h.contains(r#"<a href="a%20b%232/MOT17-09.svg">IDF1 50.00, IDSW 3</a>"#));
        assert!(h.contains(r#"<img src="a%20b%232/MOT17-09.svg""#), "{h}");
        assert!(h.contains("IDF1 &lt;60&gt;") && h.contains("<th>a b#2</th>"));
        assert!(h.contains(r##"<a href="#MOT17-09">"##) && h.contains(r#"<h2 id="MOT17-09">"#));
    }

    #[test]
    fn a_comparison_colours_gains_and_losses_and_wraps_its_legend() {
        use Change::*;
        let c = Comparison {
            frames: 6,
            tracks: vec![tnt_mot::metrics::timeline::GtChange {
                id: 3,
                boxes: vec![
                    (0, Both),
                    (1, Both),
                    (2, Lost),
                    (3, Gained),
                    (4, Gained),
                    (5, Neither),
                ],
                new_switches: vec![5],
                gone_switches: vec![2, 4],
            }],
        };
        let svg = comparison_svg(&c, "MOT17-09", 1, (0.5, 0.625), ("base", "new"));
        assert!(svg.contains("MOT17-09: IDF1 50.00 \u{2192} 62.50, 1 gt identities, 6 gt boxes"));
        for (colour, n) in [(BOTH, 1), (GAINED, 1), (LOST, 1), (NEITHER, 1)] {
            assert_eq!(
                svg.matches(&format!(r#"fill="{colour}"/>"#)).count(),
                n + 1,
                "{colour}: {svg}"
            );
        }
        assert_eq!(
            svg.matches(&format!(r#"fill="{NEW_SWITCH}"/>"#)).count(),
            1 + 1
        );
        assert_eq!(
            svg.matches(&format!(r#"fill="{GONE_SWITCH}"/>"#)).count(),
            2 + 1
        );
        assert!(svg.contains("kept by new only: 2") && svg.contains("switch in base only: 2"));
        // Six entries do not fit one line of the axis' width: the rows start one line lower.
        assert!(svg.contains(r#"y="50" width="12""#), "{svg}");
        assert!(svg.contains(r#"y="82.00""#), "{svg}");
    }
}
