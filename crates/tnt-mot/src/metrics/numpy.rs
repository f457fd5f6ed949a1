//! Floating-point reductions in numpy's exact order, where a metric's tie-breaking depends on the last bit.

/// `np.sum` along a contiguous axis: 0 plus numpy's pairwise sum (blocks of 8 accumulators, 128-element leaves).
pub fn pairwise_sum(a: &[f64]) -> f64 {
    0.0 + pairwise(a)
}

fn pairwise(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        let mut res = 0.0;
        for &v in a {
            res += v;
        }
        res
    } else if n <= 128 {
        let mut r = [a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]];
        let mut i = 8;
        while i < n - (n % 8) {
            for j in 0..8 {
                r[j] += a[i + j];
            }
            i += 8;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        while i < n {
            res += a[i];
            i += 1;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        pairwise(&a[..n2]) + pairwise(&a[n2..])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_is_sequential() {
        let v = [0.1, 0.2, 0.3];
        assert_eq!(pairwise_sum(&v), (0.1 + 0.2) + 0.3);
    }

    #[test]
    fn blocked_order() {
        let v: Vec<f64> = (0..11).map(|i| 0.1 * i as f64 + 1e-3).collect();
        let mut r = [0.0; 8];
        r.copy_from_slice(&v[..8]);
        let mut want = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for x in &v[8..] {
            want += x;
        }
        assert_eq!(pairwise_sum(&v), want);
    }
}
