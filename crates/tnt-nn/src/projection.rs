//! The fixed linear map from re-ID embeddings to a network's appearance rows, stored in the model
//! file so that a model always reads embeddings the way it was trained.

use crate::error::{NnError, Result};

/// Tensor name of the projection's input mean `[input]`.
pub const MEAN_TENSOR: &str = "app_proj.mean";
/// Tensor name of the projection's basis `[rows, input]`.
pub const BASIS_TENSOR: &str = "app_proj.basis";

/// Appearance rows from an embedding: `rows = basis · (e − mean)` (e.g. whitened PCA).
#[derive(Clone, Debug, PartialEq)]
pub struct Projection {
    /// Embedding size it reads (512 for the Market-1501 network).
    pub input: usize,
    /// Rows it writes (the network's d).
    pub rows: usize,
    /// `input` values subtracted first.
    pub mean: Vec<f32>,
    /// `rows x input` values, row-major.
    pub basis: Vec<f32>,
}

impl Projection {
    /// Checks the sizes and that every value is finite.
    pub fn new(input: usize, rows: usize, mean: Vec<f32>, basis: Vec<f32>) -> Result<Self> {
        if input == 0 || rows == 0 {
            return Err(NnError::Config(format!(
                "appearance projection {input} -> {rows} must have positive sizes"
            )));
        }
        if mean.len() != input {
            return Err(NnError::ShapeMismatch {
                tensor: MEAN_TENSOR.into(),
                expected: vec![input],
                found: vec![mean.len()],
            });
        }
        if basis.len() != rows * input {
            return Err(NnError::ShapeMismatch {
                tensor: BASIS_TENSOR.into(),
                expected: vec![rows, input],
                found: vec![basis.len()],
            });
        }
        if mean.iter().chain(&basis).any(|v| !v.is_finite()) {
            return Err(NnError::Config(
                "appearance projection holds a non-finite value".into(),
            ));
        }
        Ok(Projection {
            input,
            rows,
            mean,
            basis,
        })
    }

    /// Writes the `rows` projected values of embedding `e` (`input` values) into `out`.
    pub fn project(&self, e: &[f32], out: &mut [f32]) {
        debug_assert_eq!(e.len(), self.input);
        for (o, b) in out.iter_mut().zip(self.basis.chunks_exact(self.input)) {
            let mut s = 0.0f32;
            for ((x, m), w) in e.iter().zip(&self.mean).zip(b) {
                s += (x - m) * w;
            }
            *o = s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projects_centred_rows_and_checks_shapes() {
        let p = Projection::new(
            3,
            2,
            vec![1.0, 0.0, 0.0],
            vec![1.0, 0.0, 0.0, 0.0, 2.0, 1.0],
        )
        .unwrap();
        let mut out = [0.0; 2];
        p.project(&[2.0, 1.0, 3.0], &mut out);
        assert_eq!(out, [1.0, 5.0]);
        assert!(Projection::new(3, 2, vec![0.0; 2], vec![0.0; 6]).is_err());
        assert!(Projection::new(3, 2, vec![0.0; 3], vec![0.0; 5]).is_err());
        assert!(Projection::new(3, 1, vec![f32::NAN, 0.0, 0.0], vec![0.0; 3]).is_err());
    }
}
