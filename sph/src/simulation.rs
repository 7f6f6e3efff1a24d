//! The updated-Lagrangian elastoplastic SPH system and its time step (SPEC §2).
//!
//! Per particle a, summed over neighbours b in gather form (no write races):
//! - velocity gradient: `L_a = -sum_b (m_b/rho_b) (v_a - v_b) (x) grad_a W_ab`, corrected
//!   (Bonet & Lok 1999, setting `gradient_correction`) as `L_a M_a^-1` with
//!   `M_a = sum_b (m_b/rho_b) (x_b - x_a) (x) grad_a W_ab`, exact for linear velocity fields
//!   also at free and contact surfaces;
//! - continuity: `drho_a/dt = -rho_a tr(L_a)` (corrected), or the plain
//!   `sum_b m_b (v_a - v_b) . grad_a W_ab`;
//! - momentum: `dv_a/dt = sum_b m_b (sigma_a M_a^-1/rho_a² + sigma_b M_b^-1/rho_b² +
//!   (R_a + R_b) f_ab^n - Pi_ab I) . grad_a W_ab + F_contact/m_a`, `sigma = S - p I`
//!   (antisymmetric in a, b: momentum is conserved; `M^-1` from the previous stage, so the
//!   sums need one neighbour pass);
//! - equation of state `p = K (rho/rho0 - 1)`; Jaumann stress rate ([`crate::jaumann`]);
//!   Wilkins radial return (`ecap_scene::wilkins_return`) after every stage;
//! - XSPH (optional): `dx_a/dt = v_a + eps sum_b (m_b/rho_ab) (v_b - v_a) W_ab`.
//!
//! Time integration: improved Euler (Heun) predictor–corrector,
//! `y* = y + dt f(y)`, `y' = y + dt/2 (f(y) + f(y*))`, with `dt = C h / (c + |v|max)`.
//! Plastic strain accumulates in the corrector only; the predictor's return keeps the
//! predicted deviator admissible.

use crate::SphError;
use crate::body::Particles;
use crate::cell_list::NeighbourList;
use crate::gray2001_artificial_stress::artificial_stress;
use crate::jaumann::stress_rate;
use crate::kernel::SmoothingKernel;
use crate::monaghan1992_viscosity::viscosity;
use crate::walls::{CONTACT_DAMPING_RATIO, ContactLaw, Wall};
use ecap_scene::vec2::norm;
use ecap_scene::wilkins_return::radial_return;
use ecap_scene::{Material, SphSettings, StageTimers, Vec2};
use rayon::prelude::*;
use std::time::Instant;

/// Everything a simulation starts from.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The material.
    pub material: Material,
    /// Numerics (`spacing_mm` is the nominal particle spacing).
    pub settings: SphSettings,
    /// The particles at rest, stress free.
    pub body: Particles,
    /// The rigid walls.
    pub walls: Vec<Wall>,
}

/// Why a run stopped early.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// What happened.
    pub reason: String,
}

/// Per-particle rates of one stage.
#[derive(Clone, Copy, Debug, Default)]
struct Rate {
    /// Acceleration, mm/s².
    acc: [f64; 2],
    /// Position rate (velocity, XSPH-corrected), mm/s.
    vel: [f64; 2],
    /// Density rate, t/mm³/s.
    drho: f64,
    /// Deviatoric stress rate `[xx, yy, zz, xy]`, MPa/s.
    ds: [f64; 4],
    /// Inverse of the gradient-correction matrix, row-major (identity when uncorrected).
    minv: [f64; 4],
}

/// What the pair sums read of a particle, packed in one record (two cache lines) and
/// refreshed before every stage.
#[derive(Clone, Copy, Debug, Default)]
struct Prep {
    /// Position, mm.
    x: Vec2,
    /// Velocity, mm/s.
    v: Vec2,
    /// Density, t/mm³.
    rho: f64,
    /// Mass, t/mm.
    m: f64,
    /// `m/rho`, mm².
    vol: f64,
    /// `(sigma/rho²) M^-1` (the gradient-corrected stress term), row-major `[xx, xy, yx, yy]`.
    sr: [f64; 4],
    /// Artificial stress `[xx, yy, xy]`.
    ra: [f64; 3],
}

