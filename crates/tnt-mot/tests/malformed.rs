//! Every malformed-input error names the file, the line and what was wrong; no input panics.

use std::path::Path;

use proptest::prelude::*;
use tnt_mot::records::{parse_detections, parse_gt, parse_tracks, GtLayout};
use tnt_mot::{LineError, MotError, SeqInfo};

fn line_err(r: Result<impl std::fmt::Debug, MotError>) -> (String, usize, LineError) {
    match r {
        Err(MotError::Line { path, line, kind }) => (path.display().to_string(), line, kind),
        other => panic!("expected a line error, got {other:?}"),
    }
}

const P: &str = "seq/gt/gt.txt";

#[test]
fn non_numeric_field() {
    let (path, line, kind) = line_err(parse_tracks(
        b"1,1,1,1,1,1,1,-1,-1,-1\n2,1,abc,1,1,1,1,-1,-1,-1\n",
        Path::new(P),
        Some(5),
    ));
    assert_eq!((path.as_str(), line), (P, 2));
    assert!(
        matches!(&kind, LineError::NotNumeric { column: 3, name: "x", field } if field == "abc"),
        "{kind:?}"
    );
    let msg = MotError::Line {
        path: P.into(),
        line,
        kind,
    }
    .to_string();
    assert_eq!(msg, "seq/gt/gt.txt:2: column 3 (x): `abc` is not a number");
}

#[test]
fn nan_and_infinite_values() {
    for bad in ["nan", "NaN", "inf", "-inf", "infinity", "1e999"] {
        let text = format!("1,-1,{bad},1,1,1,0.9\n");
        let (_, line, kind) = line_err(parse_detections(text.as_bytes(), Path::new(P), None));
        assert_eq!(line, 1);
        assert!(
            matches!(kind, LineError::NonFinite { column: 3, .. }),
            "{bad}: {kind:?}"
        );
        assert!(kind.to_string().contains("not a finite number"));
    }
}

#[test]
fn non_positive_size() {
    for (w, h) in [("0", "5"), ("5", "-1"), ("-2", "-2")] {
        let text = format!("1,1,0,0,{w},{h},1,1,1\n");
        let (_, _, kind) = line_err(parse_gt(
            text.as_bytes(),
            Path::new(P),
            GtLayout::Mot17,
            Some(1),
        ));
        assert!(
            matches!(kind, LineError::NonPositiveSize { .. }),
            "{kind:?}"
        );
        assert!(kind.to_string().contains("must be > 0"));
    }
}

#[test]
fn frame_outside_sequence() {
    for frame in ["0", "11", "-3"] {
        let text = format!("{frame},1,0,0,1,1,1,-1,-1,-1\n");
        let (_, _, kind) = line_err(parse_tracks(text.as_bytes(), Path::new(P), Some(10)));
        assert!(
            matches!(kind, LineError::FrameOutOfRange { seq_length: 10, .. }),
            "{kind:?}"
        );
        assert!(kind.to_string().contains("outside 1..=10"));
    }
    // Without a seqLength, a frame beyond MAX_FRAMES is refused by line, not allocated for.
    let text = format!(
        "1,1,0,0,1,1\n{},1,0,0,1,1\n",
        u64::from(tnt_mot::MAX_FRAMES) + 1
    );
    let (_, line, kind) = line_err(parse_tracks(text.as_bytes(), Path::new(P), None));
    assert_eq!(line, 2);
    assert!(
        matches!(
            kind,
            LineError::FrameTooLarge {
                max: tnt_mot::MAX_FRAMES,
                ..
            }
        ),
        "{kind:?}"
    );
    assert!(
        kind.to_string().contains("check the frame column"),
        "{kind}"
    );
    let at_most = format!("{},1,0,0,1,1\n", tnt_mot::MAX_FRAMES);
    assert!(parse_tracks(at_most.as_bytes(), Path::new(P), None).is_ok());
    let (_, _, kind) = line_err(parse_tracks(b"1.5,1,0,0,1,1\n", Path::new(P), Some(10)));
    assert!(
        matches!(kind, LineError::NotInteger { column: 1, .. }),
        "{kind:?}"
    );
}

#[test]
fn duplicated_id_in_a_frame() {
    let text = b"1,4,0,0,1,1,1,-1,-1,-1\n2,4,0,0,1,1,1,-1,-1,-1\n1,5,0,0,1,1,1,-1,-1,-1\n1,4,3,3,1,1,1,-1,-1,-1\n";
    let (path, line, kind) = line_err(parse_tracks(text, Path::new("trk/MOT17-02.txt"), Some(3)));
    assert_eq!((path.as_str(), line), ("trk/MOT17-02.txt", 4));
    assert_eq!(
        kind,
        LineError::DuplicateId {
            id: 4,
            frame: 1,
            first_line: 1
        }
    );
    assert_eq!(
        kind.to_string(),
        "id 4 appears twice in frame 1 (first on line 1)"
    );
    // Ground truth gets the same check.
    let gt = b"1,4,0,0,1,1,1,1,1\n1,4,0,0,1,1,1,1,1\n";
    assert!(matches!(
        line_err(parse_gt(gt, Path::new(P), GtLayout::Mot17, None)).2,
        LineError::DuplicateId { .. }
    ));
}

