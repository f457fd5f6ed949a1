//! Floating-point reductions in numpy's exact order, where a metric's tie-breaking depends on the last bit.

/// `np.sum` of a contiguous array (any shape, flattened) in numpy 2: 0 plus numpy's pairwise sum
/// (blocks of 8 accumulators, 128-element leaves) over the whole array. TrackEval's expectations
/// here were made with numpy 2.4.
pub fn pairwise_sum(a: &[f64]) -> f64 {
    0.0 + pairwise(a)
}

/// numpy 1.x's reduction buffer: a longer array is summed in runs of this many elements.
const NUMPY1_BUFSIZE: usize = 8192;

/// `np.sum` of a contiguous array in numpy 1.x (1.26 checked): the pairwise sum of each run of
/// 8192 elements, the runs added in order (numpy 2 sums the whole array pairwise:
/// [`pairwise_sum`]). py-motmetrics 1.4.0 needs numpy < 2, so its sums follow this order.
pub fn pairwise_sum_numpy1(a: &[f64]) -> f64 {
    let mut res = 0.0;
    for run in a.chunks(NUMPY1_BUFSIZE) {
        res += pairwise(run);
    }
    res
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

/// `np.sum` of a dense row-major array of length `n` that is zero except at `entries` (index,
/// value; indices ascending and below `n`), as numpy 2 sums it: the same bits as
/// [`pairwise_sum`] of the dense array, in time proportional to the entries (the zeros only shape
/// numpy's blocks).
pub fn sparse_pairwise_sum(n: usize, entries: &[(usize, f64)]) -> f64 {
    0.0 + sparse_pairwise(0, n, entries)
}

fn sparse_pairwise(lo: usize, n: usize, e: &[(usize, f64)]) -> f64 {
    if e.is_empty() {
        return 0.0;
    }
    if n < 8 {
        let mut res = 0.0;
        for &(_, v) in e {
            res += v;
        }
        res
    } else if n <= 128 {
        // Eight lanes over the whole blocks of 8 (a lane that starts at 0 adds its first value
        // exactly), then the tail one by one.
        let blocked = n - (n % 8);
        let mut r = [0.0f64; 8];
        let mut k = 0;
        while k < e.len() && e[k].0 - lo < blocked {
            r[(e[k].0 - lo) % 8] += e[k].1;
            k += 1;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for &(_, v) in &e[k..] {
            res += v;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        let split = e.partition_point(|&(i, _)| i < lo + n2);
        sparse_pairwise(lo, n2, &e[..split]) + sparse_pairwise(lo + n2, n - n2, &e[split..])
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

    #[test]
    fn sparse_is_the_dense_sum_bit_for_bit() {
        // Awkward values at scattered places in arrays of every kind of size (leaf, blocked leaf,
        // recursion with remainders).
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for n in [
            1usize, 5, 8, 13, 64, 127, 128, 129, 300, 1000, 8191, 8193, 50_000,
        ] {
            let mut dense = vec![0.0f64; n];
            for _ in 0..(n / 3).max(1) {
                let i = (next() % n as u64) as usize;
                dense[i] = (next() % 1000) as f64 / 7.0 + 1e-3 * (next() % 97) as f64;
            }
            let entries: Vec<(usize, f64)> = dense
                .iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(i, v)| (i, *v))
                .collect();
            assert_eq!(
                sparse_pairwise_sum(n, &entries).to_bits(),
                pairwise_sum(&dense).to_bits(),
                "n = {n}"
            );
        }
    }

    #[test]
    fn numpy1_sums_runs_of_8192() {
        // Values whose pairwise and run-by-run sums differ in the last bit.
        let a: Vec<f64> = (0..20_000)
            .map(|i| ((i * 7919) % 1000) as f64 * 1.1e-3 + 1e-7 * i as f64)
            .collect();
        let runs = pairwise(&a[..8192]) + pairwise(&a[8192..16384]) + pairwise(&a[16384..]);
        assert_eq!(pairwise_sum_numpy1(&a).to_bits(), (0.0 + runs).to_bits());
        assert_eq!(pairwise_sum_numpy1(&a[..8192]), pairwise_sum(&a[..8192]));
        assert_ne!(
            pairwise_sum_numpy1(&a),
            pairwise_sum(&a),
            "pick values that tell them apart"
        );
    }
}