/// Cached clearance from a fixed wall: the query point and the distance the particle may
/// move from it before it can touch the wall (the signed distance is 1-Lipschitz).
#[derive(Clone, Copy, Debug)]
struct Clearance {
    at: Vec2,
    free: f64,
}

/// Constants of the pair sums.
#[derive(Clone, Copy, Debug)]
struct Physics {
    kernel: SmoothingKernel,
    bulk: f64,
    shear: f64,
    rho0: f64,
    c: f64,
    alpha: f64,
    beta: f64,
    eps_as: f64,
    n_as: f64,
    n_as_int: Option<i32>,
    inv_w_dx: f64,
    xsph: f64,
    correct: bool,
}

/// Smallest determinant of the correction matrix (1 for a full neighbourhood) at which the
/// gradient is corrected; below it (a nearly isolated particle) the plain sum is used.
const MIN_CORRECTION_DET: f64 = 0.05;

const IDENTITY: [f64; 4] = [1.0, 0.0, 0.0, 1.0];

/// Indices of the solver's stage timers.
#[derive(Clone, Copy)]
enum Stage {
    Search = 0,
    Stress = 1,
    Assembly = 2,
    Contact = 3,
    Integrate = 4,
}

const STAGE_NAMES: [&str; 5] = [
    ecap_scene::timers::stage::SEARCH,
    ecap_scene::timers::stage::STRESS,
    ecap_scene::timers::stage::ASSEMBLY,
    ecap_scene::timers::stage::CONTACT,
    ecap_scene::timers::stage::INTEGRATE,
];

/// The particle system, its walls and its clock.
pub struct Simulation {
    material: Material,
    phys: Physics,
    cfl: f64,
    spacing: f64,
    walls: Vec<Wall>,
    contact: ContactLaw,
    skin: f64,
    // State at the start of the step.
    reference: Vec<Vec2>,
    mass: Vec<f64>,
    x: Vec<Vec2>,
    v: Vec<Vec2>,
    rho: Vec<f64>,
    s: Vec<[f64; 4]>,
    eps_p: Vec<f64>,
    // Predicted state.
    xp: Vec<Vec2>,
    vp: Vec<Vec2>,
    rhop: Vec<f64>,
    sp: Vec<[f64; 4]>,
    // Work arrays.
    k1: Vec<Rate>,
    k2: Vec<Rate>,
    prep: Vec<Prep>,
    wall_force1: Vec<f64>,
    wall_force2: Vec<f64>,
    clearance: Vec<Clearance>,
    plastic_increment: Vec<f64>,
    neighbours: NeighbourList,
    // Clock and integrals.
    t: f64,
    steps: u64,
    rebuilds: u64,
    v_max: f64,
    kinetic: f64,
    kinetic0: f64,
    plastic_work: f64,
    external_work: f64,
    wall_forces: Vec<f64>,
    wall_work: Vec<f64>,
    max_wall_speed: f64,
    timers: [f64; 5],
}

