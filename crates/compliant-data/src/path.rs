//! Turning pen paths into timed demonstrations: corner-preserving smoothing, a human-like speed
//! profile and pen-up transitions.
//!
//! # How a path is timed
//! A path is a list of *segments*, each a 3-D polyline in board coordinates `(u, v, n)` (m). The
//! pen stops (zero velocity and acceleration) at the end of every segment, so segment boundaries
//! are placed where a human stops: at sharp corners (turning angle above
//! [`TimingOptions::sharp_corner_deg`]) and at the ends of strokes and pen-up moves.
//! Inside a segment:
//! 1. the polyline is smoothed by 4 rounds of Chaikin corner cutting (end points kept), which
//!    turns the gentle corners of font polylines and sparse medians into a smooth curve;
//! 2. it is resampled uniformly in arc length (0.1 mm) and its curvature `kappa` estimated from
//!    turning angles, smoothed over +-1.5 mm;
//! 3. time follows a minimum-jerk law (`10 r^3 - 15 r^4 + 6 r^5`) in a *curvature-weighted*
//!    arc length `d sigma = (1 + kappa r_0)^(1/3) ds`, so the pen speed
//!    `ds/dt = (d sigma/dt) / (1 + kappa r_0)^(1/3)` drops in tight curves, as the 2/3 power law
//!    of human drawing has it (speed ~ kappa^(-1/3) for `kappa r_0 >> 1`);
//! 4. the duration is `sigma_total / speed`, at least [`TimingOptions::min_segment_s`].
//!
//! The whole path is sampled at `rate_hz`; consecutive segments share their junction sample.

use compliant_core::Demonstration;
use nalgebra::DMatrix;

/// A 3-D point in board coordinates `(u, v, n)` (m).
pub type Point = [f64; 3];

/// How a path is timed (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct TimingOptions {
    /// Sample rate (Hz). Default 1000 (the paper's 1 ms control step).
    pub rate_hz: f64,
    /// Mean pen speed along a segment's curvature-weighted length (m/s). Default 0.08 (a
    /// moderate handwriting speed on a whiteboard).
    pub speed: f64,
    /// Shortest segment duration (s). Default 0.25.
    pub min_segment_s: f64,
    /// Radius `r_0` of the curvature slow-down (m). Default 0.005: a 5 mm radius curve is drawn
    /// at `2^(-1/3) = 0.79` of the straight-line speed.
    pub curvature_radius: f64,
    /// Turning angle above which a vertex is a corner where the pen stops (deg). Default 60.
    pub sharp_corner_deg: f64,
}

impl Default for TimingOptions {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            speed: 0.08,
            min_segment_s: 0.25,
            curvature_radius: 0.005,
            sharp_corner_deg: 60.0,
        }
    }
}

fn sub(a: Point, b: Point) -> Point {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: Point) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn lerp(a: Point, b: Point, r: f64) -> Point {
    [a[0] + r * (b[0] - a[0]), a[1] + r * (b[1] - a[1]), a[2] + r * (b[2] - a[2])]
}

/// Turning angle (rad) at vertex `b` of `a -> b -> c` (0 for a straight continuation).
fn turning_angle(a: Point, b: Point, c: Point) -> f64 {
    let (u, w) = (sub(b, a), sub(c, b));
    let (nu, nw) = (norm(u), norm(w));
    if nu < 1e-15 || nw < 1e-15 {
        return 0.0;
    }
    let cos = (u[0] * w[0] + u[1] * w[1] + u[2] * w[2]) / (nu * nw);
    cos.clamp(-1.0, 1.0).acos()
}

/// Remove consecutive duplicate points (closer than 1e-12 m).
fn dedup(points: &[Point]) -> Vec<Point> {
    let mut out: Vec<Point> = Vec::with_capacity(points.len());
    for &p in points {
        if out.last().is_none_or(|q| norm(sub(p, *q)) > 1e-12) {
            out.push(p);
        }
    }
    out
}

