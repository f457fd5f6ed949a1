//! A sparse index of (gt id, tracker id) pairs that ever overlap, so per-pair accumulators take memory
//! proportional to the detections rather than to gt ids x tracker ids.

use super::preprocess::SeqData;

/// Sorted, de-duplicated `(gt << 32) | tracker` keys of every pair with IoU above `min_sim` in some frame.
pub struct PairIndex {
    keys: Vec<u64>,
}

#[inline]
fn key(g: u32, t: u32) -> u64 {
    ((g as u64) << 32) | t as u64
}

impl PairIndex {
    /// Collects the pairs whose IoU is `> min_sim` (strictly) in at least one timestep.
    pub fn build(d: &SeqData, min_sim: f64) -> PairIndex {
        let mut keys = Vec::new();
        let mut buf = Vec::new();
        for t in 0..d.num_timesteps {
            let ts = d.timestep(t, &mut buf);
            let m = ts.trk_ids.len();
            for (i, &g) in ts.gt_ids.iter().enumerate() {
                for (j, &t) in ts.trk_ids.iter().enumerate() {
                    if ts.sim[i * m + j] > min_sim {
                        keys.push(key(g, t));
                    }
                }
            }
        }
        keys.sort_unstable();
        keys.dedup();
        PairIndex { keys }
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether there are no pairs.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// Position of pair `(g, t)`, if indexed.
    #[inline]
    pub fn find(&self, g: u32, t: u32) -> Option<usize> {
        self.keys.binary_search(&key(g, t)).ok()
    }

    /// The `(gt, tracker)` ids of pair `p`.
    #[inline]
    pub fn ids(&self, p: usize) -> (usize, usize) {
        let k = self.keys[p];
        ((k >> 32) as usize, (k & 0xffff_ffff) as usize)
    }
}