impl Simulation {
    /// Sets up the particles at rest, stress free, at the body's positions.
    pub fn new(setup: Setup) -> Result<Simulation, SphError> {
        let Setup { material, settings, body, walls } = setup;
        check_settings(&settings)?;
        if body.is_empty() {
            return Err(SphError::Settings("the body has no particles".into()));
        }
        let dx = settings.spacing_mm;
        let h = settings.smoothing_ratio * dx;
        let kernel = SmoothingKernel::new(settings.kernel, h);
        let c = material.wave_speed();
        let n_as = settings.artificial_stress_exponent;
        let phys = Physics {
            kernel,
            bulk: material.bulk_modulus(),
            shear: material.shear_modulus(),
            rho0: material.density,
            c,
            alpha: settings.viscosity_alpha,
            beta: settings.viscosity_beta,
            eps_as: settings.artificial_stress,
            n_as,
            n_as_int: if n_as.fract() == 0.0 && n_as.abs() <= 16.0 { Some(n_as as i32) } else { None },
            inv_w_dx: 1.0 / kernel.value(dx),
            xsph: settings.xsph,
            correct: settings.gradient_correction,
        };
        let n = body.len();
        let area = body.area;
        let mass_a = material.density * area;
        let k_contact = settings.contact_stiffness * material.p_wave_modulus();
        let contact = ContactLaw {
            offset: 0.5 * body.cell,
            stiffness: k_contact,
            damping: 2.0 * CONTACT_DAMPING_RATIO * (k_contact * mass_a).sqrt(),
        };
        let skin = 0.2 * h;
        let radius = kernel.support() + skin;
        // Slots: twice the neighbours of a square lattice at the initial spacing.
        let stride = (2.0 * std::f64::consts::PI * radius * radius / area).ceil() as usize + 8;
        let x = body.positions;
        let nw = walls.len();
        let max_wall_speed = walls.iter().map(|w| w.speed(f64::INFINITY).abs()).fold(0.0, f64::max);
        let mut sim = Simulation {
            material,
            phys,
            cfl: settings.cfl,
            spacing: dx,
            walls,
            contact,
            skin,
            reference: x.clone(),
            mass: vec![mass_a; n],
            xp: x.clone(),
            x,
            v: vec![[0.0; 2]; n],
            rho: vec![material.density; n],
            s: vec![[0.0; 4]; n],
            eps_p: vec![0.0; n],
            vp: vec![[0.0; 2]; n],
            rhop: vec![material.density; n],
            sp: vec![[0.0; 4]; n],
            k1: vec![Rate::default(); n],
            k2: vec![Rate::default(); n],
            prep: vec![Prep::default(); n],
            wall_force1: vec![0.0; n * nw],
            wall_force2: vec![0.0; n * nw],
            clearance: vec![Clearance { at: [f64::INFINITY; 2], free: 0.0 }; n * nw],
            plastic_increment: vec![0.0; n],
            neighbours: NeighbourList::new(n, radius, stride),
            t: 0.0,
            steps: 0,
            rebuilds: 0,
            v_max: 0.0,
            kinetic: 0.0,
            kinetic0: 0.0,
            plastic_work: 0.0,
            external_work: 0.0,
            wall_forces: vec![0.0; nw],
            wall_work: vec![0.0; nw],
            max_wall_speed,
            timers: [0.0; 5],
        };
        sim.rebuild_neighbours().map_err(|f| SphError::Settings(f.reason))?;
        // One evaluation of the initial state gives every particle its correction matrix.
        for k in &mut sim.k2 {
            k.minv = IDENTITY;
        }
        sim.evaluate(false, 0.0).map_err(|f| SphError::Settings(f.reason))?;
        for (k2, k1) in sim.k2.iter_mut().zip(&sim.k1) {
            k2.minv = k1.minv;
        }
        Ok(sim)
    }

    /// Sets every particle's velocity (before the first step, for impact-type tests).
    pub fn set_velocity(&mut self, v: impl Fn(Vec2) -> Vec2) {
        for (vi, xi) in self.v.iter_mut().zip(&self.x) {
            *vi = v(*xi);
        }
        self.kinetic = kinetic_energy(&self.mass, &self.v);
        self.kinetic0 = self.kinetic;
        self.v_max = self.v.iter().map(|u| norm(*u)).fold(0.0, f64::max);
    }

    /// Time step the CFL condition allows now, s.
    pub fn stable_dt(&self) -> f64 {
        self.cfl * self.phys.kernel.h() / (self.phys.c + self.v_max)
    }