/// Split a polyline at its sharp corners (turning angle above `sharp_rad`).
pub fn split_at_corners(points: &[Point], sharp_rad: f64) -> Vec<Vec<Point>> {
    let pts = dedup(points);
    let mut pieces = Vec::new();
    let mut cur = vec![pts[0]];
    for i in 1..pts.len() {
        cur.push(pts[i]);
        if i + 1 < pts.len() && turning_angle(pts[i - 1], pts[i], pts[i + 1]) > sharp_rad {
            pieces.push(std::mem::replace(&mut cur, vec![pts[i]]));
        }
    }
    if cur.len() >= 2 {
        pieces.push(cur);
    }
    pieces
}

/// Chaikin corner cutting, `rounds` times, keeping the end points.
pub fn chaikin(points: &[Point], rounds: usize) -> Vec<Point> {
    let mut p = dedup(points);
    for _ in 0..rounds {
        if p.len() < 3 {
            break;
        }
        let mut q = Vec::with_capacity(2 * p.len());
        q.push(p[0]);
        for i in 0..p.len() - 1 {
            let (a, b) = (p[i], p[i + 1]);
            if i > 0 {
                q.push(lerp(a, b, 0.25));
            }
            if i + 2 < p.len() {
                q.push(lerp(a, b, 0.75));
            }
        }
        q.push(p[p.len() - 1]);
        p = q;
    }
    p
}

/// Resample a polyline uniformly in arc length with spacing at most `ds`; returns the points and
/// the total length.
fn resample(points: &[Point], ds: f64) -> (Vec<Point>, f64) {
    let mut cum = vec![0.0];
    for i in 1..points.len() {
        let l = cum[i - 1] + norm(sub(points[i], points[i - 1]));
        cum.push(l);
    }
    let total = *cum.last().unwrap_or(&0.0);
    let count = ((total / ds).ceil() as usize).max(1);
    let mut out = Vec::with_capacity(count + 1);
    let mut seg = 0;
    for k in 0..=count {
        let s = total * k as f64 / count as f64;
        while seg + 2 < cum.len() && cum[seg + 1] < s {
            seg += 1;
        }
        let len = cum[seg + 1] - cum[seg];
        let r = if len > 0.0 { ((s - cum[seg]) / len).clamp(0.0, 1.0) } else { 0.0 };
        out.push(lerp(points[seg], points[seg + 1], r));
    }
    (out, total)
}

/// Time one segment (see the module docs): returns samples at `1/rate_hz`, the first at the
/// segment start and the last at its end.
pub fn time_segment(points: &[Point], opt: &TimingOptions) -> Vec<Point> {
    let smooth = chaikin(points, 4);
    if smooth.len() < 2 {
        return smooth;
    }
    let ds = 1e-4;
    let (p, total) = resample(&smooth, ds);
    let n = p.len();
    let step = total / (n - 1) as f64;
    // Curvature from turning angles, smoothed over +-1.5 mm.
    let mut kappa = vec![0.0; n];
    for i in 1..n - 1 {
        kappa[i] = turning_angle(p[i - 1], p[i], p[i + 1]) / step.max(1e-15);
    }
    let half = ((1.5e-3 / step.max(1e-15)).round() as usize).max(1);
    let mut prefix = vec![0.0; n + 1];
    for i in 0..n {
        prefix[i + 1] = prefix[i] + kappa[i];
    }
    let mut sigma = vec![0.0; n];
    for i in 1..n {
        let (a, b) = (i.saturating_sub(half), (i + half + 1).min(n));
        let k = (prefix[b] - prefix[a]) / (b - a) as f64;
        sigma[i] = sigma[i - 1] + step * (1.0 + k * opt.curvature_radius).cbrt();
    }
    let sigma_total = sigma[n - 1];
    let duration = (sigma_total / opt.speed).max(opt.min_segment_s);
    let samples = ((duration * opt.rate_hz).round() as usize).max(2);
    let mut out = Vec::with_capacity(samples + 1);
    let mut idx = 0;
    for k in 0..=samples {
        let r = k as f64 / samples as f64;
        let target = sigma_total * r * r * r * (10.0 - 15.0 * r + 6.0 * r * r);
        while idx + 2 < n && sigma[idx + 1] < target {
            idx += 1;
        }
        let span = sigma[idx + 1] - sigma[idx];
        let w = if span > 0.0 { ((target - sigma[idx]) / span).clamp(0.0, 1.0) } else { 0.0 };
        out.push(lerp(p[idx], p[idx + 1], w));
    }
    out
}

