//! Monaghan artificial viscosity (Monaghan 1992; Gray, Monaghan & Swift 2001 eq. 4.4):
//! `Pi_ab = (-alpha c mu + beta mu²) / rho_ab` for approaching pairs, with
//! `mu = h v_ab . x_ab / (r² + 0.01 h²)`, `rho_ab` the mean density; 0 when separating.

use crate::lanes::Real;

/// Viscous pressure term `Pi_ab` (MPa per t/mm³) for `vr = v_ab . x_ab` (mm²/s), of one pair
/// or four ([`Real`]), evaluated for every pair and then selected: a select instead of a
/// branch the pair loop mispredicts (approaching and separating pairs alternate at random).
#[inline(always)]
pub(crate) fn viscosity<T: Real>(vr: T, r2: T, h: f64, c: f64, rho_mean: T, alpha: f64, beta: f64) -> T {
    let mu = vr * h / (r2 + 0.01 * h * h);
    let pi = (mu * (-alpha * c) + mu * beta * mu) / rho_mean;
    vr.zero_if_nonnegative(pi)
}
