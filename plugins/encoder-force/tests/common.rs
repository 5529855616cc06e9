//! An independent normalized Gaussian basis (so these tests do not depend on the
//! `basis-gaussian` plugin); it does not allocate.

use std::sync::Arc;

use compliant_basis::Basis;

#[derive(Debug)]
pub struct TestBasis {
    c: Vec<f64>,
    h: Vec<f64>,
}

impl TestBasis {
    pub fn shared(n: usize) -> Arc<dyn Basis> {
        let c: Vec<f64> = (0..n).map(|i| (-4.0 * i as f64 / (n - 1) as f64).exp()).collect();
        let h = (0..n)
            .map(|i| {
                let d = if i + 1 < n { c[i + 1] - c[i] } else { c[i] - c[i - 1] };
                -2.0 * 0.2f64.ln() / (d * d)
            })
            .collect();
        Arc::new(Self { c, h })
    }
}

impl Basis for TestBasis {
    fn len(&self) -> usize {
        self.c.len()
    }
    fn eval(&self, s: f64, g: &mut [f64]) {
        let mut sum = 0.0;
        for ((o, c), h) in g.iter_mut().zip(&self.c).zip(&self.h) {
            *o = (-0.5 * h * (s - c) * (s - c)).exp();
            sum += *o;
        }
        for o in g.iter_mut() {
            *o /= sum;
        }
    }
    fn centers(&self) -> &[f64] {
        &self.c
    }
    fn name(&self) -> &'static str {
        "test_gaussian"
    }
}
