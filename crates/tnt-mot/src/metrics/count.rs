//! TrackEval's `Count` metric: boxes and identities on each side after preprocessing.

use super::preprocess::SeqData;

/// Box and identity counts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Count {
    /// Tracker boxes.
    pub dets: i64,
    /// Gt boxes.
    pub gt_dets: i64,
    /// Tracker identities.
    pub ids: i64,
    /// Gt identities.
    pub gt_ids: i64,
    /// Frames scored.
    pub frames: i64,
}

impl Count {
    /// Counts one preprocessed sequence.
    pub fn eval(d: &SeqData) -> Count {
        Count {
            dets: d.num_tracker_dets as i64,
            gt_dets: d.num_gt_dets as i64,
            ids: d.num_tracker_ids as i64,
            gt_ids: d.num_gt_ids as i64,
            frames: d.num_timesteps as i64,
        }
    }

    /// Sums sequences.
    pub fn combine<'a>(all: impl IntoIterator<Item = &'a Count>) -> Count {
        let mut r = Count::default();
        for c in all {
            r.dets += c.dets;
            r.gt_dets += c.gt_dets;
            r.ids += c.ids;
            r.gt_ids += c.gt_ids;
            r.frames += c.frames;
        }
        r
    }
}
