//! Wilkins radial return for J2 plasticity with linear isotropic hardening, shared by
//! both solvers (paper eqs. 1–6; de Souza Neto et al. Box 7.4 for the log-strain form).
//!
//! The deviator is carried with all four plane-strain components `[s_xx, s_yy, s_zz, s_xy]`:
//! `sigma_vm = sqrt(3/2 S:S)`, `d_eps_p = (sigma_vm - sigma_y)/(3G + H)`,
//! `S = ((sigma_y + H d_eps_p)/sigma_vm) S_trial`. For linear hardening this is the exact
//! closest-point return, so the returned state lies on the updated yield surface.

/// Plane-strain deviatoric stress `[s_xx, s_yy, s_zz, s_xy]` in MPa.
pub type Deviator = [f64; 4];

/// Von Mises equivalent stress `sqrt(3/2 S:S)` of a plane-strain deviator (shear counted twice).
pub fn von_mises(s: &Deviator) -> f64 {
    (1.5 * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2] + 2.0 * s[3] * s[3])).sqrt()
}

/// Outcome of one return-mapping step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Return {
    /// The admissible deviator.
    pub deviator: Deviator,
    /// Plastic strain increment (0 when the trial state is elastic).
    pub d_eps_p: f64,
    /// Von Mises stress of the trial state.
    pub trial_von_mises: f64,
    /// Yield stress before the step.
    pub yield_stress: f64,
}

impl Return {
    /// Whether the step yielded.
    pub fn yielded(&self) -> bool {
        self.d_eps_p > 0.0
    }
}

/// Returns a trial deviator to the yield surface `sigma_y = sigma_y0 + H eps_p`.
///
/// `shear_modulus` G and `hardening` H in MPa, `yield_stress` the current sigma_y.
#[inline]
pub fn radial_return(trial: Deviator, yield_stress: f64, shear_modulus: f64, hardening: f64) -> Return {
    let vm = von_mises(&trial);
    if vm <= yield_stress {
        return Return { deviator: trial, d_eps_p: 0.0, trial_von_mises: vm, yield_stress };
    }
    // Paper eq. (1): plastic strain increment of the radial return.
    let d_eps_p = (vm - yield_stress) / (3.0 * shear_modulus + hardening);
    // Paper eqs. (4)–(6): updated yield stress and the radial scale factor.
    let r = (yield_stress + hardening * d_eps_p) / vm;
    Return {
        deviator: [trial[0] * r, trial[1] * r, trial[2] * r, trial[3] * r],
        d_eps_p,
        trial_von_mises: vm,
        yield_stress,
    }
}