#[test]
fn too_few_columns_and_bad_text() {
    let (_, _, kind) = line_err(parse_detections(b"1,-1,1,2,3,4\n", Path::new(P), None));
    assert!(
        matches!(
            kind,
            LineError::TooFewColumns {
                expected: 7,
                found: 6,
                ..
            }
        ),
        "{kind:?}"
    );
    let (_, _, kind) = line_err(parse_gt(
        b"1,1,1,1,1,1,1,1\n",
        Path::new(P),
        GtLayout::Mot17,
        None,
    ));
    assert!(
        matches!(kind, LineError::TooFewColumns { expected: 9, .. }),
        "{kind:?}"
    );
    let (_, line, kind) = line_err(parse_tracks(
        b"1,1,1,1,1,1\n\xff\xfe,1\n",
        Path::new(P),
        None,
    ));
    assert_eq!((line, kind), (2, LineError::NotUtf8));
    let (_, _, kind) = line_err(parse_tracks(b"1,1,1,1,1,1,1,3\n", Path::new(P), None));
    assert!(
        matches!(kind, LineError::NonPedestrianClass { class: 3 }),
        "{kind:?}"
    );
}

#[test]
fn missing_seqinfo_keys() {
    let e = SeqInfo::parse(
        b"[Sequence]\nname=X\nframeRate=30\n",
        Path::new("X/seqinfo.ini"),
        "X",
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "X/seqinfo.ini: missing required key `seqLength` in [Sequence]"
    );
    let e = SeqInfo::parse(
        b"[Sequence]\nseqLength=5\n",
        Path::new("X/seqinfo.ini"),
        "X",
    )
    .unwrap();
    assert_eq!(
        e.image_size().unwrap_err().to_string(),
        "X/seqinfo.ini: missing key `imWidth` in [Sequence]"
    );
    let e =
        SeqInfo::parse(b"[Sequence]\nseqLength\n", Path::new("X/seqinfo.ini"), "X").unwrap_err();
    assert!(e.to_string().contains("expected `key=value`"), "{e}");
}

#[test]
fn missing_files_name_the_path() {
    let e = tnt_mot::records::load_tracks(Path::new("/nonexistent/t.txt"), None).unwrap_err();
    assert!(e.to_string().starts_with("/nonexistent/t.txt: "), "{e}");
    let e = tnt_mot::discover(Path::new("/nonexistent"), None).unwrap_err();
    assert!(e.to_string().contains("/nonexistent"), "{e}");
}

#[test]
fn a_folder_with_detections_but_no_seqinfo_is_told_how_to_go_on() {
    let dir = std::env::temp_dir().join(format!("tnt-noseqinfo-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("det")).unwrap();
    let e = tnt_mot::discover(&dir, None).unwrap_err().to_string();
    assert!(
        e.ends_with("(a sequence is a folder with a seqinfo.ini)"),
        "{e}"
    );
    std::fs::write(dir.join("det/det.txt"), "1,-1,10,10,50,100,0.9\n").unwrap();
    let e = tnt_mot::discover(&dir, None).unwrap_err().to_string();
    assert!(e.contains("has det/det.txt but no seqinfo.ini"), "{e}");
    assert!(e.contains("det/det.txt --image-size WxH"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400), len in proptest::option::of(1u32..50)) {
        let p = Path::new("fuzz.txt");
        let _ = parse_detections(&bytes, p, len);
        let _ = parse_gt(&bytes, p, GtLayout::Mot17, len);
        let _ = parse_gt(&bytes, p, GtLayout::Mot15, len);
        let _ = tnt_mot::records::detect_gt_layout(&bytes);
        let _ = SeqInfo::parse(&bytes, p, "x");
        if let Ok(s) = std::str::from_utf8(&bytes) { let _ = tnt_mot::FrameSel::parse(s); }
        if let (Ok(t), Some(n)) = (parse_tracks(&bytes, p, len), len) {
            let d = tnt_mot::metrics::preprocess(&[], &t, n as usize, tnt_mot::Benchmark::Mot17).unwrap();
            let _ = tnt_mot::Metrics::eval(&d);
        }
    }

    #[test]
    fn numeric_looking_lines_never_panic(lines in proptest::collection::vec(
        proptest::collection::vec(prop_oneof![Just("1".to_string()), Just("-1".to_string()), Just("0".to_string()),
            Just("1e308".to_string()), Just("nan".to_string()), Just("".to_string()), Just("3.5".to_string()),
            Just("99999999999999999999".to_string()), (-5i64..50).prop_map(|v| v.to_string())], 0..12), 0..20),
        sep in prop_oneof![Just(","), Just(" "), Just(", ")]) {
        let text: String = lines.iter().map(|l| l.join(sep) + "\n").collect();
        let p = Path::new("fuzz.txt");
        for len in [None, Some(3u32)] {
            let _ = parse_detections(text.as_bytes(), p, len);
            let _ = parse_gt(text.as_bytes(), p, GtLayout::Mot17, len);
            if let Ok(g) = parse_gt(text.as_bytes(), p, GtLayout::Mot15, Some(3)) {
                if let Ok(t) = parse_tracks(text.as_bytes(), p, Some(3)) {
                    let d = tnt_mot::metrics::preprocess(&g, &t, 3, tnt_mot::Benchmark::Mot15).unwrap();
                    let _ = tnt_mot::Metrics::eval(&d);
                }
            }
        }
    }
}
