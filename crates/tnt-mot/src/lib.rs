//! `tnt-mot`: MOTChallenge data (sequences, detections, ground truth, tracker results) and the official
//! multi-object tracking metrics, HOTA, CLEAR MOT and Identity, computed exactly as TrackEval does.
//!
//! This crate has no machine-learning dependencies; every other `tnt` crate builds on it.
#![warn(missing_docs)]

pub mod benchmark;
pub mod bootstrap;
pub mod error;
pub mod eval;
pub mod metrics;
pub mod motmetrics;
pub mod occlude;
pub mod records;
pub mod rng;
pub mod seqinfo;
mod text;

pub use benchmark::{discover, read_seqmap, FrameSel, SeqDir};
pub use error::{LineError, MotError, Result};
pub use eval::{evaluate, tracker_labels, EvalOptions, GtSeq, Numbering, SeqResult, TrackerResult};
pub use metrics::{Benchmark, Metrics, Value};
pub use records::{BBox, Detection, GtLayout, GtRecord, TrackRecord};
pub use seqinfo::SeqInfo;

/// The most frames one sequence may have (`seqLength`, or a bare detection file's last frame);
/// a larger frame number is taken for a typo. (The tracker keeps about 100 bytes per frame of a
/// window with detections, and tracks windows apart across long stretches without any.)
pub const MAX_FRAMES: u32 = 20_000_000;
