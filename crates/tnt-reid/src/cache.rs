//! The on-disk embedding cache: one file per sequence, detection file and model, keyed by a hash of
//! the detection file's bytes, the frame images' names and sizes, the model's weights and the crop
//! rules, so `tnt track` computes a sequence's embeddings once and recomputes them when any of those
//! change.
//!
//! A file may hold only some of the rows (those a run needed; the others are zeros), with a
//! mask of the rows it holds; a later run computes the rows it needs and lacks, and writes the
//! union back.
//!
//! Layout: magic `TNTEMB02`, u32 dimension, u64 rows, u64 key, rows bytes of mask (1: the row is
//! held), then rows x dimension f32, all little-endian. Files of the first layout (`TNTEMB01`:
//! no mask, every row held) are still read. Written atomically.

use std::path::{Path, PathBuf};

use crate::error::{io_err, ReidError, Result};

const MAGIC: &[u8; 8] = b"TNTEMB02";
/// The first layout, without a mask (every row held).
const MAGIC_V1: &[u8; 8] = b"TNTEMB01";
/// Bumped whenever cropping or the network's numerics change, so old caches are not reused.
pub const CROP_VERSION: u32 = 1;

/// 64-bit FNV-1a, a small stable hash for cache keys (not for security).
#[derive(Debug, Clone)]
pub struct Fnv(u64);

impl Fnv {
    /// A fresh hasher.
    pub fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fnv {
    fn default() -> Self {
        Self::new()
    }
}

/// The cache key of a sequence's embeddings.
pub fn cache_key(det_bytes: &[u8], images: &[(String, u64)], model: u64) -> u64 {
    let mut h = Fnv::new();
    h.write(&CROP_VERSION.to_le_bytes());
    h.write(&model.to_le_bytes());
    h.write(&(det_bytes.len() as u64).to_le_bytes());
    h.write(det_bytes);
    for (name, len) in images {
        h.write(name.as_bytes());
        h.write(&len.to_le_bytes());
    }
    h.finish()
}

/// The cache file for sequence `seq`, detection file stem `det` and `key` in `dir`.
pub fn cache_path(dir: &Path, seq: &str, det: &str, key: u64) -> PathBuf {
    dir.join(format!("{seq}.{det}.{key:016x}.emb"))
}

/// Reads a cache file: its rows (zeros where not held) and which rows it holds; `Ok(None)` when it
/// does not exist. A file with a different key, dimension or row count than expected is `Ok(None)`
/// too (stale); a damaged one is an error.
pub fn read(
    path: &Path,
    key: u64,
    rows: usize,
    dim: usize,
) -> Result<Option<(Vec<f32>, Vec<bool>)>> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io_err(path)(e)),
    };
    let bad = |reason: &str| ReidError::Cache {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    if bytes.len() < 28 || (&bytes[..8] != MAGIC && &bytes[..8] != MAGIC_V1) {
        return Err(bad("bad header"));
    }
    let masked = &bytes[..8] == MAGIC;
    let d = u32::from_le_bytes(bytes[8..12].try_into().unwrap_or([0; 4])) as usize;
    let n = u64::from_le_bytes(bytes[12..20].try_into().unwrap_or([0; 8])) as usize;
    let k = u64::from_le_bytes(bytes[20..28].try_into().unwrap_or([0; 8]));
    if k != key || d != dim || n != rows {
        return Ok(None);
    }
    let (mask, body) = if masked {
        if bytes.len() < 28 + n {
            return Err(bad("truncated"));
        }
        let m = &bytes[28..28 + n];
        if m.iter().any(|&b| b > 1) {
            return Err(bad("bad row mask"));
        }
        (m.iter().map(|&b| b == 1).collect(), &bytes[28 + n..])
    } else {
        (vec![true; n], &bytes[28..])
    };
    if body.len() != n * d * 4 {
        return Err(bad("truncated"));
    }
    let v: Vec<f32> = body
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    if v.iter().any(|x| !x.is_finite()) {
        return Err(bad("non-finite value"));
    }
    Ok(Some((v, mask)))
}

/// Writes a cache file atomically (creating its folder): `data` (`held.len()` rows of `dim`) and
/// which of its rows are held.
pub fn write(path: &Path, key: u64, dim: usize, data: &[f32], held: &[bool]) -> Result<()> {
    debug_assert_eq!(data.len(), held.len() * dim);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    let mut bytes = Vec::with_capacity(28 + held.len() + data.len() * 4);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(dim as u32).to_le_bytes());
    bytes.extend_from_slice(&(held.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&key.to_le_bytes());
    bytes.extend(held.iter().map(|&h| h as u8));
    for x in data {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    tnt_mot::records::write_atomic(path, &bytes)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_stale_and_damaged() {
        let dir = tempfile::tempdir().unwrap();
        let p = cache_path(dir.path(), "S", "det", 7);
        assert!(read(&p, 7, 2, 3).unwrap().is_none());
        let data = [1.0, 2.0, 3.0, 0.0, 0.0, 0.0];
        write(&p, 7, 3, &data, &[true, false]).unwrap();
        assert_eq!(
            read(&p, 7, 2, 3).unwrap().unwrap(),
            (data.to_vec(), vec![true, false])
        );
        // Another key, row count or dimension: stale, recompute.
        assert!(read(&p, 8, 2, 3).unwrap().is_none());
        assert!(read(&p, 7, 3, 3).unwrap().is_none());
        // Truncated: an error naming the file.
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() - 4]).unwrap();
        let e = read(&p, 7, 2, 3).unwrap_err().to_string();
        assert!(e.contains("S.det.") && e.contains("truncated"), "{e}");
        // A mask byte other than 0 or 1.
        let mut m = bytes.clone();
        m[29] = 7;
        std::fs::write(&p, &m).unwrap();
        let e = read(&p, 7, 2, 3).unwrap_err().to_string();
        assert!(e.contains("mask"), "{e}");
        std::fs::write(&p, b"garbage").unwrap();
        assert!(read(&p, 7, 2, 3).is_err());
        // The first layout (no mask) holds every row.
        let mut v1 = Vec::new();
        v1.extend_from_slice(MAGIC_V1);
        v1.extend_from_slice(&3u32.to_le_bytes());
        v1.extend_from_slice(&2u64.to_le_bytes());
        v1.extend_from_slice(&7u64.to_le_bytes());
        for x in [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0] {
            v1.extend_from_slice(&x.to_le_bytes());
        }
        std::fs::write(&p, &v1).unwrap();
        assert_eq!(
            read(&p, 7, 2, 3).unwrap().unwrap(),
            (vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0], vec![true, true])
        );
    }

    #[test]
    fn key_changes_with_every_input() {
        let imgs = vec![("000001.jpg".to_string(), 10u64)];
        let k = cache_key(b"1,-1,0,0,1,1,1", &imgs, 5);
        assert_ne!(k, cache_key(b"1,-1,0,0,1,1,2", &imgs, 5));
        assert_ne!(k, cache_key(b"1,-1,0,0,1,1,1", &imgs, 6));
        let imgs2 = vec![("000001.jpg".to_string(), 11u64)];
        assert_ne!(k, cache_key(b"1,-1,0,0,1,1,1", &imgs2, 5));
        assert_eq!(k, cache_key(b"1,-1,0,0,1,1,1", &imgs, 5));
    }
}
