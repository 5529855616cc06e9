//! Conformance checks and test helpers for `compliant` plugins.
//!
//! # Design
//! One suite for all implementations of a trait (as burn's backend tests or ratatui's backend
//! test module): a plugin's tests call `check_*` on their own type, so every basis, law and
//! backend is held to the same contract. Also a counting allocator for the "the control tick
//! does not allocate" tests, mocks, and helpers that make a law's context and a tick's input.

#![warn(missing_docs)]

use std::sync::Arc;

use compliant_adapt::{AdaptationLaw, Impedance, LawContext, LawError, LawInput};
use compliant_basis::Basis;
use compliant_core::ControlSpace;
use nalgebra::DVector;

pub use backend::check_backend;
pub use basis::check_basis;
pub use encoder::{check_profile_encoder, check_trajectory_encoder};
pub use law::{check_law_contract, check_law_converges};

pub mod alloc;
pub mod backend;
pub mod basis;
pub mod encoder;
pub mod law;
pub mod mock;

/// Number of basis functions of [`default_basis`] (the paper's `N = 15`, Sec. V-B).
pub const DEFAULT_N: usize = 15;

/// The basis the helpers and mocks use unless told otherwise: [`mock::MockBasis`] with
/// [`DEFAULT_N`] functions over the phase of `alpha_s = 4`.
pub fn default_basis() -> Arc<dyn Basis> {
    mock::MockBasis::shared(DEFAULT_N, 4.0)
}

/// A law context for `m` DOFs named `d0, d1, ...`: task space, `dt = 1 ms`, the
/// [`default_basis`], start at the origin, `alpha_track = 30` (the paper's drawing value).
/// Change fields with struct update syntax: `LawContext { space: ControlSpace::Joint,
/// ..law_context(7) }`.
pub fn law_context(m: usize) -> LawContext {
    LawContext {
        dofs: (0..m).map(|i| format!("d{i}")).collect(),
        space: ControlSpace::Task,
        dt: 1e-3,
        basis: default_basis(),
        start: DVector::zeros(m),
        alpha_track: 30.0,
    }
}

/// The inputs of one adaptation tick, owned (a [`LawInput`] borrows them): set the fields, then
/// [`LawTick::input`] or [`LawTick::step`]. A law that ignores the basis still gets `g` (the
/// values of [`default_basis`] at `phase`).
///
/// ```
/// # use compliant_testkit::LawTick;
/// let mut tick = LawTick::new(2); // 2 DOFs, everything 0, phase 1
/// tick.x[0] = 0.01; // a 1 cm error on DOF 0
/// let input = tick.input();
/// assert_eq!(input.x_r[0], 0.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LawTick {
    /// [`LawInput::t`].
    pub t: f64,
    /// [`LawInput::dt`].
    pub dt: f64,
    /// [`LawInput::phase`].
    pub phase: f64,
    /// [`LawInput::g`].
    pub g: Vec<f64>,
    /// [`LawInput::x`].
    pub x: DVector<f64>,
    /// [`LawInput::xd`].
    pub xd: DVector<f64>,
    /// [`LawInput::x_r`].
    pub x_r: DVector<f64>,
    /// [`LawInput::xd_r`].
    pub xd_r: DVector<f64>,
    /// [`LawInput::f_d`].
    pub f_d: DVector<f64>,
    /// [`LawInput::f_ext`].
    pub f_ext: DVector<f64>,
}

impl LawTick {
    /// `m` DOFs, every vector zero, `t = 0`, `dt = 1 ms` (as [`law_context`]), phase 1 and `g`
    /// the values of [`default_basis`] there.
    pub fn new(m: usize) -> Self {
        Self::on(m, default_basis().as_ref())
    }

    /// [`LawTick::new`] with `g` from `basis` (the basis of the law's [`LawContext`]).
    pub fn on(m: usize, basis: &dyn Basis) -> Self {
        let mut g = vec![0.0; basis.len()];
        basis.eval(1.0, &mut g);
        let z = DVector::zeros(m);
        Self {
            t: 0.0,
            dt: 1e-3,
            phase: 1.0,
            g,
            x: z.clone(),
            xd: z.clone(),
            x_r: z.clone(),
            xd_r: z.clone(),
            f_d: z.clone(),
            f_ext: z,
        }
    }

    /// The borrowed input of a tick.
    pub fn input(&self) -> LawInput<'_> {
        LawInput {
            t: self.t,
            dt: self.dt,
            phase: self.phase,
            g: &self.g,
            x: &self.x,
            xd: &self.xd,
            x_r: &self.x_r,
            xd_r: &self.xd_r,
            f_d: &self.f_d,
            f_ext: &self.f_ext,
        }
    }

    /// One tick of `law` from zeroed outputs; returns what it wrote (allocates the
    /// [`Impedance`]: for tests, not for a control loop).
    ///
    /// # Errors
    /// The law's [`LawError`].
    pub fn step(&self, law: &mut dyn AdaptationLaw) -> Result<Impedance, LawError> {
        let mut out = Impedance::zeros(self.x.len());
        law.step(&self.input(), &mut out)?;
        Ok(out)
    }
}