    /// Advances one step of at most `dt_max` seconds.
    pub fn step(&mut self, dt_max: f64) -> Result<(), Failure> {
        let dt = self.stable_dt().min(dt_max);
        if dt.is_nan() || dt <= 0.0 {
            return Err(Failure { reason: format!("time step collapsed to {dt:e} s") });
        }
        let t0 = Instant::now();
        if 2.0 * self.neighbours.max_displacement(&self.x) > self.skin {
            self.rebuild_neighbours()?;
        }
        let t1 = Instant::now();
        self.timers[Stage::Search as usize] += (t1 - t0).as_secs_f64();

        // Stage 1 at (x, v, rho, S) and time t.
        self.evaluate(false, self.t)?;
        self.predict(dt);
        // Stage 2 at the predicted state and time t + dt.
        self.evaluate(true, self.t + dt)?;
        self.correct(dt);

        let t2 = Instant::now();
        let nw = self.walls.len();
        for w in 0..nw {
            // Heun: the force acting over the step is the mean of the two stages.
            let f1: f64 = self.wall_force1.iter().skip(w).step_by(nw).sum();
            let f2: f64 = self.wall_force2.iter().skip(w).step_by(nw).sum();
            let f = 0.5 * (f1 + f2);
            let ds = self.walls[w].travel(self.t + dt) - self.walls[w].travel(self.t);
            self.wall_forces[w] = f;
            self.wall_work[w] += f * ds;
            self.external_work += f * ds;
        }
        self.t += dt;
        self.steps += 1;
        let mut kinetic = 0.0;
        let mut v_max: f64 = 0.0;
        let mut finite = true;
        for a in 0..self.x.len() {
            let (v, x) = (self.v[a], self.x[a]);
            let v2 = v[0] * v[0] + v[1] * v[1];
            kinetic += 0.5 * self.mass[a] * v2;
            v_max = v_max.max(v2);
            finite &= x[0].is_finite() && x[1].is_finite() && self.rho[a].is_finite();
            self.plastic_work += self.plastic_increment[a];
        }
        self.kinetic = kinetic;
        self.v_max = v_max.sqrt();
        self.timers[Stage::Integrate as usize] += t2.elapsed().as_secs_f64();
        if !finite || !kinetic.is_finite() || !self.plastic_work.is_finite() {
            return Err(Failure { reason: format!("non-finite state (NaN) at t = {:.6e} s", self.t) });
        }
        if self.v_max > self.phys.c {
            return Err(Failure {
                reason: format!(
                    "blow-up: a particle moves at {:.0} mm/s, above the elastic wave speed {:.0} mm/s",
                    self.v_max, self.phys.c
                ),
            });
        }
        let total_mass: f64 = self.mass.iter().sum();
        let bound = 10.0 * (self.kinetic0 + self.external_work.abs())
            + 0.5 * total_mass * self.max_wall_speed * self.max_wall_speed;
        if kinetic > bound {
            return Err(Failure {
                reason: format!(
                    "blow-up: kinetic energy {kinetic:.4e} N mm/mm exceeds 10 x the energy put in ({bound:.4e})"
                ),
            });
        }
        Ok(())
    }

    fn rebuild_neighbours(&mut self) -> Result<(), Failure> {
        self.rebuilds += 1;
        self.neighbours.rebuild(&self.x).map_err(|o| Failure {
            reason: format!(
                "particle {} has {} neighbours, more than the {} slots (particles clumped)",
                o.particle,
                o.neighbours,
                self.neighbours.stride()
            ),
        })
    }

