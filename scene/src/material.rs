//! Elastic–J2-plastic material with linear isotropic hardening (SPEC §1), in code units
//! (mm, tonne, s, N, MPa).

use serde::Serialize;

/// Isotropic elastic constants and the linear hardening law `sigma_y = sigma_y0 + H eps_p`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Material {
    /// Density in t/mm³ (8960 kg/m³ = 8.96e-9 t/mm³).
    pub density: f64,
    /// Young's modulus E in MPa.
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Initial yield stress sigma_y0 in MPa.
    pub yield_stress: f64,
    /// Plastic hardening modulus H in MPa (0: perfectly plastic).
    pub hardening_modulus: f64,
}

impl Material {
    /// Shear modulus G = E / (2 (1 + nu)).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Bulk modulus K = E / (3 (1 - 2 nu)).
    pub fn bulk_modulus(&self) -> f64 {
        self.youngs_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))
    }

    /// Plane-strain P-wave modulus K + 4G/3.
    pub fn p_wave_modulus(&self) -> f64 {
        self.bulk_modulus() + 4.0 / 3.0 * self.shear_modulus()
    }

    /// Elastic longitudinal wave speed sqrt((K + 4G/3)/rho) in mm/s.
    pub fn wave_speed(&self) -> f64 {
        (self.p_wave_modulus() / self.density).sqrt()
    }

    /// Current yield stress at accumulated plastic strain `eps_p` (paper eq. 3).
    pub fn yield_stress_at(&self, eps_p: f64) -> f64 {
        self.yield_stress + self.hardening_modulus * eps_p
    }
}
