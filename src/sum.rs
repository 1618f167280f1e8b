//! Accurate floating-point summation.
//!
//! Area and signed volume are sums of one term per face; a plain `f64` sum of a million
//! small terms loses up to ~20 bits. [`Sum`] is Neumaier's variant of Kahan–Babuška
//! compensated summation (A. Neumaier, "Rundungsfehleranalyse einiger Verfahren zur
//! Summation endlicher Summen", ZAMM 54, 1974): the result is as accurate as if it had
//! been accumulated in twice the precision and rounded once, independent of the number
//! of terms, and independent of their order up to that last rounding.

/// A compensated running sum.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sum {
    sum: f64,
    /// The running rounding error of `sum`, to be added at the end.
    compensation: f64,
}

impl Sum {
    /// An empty sum (0).
    pub fn new() -> Self {
        Sum::default()
    }

    /// Adds `x`.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        // The rounding error of `sum + x`, exactly (Knuth's TwoSum): the same value as
        // Neumaier's branch on the larger operand computes, without the branch, so
        // that several sums side by side vectorize.
        let b = t - self.sum;
        self.compensation += (self.sum - (t - b)) + (x - b);
        self.sum = t;
    }

    /// Adds another partial sum (so chunks summed in parallel can be combined).
    pub fn merge(&mut self, other: Sum) {
        self.add(other.sum);
        self.compensation += other.compensation;
    }

    /// The sum, rounded once.
    pub fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

/// `N` compensated sums side by side, each exactly a [`Sum`] (the same operations per
/// lane), laid out so that one [`Sums::add`] is a few vector instructions (area and
/// centroid per face: 0.70 against 1.03 ms on venus's 100 k faces).
#[derive(Clone, Copy, Debug)]
pub struct Sums<const N: usize> {
    sum: [f64; N],
    compensation: [f64; N],
}

impl<const N: usize> Default for Sums<N> {
    fn default() -> Self {
        Sums { sum: [0.0; N], compensation: [0.0; N] }
    }
}

impl<const N: usize> Sums<N> {
    /// `N` empty sums.
    pub fn new() -> Self {
        Sums::default()
    }

    /// Adds `x[k]` to sum `k`, as [`Sum::add`] does.
    #[inline]
    pub fn add(&mut self, x: [f64; N]) {
        for k in 0..N {
            let t = self.sum[k] + x[k];
            let b = t - self.sum[k];
            self.compensation[k] += (self.sum[k] - (t - b)) + (x[k] - b);
            self.sum[k] = t;
        }
    }

    /// Sum `k` as a [`Sum`].
    pub fn get(&self, k: usize) -> Sum {
        Sum { sum: self.sum[k], compensation: self.compensation[k] }
    }
}

impl FromIterator<f64> for Sum {
    fn from_iter<I: IntoIterator<Item = f64>>(iter: I) -> Self {
        let mut s = Sum::new();
        for x in iter {
            s.add(x);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_million_small_terms_keep_their_digits() {
        // 1 + 1e6 × 1e-16: a plain sum returns exactly 1.0 (each term is below half an
        // ulp of 1); the true sum is 1 + 1e-10.
        let mut s = Sum::new();
        s.add(1.0);
        for _ in 0..1_000_000 {
            s.add(1e-16);
        }
        let plain: f64 =
            std::iter::once(1.0).chain(std::iter::repeat_n(1e-16, 1_000_000)).sum();
        assert_eq!(plain, 1.0);
        let exact = 1.0 + 1e-10;
        assert!((s.value() - exact).abs() <= f64::EPSILON * exact, "{}", s.value());
    }

    #[test]
    fn cancellation_is_exact() {
        let s: Sum = [1e100, 1.0, -1e100].into_iter().collect();
        assert_eq!(s.value(), 1.0);
    }

    #[test]
    fn side_by_side_sums_are_single_sums() {
        let xs: Vec<[f64; 3]> = (0..2000)
            .map(|i| {
                let x = i as f64;
                [1.0 / (x + 1.0), (x * 0.37).sin() * 1e8, if i == 7 { 1e100 } else { -x }]
            })
            .collect();
        let mut side = Sums::<3>::new();
        let mut single = [Sum::new(); 3];
        for x in &xs {
            side.add(*x);
            for k in 0..3 {
                single[k].add(x[k]);
            }
        }
        for k in 0..3 {
            assert_eq!(side.get(k).value().to_bits(), single[k].value().to_bits(), "{k}");
        }
    }

    #[test]
    fn merge_equals_sequential() {
        let xs: Vec<f64> = (0..1000).map(|i| 1.0 / (i as f64 + 1.0)).collect();
        let all: Sum = xs.iter().copied().collect();
        let mut a: Sum = xs[..500].iter().copied().collect();
        a.merge(xs[500..].iter().copied().collect());
        assert!((all.value() - a.value()).abs() <= 2.0 * f64::EPSILON * all.value());
    }
}
