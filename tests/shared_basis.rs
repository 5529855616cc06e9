//! One basis evaluation per tick: when the encoder, the force profile and the law use the
//! same basis object, `ControlLoop` hands the encoder's `g(s)` to the other two
//! (`ProfileEncoder::eval_with`, `AdaptationLaw::step_with`). The result must not depend on it.

use std::sync::Arc;

use compliant_control::{ControlLoop, ControllerConfig, LoopParts};
use compliant_core::ControlSpace;

use crate::tick_parts::{TICKS, basis, encoder, force, law, robot};

/// Run one rollout; `shared` gives every component the same basis `Arc`, otherwise each gets
/// its own (built from the same config, so the same function, but not the same object).
fn run(space: ControlSpace, shared: bool) -> (ControlLoop, (bool, bool)) {
    let b = basis();
    let (bf, bl) = if shared { (b.clone(), b.clone()) } else { (basis(), basis()) };
    assert_eq!(Arc::ptr_eq(&b, &bf), shared);
    let parts = LoopParts {
        encoder: encoder(&b),
        force: Some(force(&bf)),
        law: law(false, space, &bl),
        controller: ControllerConfig { space, ..ControllerConfig::default() },
    };
    let mut robot = robot();
    let mut lp = ControlLoop::new(parts, robot.spec(), TICKS).unwrap();
    lp.begin_demonstrated().unwrap();
    lp.run(robot.as_mut(), TICKS).unwrap();
    let s = lp.shares_basis();
    (lp, s)
}

#[test]
fn sharing_the_basis_evaluation_changes_nothing_bit_for_bit() {
    for space in [ControlSpace::Joint, ControlSpace::Task] {
        let (a, sa) = run(space, true);
        let (b, sb) = run(space, false);
        // The DMP offers g(s); the force profile and the parametric law take it whenever the
        // object is the same.
        assert_eq!(sa, (true, true), "{space:?}: the basis is not shared");
        assert_eq!(sb, (false, false), "{space:?}: distinct basis objects must not be shared");
        let (ra, rb) = (a.record(), b.record());
        assert_eq!(ra.len(), TICKS);
        assert_eq!(ra.len(), rb.len());
        for (k, (x, y)) in ra.rows().zip(rb.rows()).enumerate() {
            for (name, u, v) in [
                ("x", x.x, y.x),
                ("x_r", x.x_r, y.x_r),
                ("f_d", x.f_d, y.f_d),
                ("k_s", x.k_s, y.k_s),
                ("k_d", x.k_d, y.k_d),
                ("f", x.f, y.f),
                ("tau", x.tau, y.tau),
            ] {
                let same = u.iter().zip(v).all(|(p, q)| p.to_bits() == q.to_bits());
                assert!(same, "{space:?} tick {k}: `{name}` differs: {u:?} vs {v:?}");
            }
        }
    }
}