    /// Rates of the current (`predicted = false`) or predicted state at time `t`, with
    /// wall contact, into `k1` or `k2`.
    fn evaluate(&mut self, predicted: bool, t: f64) -> Result<(), Failure> {
        let t0 = Instant::now();
        let (x, v, rho, s) = if predicted {
            (&self.xp, &self.vp, &self.rhop, &self.sp)
        } else {
            (&self.x, &self.v, &self.rho, &self.s)
        };
        let phys = self.phys;
        let mass = &self.mass;
        // The correction matrix of the latest evaluation (one stage old).
        let minv_of = if predicted { &self.k1 } else { &self.k2 };
        // Pressure, sigma/rho² and artificial stress per particle.
        self.prep.par_iter_mut().zip(minv_of.par_iter()).enumerate().with_min_len(512).for_each(
            |(a, (pr, old))| {
                let r = rho[a];
                // Equation of state p = K (rho/rho0 - 1).
                let p = phys.bulk * (r / phys.rho0 - 1.0);
                let sig = [s[a][0] - p, s[a][1] - p, s[a][3]];
                let inv_r2 = 1.0 / (r * r);
                *pr = Prep {
                    x: x[a],
                    v: v[a],
                    rho: r,
                    m: mass[a],
                    vol: mass[a] / r,
                    sr: {
                        let [xx, yy, xy] = [sig[0] * inv_r2, sig[1] * inv_r2, sig[2] * inv_r2];
                        let m = if phys.correct { old.minv } else { IDENTITY };
                        [
                            xx * m[0] + xy * m[2],
                            xx * m[1] + xy * m[3],
                            xy * m[0] + yy * m[2],
                            xy * m[1] + yy * m[3],
                        ]
                    },
                    ra: if phys.eps_as > 0.0 { artificial_stress(sig, r, phys.eps_as) } else { [0.0; 3] },
                };
            },
        );
        let t1 = Instant::now();
        let prep = &self.prep;
        let nl = &self.neighbours;
        let rates = if predicted { &mut self.k2 } else { &mut self.k1 };
        rates.par_iter_mut().enumerate().with_min_len(256).for_each(|(a, out)| {
            *out = if phys.kernel.is_wendland() {
                pair_sums::<true>(&phys, nl.of(a), &prep[a], s[a], prep)
            } else {
                pair_sums::<false>(&phys, nl.of(a), &prep[a], s[a], prep)
            };
        });
        let t2 = Instant::now();
        // Contact with the walls.
        let nw = self.walls.len();
        let walls = &self.walls;
        let law = self.contact;
        let forces = if predicted { &mut self.wall_force2 } else { &mut self.wall_force1 };
        let worst = if nw == 0 {
            None
        } else {
            rates
                .par_iter_mut()
                .zip(forces.par_chunks_mut(nw))
                .zip(self.clearance.par_chunks_mut(nw))
                .enumerate()
                .with_min_len(512)
                .map(|(a, ((rate, force), clear))| {
                    let mut worst: Option<(f64, usize)> = None;
                    for (w, wall) in walls.iter().enumerate() {
                        force[w] = 0.0;
                        let p = x[a];
                        if wall.is_fixed() {
                            let c = &mut clear[w];
                            if norm([p[0] - c.at[0], p[1] - c.at[1]]) < c.free {
                                continue;
                            }
                        }
                        let prox = wall.proximity(p, t);
                        if wall.is_fixed() {
                            clear[w] = Clearance { at: p, free: -(prox.distance + law.offset) };
                        }
                        if worst.is_none_or(|(d, _)| prox.distance > d) {
                            worst = Some((prox.distance, a));
                        }
                        if let Some((f, fn_)) = law.force(&prox, v[a]) {
                            let inv_m = 1.0 / mass[a];
                            rate.acc[0] += f[0] * inv_m;
                            rate.acc[1] += f[1] * inv_m;
                            force[w] = fn_;
                        }
                    }
                    worst
                })
                .reduce(
                    || None,
                    |p, q| match (p, q) {
                        (Some(a), Some(b)) => {
                            Some(if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a })
                        }
                        (a, None) => a,
                        (None, b) => b,
                    },
                )
        };
        let t3 = Instant::now();
        self.timers[Stage::Stress as usize] += (t1 - t0).as_secs_f64();
        self.timers[Stage::Assembly as usize] += (t2 - t1).as_secs_f64();
        self.timers[Stage::Contact as usize] += (t3 - t2).as_secs_f64();
        if let Some((d, a)) = worst
            && d > 0.5 * self.spacing
        {
            return Err(Failure {
                reason: format!(
                    "particle {a} is {d:.4} mm inside a wall (tolerance {:.4} mm) at t = {t:.6e} s",
                    0.5 * self.spacing
                ),
            });
        }
        Ok(())
    }

    /// Predictor: `y* = y + dt f(y)`, deviator returned to the yield surface.
    fn predict(&mut self, dt: f64) {
        let t0 = Instant::now();
        let (g, hmod) = (self.phys.shear, self.material.hardening_modulus);
        let (sy0, k1) = (self.material.yield_stress, &self.k1);
        let (x, v, rho, s, eps) = (&self.x, &self.v, &self.rho, &self.s, &self.eps_p);
        self.xp
            .par_iter_mut()
            .zip(self.vp.par_iter_mut())
            .zip(self.rhop.par_iter_mut())
            .zip(self.sp.par_iter_mut())
            .enumerate()
            .with_min_len(512)
            .for_each(|(a, (((xp, vp), rp), sp))| {
                let k = &k1[a];
                *xp = [x[a][0] + dt * k.vel[0], x[a][1] + dt * k.vel[1]];
                *vp = [v[a][0] + dt * k.acc[0], v[a][1] + dt * k.acc[1]];
                *rp = rho[a] + dt * k.drho;
                let trial = std::array::from_fn(|i| s[a][i] + dt * k.ds[i]);
                *sp = radial_return(trial, sy0 + hmod * eps[a], g, hmod).deviator;
            });
        self.timers[Stage::Integrate as usize] += t0.elapsed().as_secs_f64();
    }

    /// Corrector: `y' = y + dt/2 (f(y) + f(y*))`; radial return, plastic strain and work.
    fn correct(&mut self, dt: f64) {
        let t0 = Instant::now();
        let (g, hmod) = (self.phys.shear, self.material.hardening_modulus);
        let sy0 = self.material.yield_stress;
        let (k1, k2, mass) = (&self.k1, &self.k2, &self.mass);
        let h = 0.5 * dt;
        self.x
            .par_iter_mut()
            .zip(self.v.par_iter_mut())
            .zip(self.rho.par_iter_mut())
            .zip(self.s.par_iter_mut())
            .zip(self.eps_p.par_iter_mut())
            .zip(self.plastic_increment.par_iter_mut())
            .enumerate()
            .with_min_len(512)
            .for_each(|(a, (((((x, v), rho), s), eps), dwp))| {
                let (p, q) = (&k1[a], &k2[a]);
                *x = [x[0] + h * (p.vel[0] + q.vel[0]), x[1] + h * (p.vel[1] + q.vel[1])];
                *v = [v[0] + h * (p.acc[0] + q.acc[0]), v[1] + h * (p.acc[1] + q.acc[1])];
                *rho += h * (p.drho + q.drho);
                let trial = std::array::from_fn(|i| s[i] + h * (p.ds[i] + q.ds[i]));
                // Paper eqs. (1)–(6): Wilkins radial return with linear hardening.
                let sy = sy0 + hmod * *eps;
                let ret = radial_return(trial, sy, g, hmod);
                *s = ret.deviator;
                *eps += ret.d_eps_p;
                // Plastic dissipation (m/rho) (sigma_y + H d_eps_p/2) d_eps_p.
                *dwp = mass[a] / *rho * (sy + 0.5 * hmod * ret.d_eps_p) * ret.d_eps_p;
            });
        self.timers[Stage::Stress as usize] += t0.elapsed().as_secs_f64();
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Neighbour-list rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Nominal particle spacing dx, mm.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Smoothing length h, mm.
    pub fn smoothing_length(&self) -> f64 {
        self.phys.kernel.h()
    }

    /// Reference positions, mm.
    pub fn reference(&self) -> &[Vec2] {
        &self.reference
    }

    /// Current positions, mm.
    pub fn positions(&self) -> &[Vec2] {
        &self.x
    }

    /// Current velocities, mm/s.
    pub fn velocities(&self) -> &[Vec2] {
        &self.v
    }

    /// Equivalent plastic strain per particle.
    pub fn plastic_strain(&self) -> &[f64] {
        &self.eps_p
    }

    /// Particle masses per unit thickness, t/mm.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }

    /// Particle volumes (areas) `m/rho`, mm².
    pub fn volume(&self, a: usize) -> f64 {
        self.mass[a] / self.rho[a]
    }

    /// Pressure `K (rho/rho0 - 1)` of particle `a`, MPa.
    pub fn pressure(&self, a: usize) -> f64 {
        self.phys.bulk * (self.rho[a] / self.phys.rho0 - 1.0)
    }

    /// Cauchy stress `[xx, yy, zz, xy] = S - p I` of particle `a`, MPa.
    pub fn stress(&self, a: usize) -> [f64; 4] {
        let p = self.pressure(a);
        let s = self.s[a];
        [s[0] - p, s[1] - p, s[2] - p, s[3]]
    }

    /// Normal force of wall `w` over the last step (mean of the two stages), N/mm,
    /// positive when the body presses on it.
    pub fn wall_force(&self, w: usize) -> f64 {
        self.wall_forces[w]
    }

    /// Work done on the body by wall `w` so far, N mm/mm.
    pub fn wall_work(&self, w: usize) -> f64 {
        self.wall_work[w]
    }

    /// Wall `w`'s travel now, mm.
    pub fn wall_travel(&self, w: usize) -> f64 {
        self.walls[w].travel(self.t)
    }

    /// Kinetic energy per unit thickness, N mm/mm.
    pub fn kinetic_energy(&self) -> f64 {
        self.kinetic
    }

    /// Plastic work per unit thickness so far, N mm/mm.
    pub fn plastic_work(&self) -> f64 {
        self.plastic_work
    }

    /// Work done by all walls so far, N mm/mm.
    pub fn external_work(&self) -> f64 {
        self.external_work
    }

    /// Largest particle speed, mm/s.
    pub fn max_speed(&self) -> f64 {
        self.v_max
    }

    /// Wall time per solver stage so far.
    pub fn stage_timers(&self) -> StageTimers {
        let mut t = StageTimers::default();
        for (name, s) in STAGE_NAMES.iter().zip(self.timers) {
            t.add(name, s);
        }
        t
    }
}

