//! Monaghan artificial viscosity (Monaghan 1992; Gray, Monaghan & Swift 2001 eq. 4.4):
//! `Pi_ab = (-alpha c mu + beta mu²) / rho_ab` for approaching pairs, with
//! `mu = h v_ab . x_ab / (r² + 0.01 h²)`, `rho_ab` the mean density; 0 when separating.

/// Viscous pressure term `Pi_ab` (MPa per t/mm³) for `vr = v_ab . x_ab` (mm²/s), evaluated
/// for every pair and then selected: a select instead of a branch the pair loop mispredicts
/// (approaching and separating pairs alternate at random).
#[inline(always)]
pub fn viscosity(vr: f64, r2: f64, h: f64, c: f64, rho_mean: f64, alpha: f64, beta: f64) -> f64 {
    let mu = h * vr / (r2 + 0.01 * h * h);
    let pi = (-alpha * c * mu + beta * mu * mu) / rho_mean;
    std::hint::select_unpredictable(vr >= 0.0, 0.0, pi)
}
