//! Typed errors for MOTChallenge input: every error names the file and, where there is one, the line.

use std::path::PathBuf;

/// What was wrong with one line of a MOTChallenge text file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LineError {
    /// The line is not valid UTF-8.
    #[error("the line is not valid UTF-8 text")]
    NotUtf8,
    /// Fewer columns than the format needs.
    #[error("expected at least {expected} columns ({layout}), found {found}")]
    TooFewColumns {
        /// Columns the format needs.
        expected: usize,
        /// Columns present.
        found: usize,
        /// Human description of the layout.
        layout: &'static str,
    },
    /// A field that does not parse as a number.
    #[error("column {column} ({name}): `{field}` is not a number")]
    NotNumeric {
        /// 1-based column.
        column: usize,
        /// Column name.
        name: &'static str,
        /// The offending text (truncated).
        field: String,
    },
    /// NaN or an infinity.
    #[error("column {column} ({name}): `{field}` is not a finite number")]
    NonFinite {
        /// 1-based column.
        column: usize,
        /// Column name.
        name: &'static str,
        /// The offending text.
        field: String,
    },
    /// A field that must be a whole number.
    #[error("column {column} ({name}): `{field}` is not a whole number")]
    NotInteger {
        /// 1-based column.
        column: usize,
        /// Column name.
        name: &'static str,
        /// The offending text.
        field: String,
    },
    /// Width or height is zero or negative.
    #[error("box width and height must be > 0, found w={w} h={h}")]
    NonPositiveSize {
        /// Width found.
        w: f64,
        /// Height found.
        h: f64,
    },
    /// The frame number lies outside the sequence.
    #[error("frame {frame} is outside 1..={seq_length} (seqLength of the sequence)")]
    FrameOutOfRange {
        /// Frame found.
        frame: i64,
        /// Sequence length.
        seq_length: u32,
    },
    /// A frame number beyond [`crate::MAX_FRAMES`] where no `seqLength` bounds the sequence.
    #[error(
        "frame {frame} is beyond {max}, the most frames one sequence may have (without a \
         seqinfo.ini, a file's last frame is its sequence's length: check the frame column)"
    )]
    FrameTooLarge {
        /// Frame found.
        frame: i64,
        /// The limit, [`crate::MAX_FRAMES`].
        max: u32,
    },
    /// One id appears twice in one frame.
    #[error("id {id} appears twice in frame {frame} (first on line {first_line})")]
    DuplicateId {
        /// The id.
        id: i64,
        /// The frame.
        frame: u32,
        /// Line of the first occurrence.
        first_line: usize,
    },
    /// A tracker box with a class other than pedestrian (TrackEval refuses these too).
    #[error("class {class} found; only pedestrians (class 1, or -1 for none) can be evaluated")]
    NonPedestrianClass {
        /// Class found.
        class: i64,
    },
}

/// Any failure reading or writing MOTChallenge data.
#[derive(Debug, thiserror::Error)]
pub enum MotError {
    /// The operating system refused a read or write.
    #[error("{}: {source}", path.display())]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A bad line in a text file.
    #[error("{}:{line}: {kind}", path.display())]
    Line {
        /// File concerned.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What was wrong.
        kind: LineError,
    },
    /// `seqinfo.ini` lacks a key or has a bad value.
    #[error("{}: {msg}", path.display())]
    SeqInfo {
        /// File concerned.
        path: PathBuf,
        /// What was wrong.
        msg: String,
    },
    /// A benchmark layout problem (missing sequence, empty root, bad seqmap...).
    #[error("{}: {msg}", path.display())]
    Layout {
        /// Folder or file concerned.
        path: PathBuf,
        /// What was wrong.
        msg: String,
    },
    /// An invalid request, such as a frame range outside the sequence.
    #[error("{0}")]
    Invalid(String),
}

impl MotError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        MotError::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result alias for this crate.
pub type Result<T, E = MotError> = std::result::Result<T, E>;