/// The gather sums of particle `pa` (deviator `sa`) over its neighbours, and its stress rate.
#[inline(always)]
fn pair_sums<const WENDLAND: bool>(
    ph: &Physics,
    nbrs: &[u32],
    pa: &Prep,
    sa: [f64; 4],
    prep: &[Prep],
) -> Rate {
    let (xa, va, ra) = (pa.x, pa.v, pa.rho);
    let h = ph.kernel.h();
    let support2 = 4.0 * h * h;
    let mut drho = 0.0;
    let mut l = [0.0; 4];
    let mut acc = [0.0; 2];
    let mut xs = [0.0; 2];
    // Gradient-correction matrix M_kj = sum V_b (x_b - x_a)_k grad_j W (Bonet & Lok 1999).
    let mut mc = [0.0; 4];
    for &b in nbrs {
        let pb = &prep[b as usize];
        let dx = [xa[0] - pb.x[0], xa[1] - pb.x[1]];
        let r2 = dx[0] * dx[0] + dx[1] * dx[1];
        if r2 >= support2 {
            continue;
        }
        let r = r2.sqrt();
        let (w, g) = ph.kernel.eval_in_support::<WENDLAND>(r);
        let grad = [g * dx[0], g * dx[1]];
        let dv = [va[0] - pb.v[0], va[1] - pb.v[1]];
        let mb = pb.m;
        // Continuity: drho_a/dt = sum m_b v_ab . grad W.
        drho += mb * (dv[0] * grad[0] + dv[1] * grad[1]);
        // Velocity gradient L_ij = -sum (m_b/rho_b) v_ab,i grad_j W.
        let vb = pb.vol;
        l[0] -= vb * dv[0] * grad[0];
        l[1] -= vb * dv[0] * grad[1];
        l[2] -= vb * dv[1] * grad[0];
        l[3] -= vb * dv[1] * grad[1];
        mc[0] -= vb * dx[0] * grad[0];
        mc[1] -= vb * dx[0] * grad[1];
        mc[2] -= vb * dx[1] * grad[0];
        mc[3] -= vb * dx[1] * grad[1];
        // Monaghan viscosity and Gray artificial stress.
        let vr = dv[0] * dx[0] + dv[1] * dx[1];
        let pi = viscosity(vr, r2, h, ph.c, 0.5 * (ra + pb.rho), ph.alpha, ph.beta);
        let (mut txx, mut txy, mut tyx, mut tyy) =
            (pa.sr[0] + pb.sr[0] - pi, pa.sr[1] + pb.sr[1], pa.sr[2] + pb.sr[2], pa.sr[3] + pb.sr[3] - pi);
        if ph.eps_as > 0.0 {
            let q = w * ph.inv_w_dx;
            let f = match ph.n_as_int {
                Some(4) => {
                    let q2 = q * q;
                    q2 * q2
                }
                Some(n) => q.powi(n),
                None => q.powf(ph.n_as),
            };
            txx += f * (pa.ra[0] + pb.ra[0]);
            tyy += f * (pa.ra[1] + pb.ra[1]);
            txy += f * (pa.ra[2] + pb.ra[2]);
            tyx += f * (pa.ra[2] + pb.ra[2]);
        }
        // Momentum: dv_a/dt = sum m_b (sigma_a/rho_a² + sigma_b/rho_b² + ...) . grad W.
        acc[0] += mb * (txx * grad[0] + txy * grad[1]);
        acc[1] += mb * (tyx * grad[0] + tyy * grad[1]);
        if ph.xsph > 0.0 {
            let k = mb / (0.5 * (ra + pb.rho)) * w;
            xs[0] -= k * dv[0];
            xs[1] -= k * dv[1];
        }
    }
    let mut minv = IDENTITY;
    if ph.correct {
        // Corrected gradient L M^-1: exact for linear velocity fields, also at the surface;
        // the continuity equation then uses the same divergence, drho/dt = -rho tr(L).
        let det = mc[0] * mc[3] - mc[1] * mc[2];
        if det > MIN_CORRECTION_DET {
            let inv = [mc[3] / det, -mc[1] / det, -mc[2] / det, mc[0] / det];
            minv = inv;
            l = [
                l[0] * inv[0] + l[1] * inv[2],
                l[0] * inv[1] + l[1] * inv[3],
                l[2] * inv[0] + l[3] * inv[2],
                l[2] * inv[1] + l[3] * inv[3],
            ];
            drho = -ra * (l[0] + l[3]);
        }
    }
    Rate {
        acc,
        vel: [va[0] + ph.xsph * xs[0], va[1] + ph.xsph * xs[1]],
        drho,
        ds: stress_rate(l, sa, ph.shear),
        minv,
    }
}

