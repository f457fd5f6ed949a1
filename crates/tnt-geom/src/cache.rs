//! A sequence's camera-motion estimates on disk, keyed by what they depend on (the caller's key: the
//! frames, the detection boxes and the options), written atomically. A file may hold only some of
//! the frame pairs (those a run needed): a pair not estimated is stored with the kind code 255.
//!
//! Layout: magic `TNTCAM02`, u64 key, u32 pairs, then per pair one record: kind code, whether F is
//! given, H and F (9 f64 each, row order), and three u32 counts, all little-endian. Files of the
//! first layout (`TNTCAM01`, every pair estimated) are still read.

use std::path::Path;

use crate::estimate::{MotionKind, PairMotion};
use crate::{GeomError, Mat3};

const MAGIC: &[u8; 8] = b"TNTCAM02";
/// The first layout: the same records, every pair estimated.
const MAGIC_V1: &[u8; 8] = b"TNTCAM01";
/// The kind code of a pair that was not estimated.
const NOT_HELD: u8 = 255;
const RECORD: usize = 2 + 18 * 8 + 3 * 4;

fn put_mat(buf: &mut Vec<u8>, m: &Mat3) {
    for r in 0..3 {
        for c in 0..3 {
            buf.extend_from_slice(&m[(r, c)].to_le_bytes());
        }
    }
}

fn get_mat(b: &[u8]) -> Mat3 {
    let v = |i: usize| f64::from_le_bytes(b[8 * i..8 * i + 8].try_into().unwrap_or([0; 8]));
    Mat3::new(v(0), v(1), v(2), v(3), v(4), v(5), v(6), v(7), v(8))
}

/// Writes `motions` (`None`: a pair not estimated) under `key` to `path` atomically, creating its
/// folder ([`tnt_mot::records::write_atomic`]).
pub fn save(path: &Path, key: u64, motions: &[Option<PairMotion>]) -> Result<(), GeomError> {
    let mut buf = Vec::with_capacity(20 + RECORD * motions.len());
    buf.extend_from_slice(MAGIC);
    buf.extend_from_slice(&key.to_le_bytes());
    buf.extend_from_slice(&(motions.len() as u32).to_le_bytes());
    for m in motions {
        let Some(m) = m else {
            buf.push(NOT_HELD);
            buf.resize(buf.len() + RECORD - 1, 0);
            continue;
        };
        buf.push(m.kind.code());
        buf.push(m.f.is_some() as u8);
        put_mat(&mut buf, &m.h);
        put_mat(&mut buf, &m.f.unwrap_or_else(Mat3::zeros));
        for v in [m.matches, m.h_inliers, m.f_inliers] {
            buf.extend_from_slice(&v.to_le_bytes());
        }
    }
    tnt_mot::records::write_atomic(path, &buf).map_err(|e| match e {
        tnt_mot::MotError::Io { path, source } => GeomError::Io { path, source },
        other => GeomError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(other.to_string()),
        },
    })
}

/// The estimates stored at `path` if its key is `key` (`None` for a pair not estimated); `Ok(None)`
/// when the file is missing or was made for another key; an error when it is damaged.
pub fn load(path: &Path, key: u64) -> Result<Option<Vec<Option<PairMotion>>>, GeomError> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => {
            return Err(GeomError::Io {
                path: path.to_path_buf(),
                source,
            })
        }
    };
    let bad = |msg: &str| GeomError::Cache {
        path: path.to_path_buf(),
        msg: msg.to_string(),
    };
    if bytes.len() < 20 || (&bytes[..8] != MAGIC && &bytes[..8] != MAGIC_V1) {
        return Err(bad("not a tnt camera-motion file"));
    }
    if u64::from_le_bytes(bytes[8..16].try_into().unwrap_or([0; 8])) != key {
        return Ok(None);
    }
    let n = u32::from_le_bytes(bytes[16..20].try_into().unwrap_or([0; 4])) as usize;
    if bytes.len() != 20 + n * RECORD {
        return Err(bad("truncated"));
    }
    let mut out = Vec::with_capacity(n);
    let partial = &bytes[..8] == MAGIC;
    for r in bytes[20..].chunks_exact(RECORD) {
        if partial && r[0] == NOT_HELD {
            out.push(None);
            continue;
        }
        let kind = MotionKind::from_code(r[0]).ok_or_else(|| bad("unknown motion kind"))?;
        let u =
            |i: usize| u32::from_le_bytes(r[146 + 4 * i..150 + 4 * i].try_into().unwrap_or([0; 4]));
        out.push(Some(PairMotion {
            kind,
            h: get_mat(&r[2..74]),
            f: (r[1] == 1).then(|| get_mat(&r[74..146])),
            matches: u(0),
            h_inliers: u(1),
            f_inliers: u(2),
        }));
    }
    Ok(Some(out))
}
