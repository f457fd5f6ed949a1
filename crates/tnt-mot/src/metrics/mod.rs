//! The official MOT metrics, one file per metric as in TrackEval, over preprocessed sequences.

pub mod assign;
pub mod breakdown;
pub mod clear;
pub mod count;
pub mod hota;
pub mod identity;
pub mod numpy;
pub mod pairs;
pub mod preprocess;
pub mod similarity;
pub mod timeline;

pub use clear::Clear;
pub use count::Count;
pub use hota::{alphas, Hota, NUM_ALPHAS};
pub use identity::Identity;
pub use preprocess::{preprocess, Benchmark, SeqData, Timestep};

/// A metric value: a count or a ratio/score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// An integer count.
    Int(i64),
    /// A real-valued score (ratios are fractions in 0..1).
    Float(f64),
}

impl Value {
    /// The value as f64.
    pub fn as_f64(self) -> f64 {
        match self {
            Value::Int(i) => i as f64,
            Value::Float(f) => f,
        }
    }
}

/// All metrics of one sequence or of a combination of sequences.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// HOTA family.
    pub hota: Hota,
    /// CLEAR MOT.
    pub clear: Clear,
    /// Identity (IDF1).
    pub identity: Identity,
    /// Counts.
    pub count: Count,
}

/// The mean over alphas: how the HOTA family's per-alpha arrays are reported as one number.
pub fn mean(a: &[f64]) -> f64 {
    a.iter().sum::<f64>() / a.len() as f64
}

impl Metrics {
    /// Computes every metric on one preprocessed sequence.
    pub fn eval(d: &SeqData) -> Metrics {
        Metrics {
            hota: Hota::eval(d),
            clear: Clear::eval(d),
            identity: Identity::eval(d),
            count: Count::eval(d),
        }
    }

    /// Combines sequences exactly as TrackEval's `combine_sequences` does.
    pub fn combine(all: &[Metrics]) -> Metrics {
        Metrics::combine_refs(&all.iter().collect::<Vec<_>>())
    }

    /// [`Metrics::combine`] over borrowed metrics (a resample's blocks, without copying them).
    pub fn combine_refs(all: &[&Metrics]) -> Metrics {
        Metrics {
            hota: Hota::combine(all.iter().map(|m| &m.hota)),
            clear: Clear::combine(all.iter().map(|m| &m.clear)),
            identity: Identity::combine(all.iter().map(|m| &m.identity)),
            count: Count::combine(all.iter().map(|m| &m.count)),
        }
    }

    /// The scalar summary, in TrackEval's names and order: HOTA family (means over alphas), CLEAR, Identity, Count.
    pub fn summary(&self) -> Vec<(&'static str, Value)> {
        use Value::{Float as F, Int as I};
        let h = &self.hota;
        let c = &self.clear;
        let i = &self.identity;
        let n = &self.count;
        vec![
            ("HOTA", F(mean(&h.hota))),
            ("DetA", F(mean(&h.det_a))),
            ("AssA", F(mean(&h.ass_a))),
            ("DetRe", F(mean(&h.det_re))),
            ("DetPr", F(mean(&h.det_pr))),
            ("AssRe", F(mean(&h.ass_re))),
            ("AssPr", F(mean(&h.ass_pr))),
            ("LocA", F(mean(&h.loc_a))),
            ("OWTA", F(mean(&h.owta))),
            ("HOTA(0)", F(h.hota0())),
            ("LocA(0)", F(h.loca0())),
            ("HOTALocA(0)", F(h.hota0() * h.loca0())),
            ("MOTA", F(c.mota)),
            ("MOTP", F(c.motp)),
            ("MODA", F(c.moda)),
            ("CLR_Re", F(c.re)),
            ("CLR_Pr", F(c.pr)),
            ("MTR", F(c.mtr)),
            ("PTR", F(c.ptr)),
            ("MLR", F(c.mlr)),
            ("sMOTA", F(c.smota)),
            ("CLR_F1", F(c.f1)),
            ("FP_per_frame", F(c.fp_per_frame)),
            ("MOTAL", F(c.motal)),
            ("MOTP_sum", F(c.motp_sum)),
            ("CLR_TP", I(c.tp)),
            ("CLR_FN", I(c.fn_)),
            ("CLR_FP", I(c.fp)),
            ("IDSW", I(c.idsw)),
            ("MT", I(c.mt)),
            ("PT", I(c.pt)),
            ("ML", I(c.ml)),
            ("Frag", I(c.frag)),
            ("CLR_Frames", I(c.frames)),
            ("IDF1", F(i.idf1)),
            ("IDR", F(i.idr)),
            ("IDP", F(i.idp)),
            ("IDTP", I(i.idtp)),
            ("IDFN", I(i.idfn)),
            ("IDFP", I(i.idfp)),
            ("Dets", I(n.dets)),
            ("GT_Dets", I(n.gt_dets)),
            ("IDs", I(n.ids)),
            ("GT_IDs", I(n.gt_ids)),
            ("Frames", I(n.frames)),
        ]
    }

    /// The per-alpha arrays in TrackEval's detailed naming (`HOTA___5` .. `HOTA___95`).
    pub fn per_alpha(&self) -> Vec<(String, Value)> {
        let mut out = Vec::with_capacity(12 * NUM_ALPHAS);
        for (name, arr) in self.hota.arrays() {
            let int = name.starts_with("HOTA_");
            for (a, v) in arr.iter().enumerate() {
                let label = format!("{name}___{}", 5 * (a + 1));
                out.push((
                    label,
                    if int {
                        Value::Int(*v as i64)
                    } else {
                        Value::Float(*v)
                    },
                ));
            }
        }
        out
    }

    /// Looks up one scalar by its TrackEval name.
    pub fn get(&self, name: &str) -> Option<Value> {
        self.summary()
            .into_iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v)
    }
}