fn kinetic_energy(mass: &[f64], v: &[Vec2]) -> f64 {
    mass.iter().zip(v).map(|(m, u)| 0.5 * m * (u[0] * u[0] + u[1] * u[1])).sum()
}

/// Rejects settings the solver cannot use.
pub fn check_settings(s: &SphSettings) -> Result<(), SphError> {
    let bad = |what: &str| Err(SphError::Settings(what.to_string()));
    if !(s.spacing_mm.is_finite() && s.spacing_mm > 0.0) {
        return bad(&format!("spacing {} mm must be positive", s.spacing_mm));
    }
    if !(1.0..=2.5).contains(&s.smoothing_ratio) {
        return bad(&format!("smoothing_ratio {} outside [1, 2.5]", s.smoothing_ratio));
    }
    // Up to 2, as the case schema allows: the stability study runs past the explicit
    // limit on purpose, and the run then fails as unstable.
    if !(s.cfl > 0.0 && s.cfl <= 2.0) {
        return bad(&format!("cfl {} outside (0, 2]", s.cfl));
    }
    if !(s.viscosity_alpha >= 0.0 && s.viscosity_beta >= 0.0) {
        return bad("artificial viscosity coefficients must be non-negative");
    }
    if !(s.artificial_stress >= 0.0 && s.artificial_stress_exponent > 0.0) {
        return bad("artificial stress epsilon must be >= 0 and its exponent > 0");
    }
    if !(0.0..=1.0).contains(&s.xsph) {
        return bad(&format!("xsph {} outside [0, 1]", s.xsph));
    }
    if !(s.contact_stiffness.is_finite() && s.contact_stiffness > 0.0) {
        return bad(&format!("contact_stiffness {} must be positive", s.contact_stiffness));
    }
    Ok(())
}
