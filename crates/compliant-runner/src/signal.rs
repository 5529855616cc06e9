//! Small numeric helpers on sampled signals (slices of `f64`), shared by the demonstration
//! phase, the metrics and the figures.

/// Linear interpolation of the samples `v` at times `t_s` (increasing) at time `t`, held at the
/// ends; NaN when there are no samples. Only the first `min(t_s.len(), v.len())` are used.
pub fn interp(t_s: &[f64], v: &[f64], t: f64) -> f64 {
    let n = t_s.len().min(v.len());
    let (t_s, v) = (&t_s[..n], &v[..n]);
    if v.is_empty() {
        return f64::NAN;
    }
    if t <= t_s[0] {
        return v[0];
    }
    if t >= t_s[n - 1] {
        return v[n - 1];
    }
    let k = t_s.partition_point(|x| *x <= t).max(1);
    let (t0, t1) = (t_s[k - 1], t_s[k]);
    let w = (t - t0) / (t1 - t0);
    v[k - 1] * (1.0 - w) + v[k] * w
}

/// Root mean square of `a - b` over their common length; NaN when it is zero.
pub fn rmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return f64::NAN;
    }
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / n as f64).sqrt()
}

/// Moving average over `w` samples (centred; the paper filters Fig. 2's forces with 50).
pub fn moving_average(v: &[f64], w: usize) -> Vec<f64> {
    if w <= 1 || v.is_empty() {
        return v.to_vec();
    }
    let mut prefix = vec![0.0; v.len() + 1];
    for (i, x) in v.iter().enumerate() {
        prefix[i + 1] = prefix[i] + x;
    }
    let h = w / 2;
    (0..v.len())
        .map(|i| {
            let a = i.saturating_sub(h);
            let b = (i + w - h).min(v.len());
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_of_a_constant_is_the_constant() {
        let v = vec![2.0; 10];
        assert!(moving_average(&v, 4).iter().all(|x| (x - 2.0).abs() < 1e-15));
        let r = moving_average(&[0.0, 0.0, 3.0, 0.0, 0.0], 3);
        assert_eq!(r, vec![0.0, 1.0, 1.0, 1.0, 0.0]);
    }

    #[test]
    fn interp_is_linear_inside_and_held_outside() {
        let (t, v) = ([0.0, 1.0, 3.0], [0.0, 2.0, 6.0]);
        assert_eq!(interp(&t, &v, -1.0), 0.0);
        assert_eq!(interp(&t, &v, 0.5), 1.0);
        assert_eq!(interp(&t, &v, 2.0), 4.0);
        assert_eq!(interp(&t, &v, 9.0), 6.0);
        assert!(interp(&[], &[], 0.0).is_nan());
        assert_eq!(rmse(&[1.0, 2.0], &[1.0, 4.0, 7.0]), 2.0f64.sqrt());
        assert!(rmse(&[], &[1.0]).is_nan());
    }
}
