//! The particle fields the rates are evaluated at: position, velocity, density and the
//! deviatoric stress, one array each (the start-of-step state and the predicted state).

use ecap_scene::Vec2;

/// Position, velocity, density and deviatoric stress of every particle.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct State {
    /// Positions, mm.
    pub x: Vec<Vec2>,
    /// Velocities, mm/s.
    pub v: Vec<Vec2>,
    /// Densities, t/mm³.
    pub rho: Vec<f64>,
    /// Deviatoric stress `[xx, yy, zz, xy]`, MPa.
    pub s: Vec<[f64; 4]>,
}

impl State {
    /// Particles at rest, stress free, at `x` with density `rho0`.
    pub fn at_rest(x: Vec<Vec2>, rho0: f64) -> State {
        let n = x.len();
        State { x, v: vec![[0.0; 2]; n], rho: vec![rho0; n], s: vec![[0.0; 4]; n] }
    }
}