/// Concatenate timed segments into one demonstration with DOFs `u, v, n` sampled at `rate_hz`.
///
/// `force_n` gives the force on the robot along `+n` (N) as a function of the height `n` (m);
/// `None` records no force.
pub fn demonstration_from_segments(
    source: &str,
    segments: &[Vec<Point>],
    opt: &TimingOptions,
    force_n: Option<&dyn Fn(f64) -> f64>,
) -> Demonstration {
    let mut pts: Vec<Point> = Vec::new();
    for seg in segments {
        let timed = time_segment(seg, opt);
        let skip = usize::from(!pts.is_empty());
        pts.extend(timed.into_iter().skip(skip));
    }
    let rows = pts.len();
    let dt = 1.0 / opt.rate_hz;
    let t: Vec<f64> = (0..rows).map(|k| k as f64 * dt).collect();
    let position = DMatrix::from_fn(rows, 3, |k, j| pts[k][j]);
    let force =
        force_n.map(|f| DMatrix::from_fn(rows, 3, |k, j| if j == 2 { f(pts[k][2]) } else { 0.0 }));
    Demonstration {
        source: source.to_string(),
        dofs: vec!["u".into(), "v".into(), "n".into()],
        t,
        position,
        force,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_jerk_segment_starts_and_ends_at_rest_on_its_end_points() {
        let opt = TimingOptions::default();
        let seg = vec![[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]];
        let p = time_segment(&seg, &opt);
        assert_eq!(p[0], [0.0, 0.0, 0.0]);
        assert!((p[p.len() - 1][0] - 0.1).abs() < 1e-12);
        // Duration: 0.1 m at 0.08 m/s = 1.25 s.
        assert_eq!(p.len(), 1251);
        let v0 = (p[1][0] - p[0][0]) * opt.rate_hz;
        let vmid = (p[626][0] - p[624][0]) * opt.rate_hz / 2.0;
        assert!(v0 < 1e-6, "starts at rest: {v0}");
        // Minimum jerk peak speed is 1.875 x the mean speed.
        assert!((vmid - 1.875 * 0.08).abs() < 1e-3, "peak speed {vmid}");
    }

    #[test]
    fn speed_drops_in_tight_curves() {
        // A straight run, then a semicircle of radius 2 mm, then a straight run: the speed in the
        // middle of the curve is lower than on the runs.
        let mut seg = vec![[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]];
        for k in 1..=20 {
            let a = std::f64::consts::PI * k as f64 / 20.0;
            seg.push([0.05 + 0.002 * a.sin(), 0.002 - 0.002 * a.cos(), 0.0]);
        }
        seg.push([0.0, 0.004, 0.0]);
        let opt = TimingOptions { sharp_corner_deg: 180.0, ..Default::default() };
        let p = time_segment(&seg, &opt);
        let speed: Vec<f64> = p.windows(2).map(|w| norm(sub(w[1], w[0])) * opt.rate_hz).collect();
        let i_curve = p.iter().enumerate().max_by(|a, b| a.1[0].total_cmp(&b.1[0])).unwrap().0;
        let v_curve = speed[i_curve];
        let v_max = speed.iter().cloned().fold(0.0, f64::max);
        assert!(v_curve < 0.8 * v_max, "curve {v_curve} vs max {v_max}");
    }

    #[test]
    fn split_at_right_angle_but_not_at_gentle_bend() {
        let pl = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.5, 2.0, 0.0]];
        let pieces = split_at_corners(&pl, 60f64.to_radians());
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0].len(), 2);
        assert_eq!(pieces[1].len(), 3);
    }
}
