//! Small statistics for the latency harness and the report: percentiles, log-spaced
//! histograms, least-squares growth rates.

/// The `p`-quantile (`0 <= p <= 1`) of sorted `xs` by the nearest-rank rule (`ceil(p n)`-th
/// smallest; `p = 1` is the maximum). NaN for an empty slice.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let n = sorted.len();
    let rank = ((p * n as f64).ceil() as usize).clamp(1, n);
    sorted[rank - 1]
}

/// Counts of `xs` in `bins` logarithmically spaced bins from `lo` to `hi` (values outside go
/// to the first or last bin). Returns `(bin centres (geometric), counts)`.
pub fn log_histogram(xs: &[f64], lo: f64, hi: f64, bins: usize) -> (Vec<f64>, Vec<u64>) {
    let (l0, l1) = (lo.ln(), hi.ln());
    let w = (l1 - l0) / bins as f64;
    let mut counts = vec![0u64; bins];
    for &x in xs {
        let i = ((x.max(f64::MIN_POSITIVE).ln() - l0) / w).floor();
        let i = if i.is_nan() { 0 } else { (i.max(0.0) as usize).min(bins - 1) };
        counts[i] += 1;
    }
    let centres = (0..bins).map(|i| (l0 + (i as f64 + 0.5) * w).exp()).collect();
    (centres, counts)
}

/// Least-squares line `y = a + b x`: `(a, b, r^2)`. NaN for fewer than two points.
pub fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len().min(y.len()) as f64;
    if n < 2.0 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxx += (a - mx) * (a - mx);
        sxy += (a - mx) * (b - my);
        syy += (b - my) * (b - my);
    }
    let b = sxy / sxx;
    let r2 = if syy > 0.0 { sxy * sxy / (sxx * syy) } else { 1.0 };
    (my - b * mx, b, r2)
}

/// Growth exponent `k` of `y ~ c x^k` (least squares on `ln y` against `ln x`) and its `r^2`.
pub fn power_law(x: &[f64], y: &[f64]) -> (f64, f64) {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let (_, k, r2) = linear_fit(&lx, &ly);
    (k, r2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_nearest_rank() {
        let xs: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(&xs, 0.5), 50.0);
        assert_eq!(quantile(&xs, 0.99), 99.0);
        assert_eq!(quantile(&xs, 0.999), 100.0);
        assert_eq!(quantile(&xs, 1.0), 100.0);
        assert_eq!(quantile(&xs, 0.0), 1.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn histogram_counts_everything_once() {
        let xs = [1.5, 2.0, 3.0, 20.0, 200.0, 1000.0, 0.001];
        let (c, n) = log_histogram(&xs, 1.0, 1000.0, 3);
        assert_eq!(n.iter().sum::<u64>(), xs.len() as u64);
        assert_eq!(n, vec![4, 1, 2]);
        assert!((c[0] - 10f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn power_law_recovers_the_exponent() {
        let x = [5.0, 10.0, 20.0, 50.0, 100.0, 200.0];
        let y: Vec<f64> = x.iter().map(|v: &f64| 3.0 * v.powf(1.5)).collect();
        let (k, r2) = power_law(&x, &y);
        assert!((k - 1.5).abs() < 1e-12 && (r2 - 1.0).abs() < 1e-12);
        let (a, b, _) = linear_fit(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0]);
        assert!((a - 1.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
    }
}
