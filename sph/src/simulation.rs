//! The elastoplastic SPH system and its step loop (SPEC §2): the particle state, the
//! rates of a stage ([`crate::rates`]), wall contact ([`crate::contact`]) and the time
//! integrators (the predictor–corrector and kick–drift–kick of [`crate::integrator`], the
//! Störmer–Verlet of [`crate::verlet`]), with the energy integrals, the stability checks
//! and the stage timers.

use crate::SphError;
use crate::body::Particles;
use crate::cell_list::NeighbourList;
use crate::contact::{Clearance, wall_contact};
use crate::integrator;
use crate::kernel::SmoothingKernel;
use crate::rates::{IDENTITY, Physics, Rate, RateBuffers, pair_pass, prepare};
use crate::state::State;
use crate::verlet;
use crate::walls::{CONTACT_DAMPING_RATIO, ContactLaw, Wall};
use ecap_scene::vec2::norm;
use ecap_scene::{Integrator, Material, SphSettings, StageTimers, Vec2};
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

/// Particles per partial sum of the per-step totals (kinetic energy, plastic work).
const TOTALS_CHUNK: usize = 1024;

/// One chunk's share of the per-step totals.
#[derive(Clone, Copy, Debug, Default)]
struct Totals {
    kinetic: f64,
    v2_max: f64,
    plastic: f64,
    d2_max: f64,
    finite: bool,
}

/// Everything of a [`Simulation`] that changes as it steps: with the same [`Setup`], what
/// [`Simulation::restore`] needs to go on exactly (bitwise) as the original would have.
/// The neighbour list is not stored: it is rebuilt from the positions it was built at.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulationState {
    now: State,
    eps_p: Vec<f64>,
    k1: Vec<Rate>,
    k2: Vec<Rate>,
    k1_current: bool,
    wall_force1: Vec<f64>,
    wall_force2: Vec<f64>,
    clearance: Vec<Clearance>,
    plastic_increment: Vec<f64>,
    built_at: Vec<Vec2>,
    displacement: f64,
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
    timers: [f64; 5],
}

/// The particle system, its walls and its clock.
pub struct Simulation {
    material: Material,
    phys: Physics,
    cfl: f64,
    spacing: f64,
    walls: Vec<Wall>,
    contact: ContactLaw,
    skin: f64,
    integrator: Integrator,
    reference: Vec<Vec2>,
    mass: Vec<f64>,
    /// The state at the start of the step.
    now: State,
    eps_p: Vec<f64>,
    /// The predicted state.
    pred: State,
    /// Rates at the start of the step and at the predicted state (Störmer–Verlet: of the
    /// last step's end and of this step's).
    k1: Vec<Rate>,
    k2: Vec<Rate>,
    /// Whether `k1` holds the rates of the current state for the kick–drift–kick or the
    /// Störmer–Verlet (false after the velocities were set from outside).
    k1_current: bool,
    prep: Vec<crate::rates::Prep>,
    pair_buffers: RateBuffers,
    passes: verlet::Passes,
    wall_force1: Vec<f64>,
    wall_force2: Vec<f64>,
    clearance: Vec<Clearance>,
    plastic_increment: Vec<f64>,
    neighbours: NeighbourList,
    /// Largest displacement of any particle since the last rebuild, mm.
    displacement: f64,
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
        let state = State::at_rest(x.clone(), material.density);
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
            integrator: settings.integrator,
            reference: x,
            mass: vec![mass_a; n],
            pred: state.clone(),
            now: state,
            eps_p: vec![0.0; n],
            k1: vec![Rate::default(); n],
            k2: vec![Rate::default(); n],
            k1_current: false,
            prep: vec![Default::default(); n],
            pair_buffers: RateBuffers::default(),
            passes: verlet::Passes::default(),
            wall_force1: vec![0.0; n * nw],
            wall_force2: vec![0.0; n * nw],
            clearance: vec![Clearance::UNKNOWN; n * nw],
            plastic_increment: vec![0.0; n],
            neighbours: NeighbourList::new(n, radius, stride),
            displacement: 0.0,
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
        if sim.integrator == Integrator::Verlet {
            sim.verlet_refresh().map_err(|f| SphError::Settings(f.reason))?;
            return Ok(sim);
        }
        // One evaluation of the initial state gives every particle its correction matrix.
        for k in &mut sim.k2 {
            k.minv = IDENTITY;
        }
        sim.evaluate(false, 0.0).map_err(|f| SphError::Settings(f.reason))?;
        for (k2, k1) in sim.k2.iter_mut().zip(&sim.k1) {
            k2.minv = k1.minv;
        }
        sim.k1_current = true;
        Ok(sim)
    }

    /// The state that [`Simulation::restore`] continues from.
    pub fn snapshot(&self) -> SimulationState {
        SimulationState {
            now: self.now.clone(),
            eps_p: self.eps_p.clone(),
            k1: self.k1.clone(),
            k2: self.k2.clone(),
            k1_current: self.k1_current,
            wall_force1: self.wall_force1.clone(),
            wall_force2: self.wall_force2.clone(),
            clearance: self.clearance.clone(),
            plastic_increment: self.plastic_increment.clone(),
            built_at: self.neighbours.built_at().to_vec(),
            displacement: self.displacement,
            t: self.t,
            steps: self.steps,
            rebuilds: self.rebuilds,
            v_max: self.v_max,
            kinetic: self.kinetic,
            kinetic0: self.kinetic0,
            plastic_work: self.plastic_work,
            external_work: self.external_work,
            wall_forces: self.wall_forces.clone(),
            wall_work: self.wall_work.clone(),
            timers: self.timers,
        }
    }

    /// Continues from `state`, a [`Simulation::snapshot`] of a simulation of the same setup;
    /// a state of another size (particles or walls) is refused and `self` left as it was.
    pub fn restore(&mut self, state: SimulationState) -> Result<(), SphError> {
        let (n, nw) = (self.len(), self.walls.len());
        let fits = [
            state.now.x.len(),
            state.now.v.len(),
            state.now.rho.len(),
            state.now.s.len(),
            state.eps_p.len(),
            state.k1.len(),
            state.k2.len(),
            state.plastic_increment.len(),
            state.built_at.len(),
        ]
        .iter()
        .all(|&l| l == n)
            && [state.wall_force1.len(), state.wall_force2.len(), state.clearance.len()]
                .iter()
                .all(|&l| l == n * nw)
            && state.wall_forces.len() == nw
            && state.wall_work.len() == nw;
        if !fits {
            return Err(SphError::Resume(format!(
                "the state does not fit this setup of {n} particles and {nw} walls"
            )));
        }
        self.neighbours.rebuild(&state.built_at).map_err(|o| {
            SphError::Resume(format!("rebuilding the neighbour list: particle {} overflows", o.particle))
        })?;
        self.pred = state.now.clone();
        self.now = state.now;
        self.eps_p = state.eps_p;
        self.k1 = state.k1;
        self.k2 = state.k2;
        self.k1_current = state.k1_current;
        self.wall_force1 = state.wall_force1;
        self.wall_force2 = state.wall_force2;
        self.clearance = state.clearance;
        self.plastic_increment = state.plastic_increment;
        self.displacement = state.displacement;
        self.t = state.t;
        self.steps = state.steps;
        self.rebuilds = state.rebuilds;
        self.v_max = state.v_max;
        self.kinetic = state.kinetic;
        self.kinetic0 = state.kinetic0;
        self.plastic_work = state.plastic_work;
        self.external_work = state.external_work;
        self.wall_forces = state.wall_forces;
        self.wall_work = state.wall_work;
        self.timers = state.timers;
        Ok(())
    }

    /// Sets every particle's velocity (before the first step, for impact-type tests).
    pub fn set_velocity(&mut self, v: impl Fn(Vec2) -> Vec2) {
        for (vi, xi) in self.now.v.iter_mut().zip(&self.now.x) {
            *vi = v(*xi);
        }
        self.k1_current = false;
        self.kinetic = kinetic_energy(&self.mass, &self.now.v);
        self.kinetic0 = self.kinetic;
        self.v_max = self.now.v.iter().map(|u| norm(*u)).fold(0.0, f64::max);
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
        if 2.0 * self.displacement > self.skin {
            self.rebuild_neighbours()?;
        }
        let t1 = Instant::now();
        self.timers[Stage::Search as usize] += (t1 - t0).as_secs_f64();

        let carry = self.integrator != Integrator::PredictorCorrector;
        if self.integrator == Integrator::Verlet {
            self.verlet_step(dt)?;
        } else {
            self.predict_correct_step(dt)?;
        }
        let t2 = Instant::now();
        let nw = self.walls.len();
        for w in 0..nw {
            // The force acting over the step is the mean of the two stages (Heun) or of the
            // step's two ends (the trapezoid of the kicks: kick–drift–kick, Störmer–Verlet).
            let f1: f64 = self.wall_force1.iter().skip(w).step_by(nw).sum();
            let f2: f64 = self.wall_force2.iter().skip(w).step_by(nw).sum();
            let f = 0.5 * (f1 + f2);
            let ds = self.walls[w].travel(self.t + dt) - self.walls[w].travel(self.t);
            self.wall_forces[w] = f;
            self.wall_work[w] += f * ds;
            self.external_work += f * ds;
        }
        if carry {
            // The rates at the step's end start the next step.
            std::mem::swap(&mut self.k1, &mut self.k2);
            std::mem::swap(&mut self.wall_force1, &mut self.wall_force2);
            self.k1_current = true;
        }
        self.t += dt;
        self.steps += 1;
        // Per-step totals in fixed chunks, added in chunk order (thread-count independent),
        // with the largest displacement since the last rebuild (the next step's skin test).
        let st = &self.now;
        let parts: Vec<Totals> =
            st.v.par_chunks(TOTALS_CHUNK)
                .zip(st.x.par_chunks(TOTALS_CHUNK))
                .zip(self.neighbours.built_at().par_chunks(TOTALS_CHUNK))
                .zip(st.rho.par_chunks(TOTALS_CHUNK))
                .zip(self.mass.par_chunks(TOTALS_CHUNK))
                .zip(self.plastic_increment.par_chunks(TOTALS_CHUNK))
                .map(|(((((v, x), x0), rho), m), dwp)| {
                    let mut t = Totals { finite: true, ..Totals::default() };
                    for a in 0..v.len() {
                        let v2 = v[a][0] * v[a][0] + v[a][1] * v[a][1];
                        t.kinetic += 0.5 * m[a] * v2;
                        t.v2_max = t.v2_max.max(v2);
                        t.plastic += dwp[a];
                        let d = [x[a][0] - x0[a][0], x[a][1] - x0[a][1]];
                        t.d2_max = t.d2_max.max(d[0] * d[0] + d[1] * d[1]);
                        t.finite &= x[a][0].is_finite() && x[a][1].is_finite() && rho[a].is_finite();
                    }
                    t
                })
                .collect();
        let (mut kinetic, mut v_max, mut d2_max, mut finite) = (0.0, 0.0f64, 0.0f64, true);
        for t in parts {
            kinetic += t.kinetic;
            v_max = v_max.max(t.v2_max);
            d2_max = d2_max.max(t.d2_max);
            self.plastic_work += t.plastic;
            finite &= t.finite;
        }
        self.displacement = d2_max.sqrt();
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

    /// One predictor–corrector or kick–drift–kick step ([`crate::integrator`]): the rates
    /// at the predicted state into `k2`, the corrected state into `now`.
    fn predict_correct_step(&mut self, dt: f64) -> Result<(), Failure> {
        // Stage 1 at (x, v, rho, S) and time t (kick–drift–kick: the last step's end).
        let kdk = self.integrator == Integrator::KickDriftKick;
        if !(kdk && self.k1_current) {
            self.evaluate(false, self.t)?;
        }
        let tp = Instant::now();
        integrator::predict(
            self.integrator,
            dt,
            &self.material,
            &self.now,
            &self.eps_p,
            &self.k1,
            &mut self.pred,
        );
        self.timers[Stage::Integrate as usize] += tp.elapsed().as_secs_f64();
        // Stage 2 at the predicted state and time t + dt.
        self.evaluate(true, self.t + dt)?;
        let tc = Instant::now();
        integrator::correct(
            self.integrator,
            dt,
            &self.material,
            &self.k1,
            &self.k2,
            &self.mass,
            &self.pred.x,
            &mut self.now,
            &mut self.eps_p,
            &mut self.plastic_increment,
        );
        self.timers[Stage::Stress as usize] += tc.elapsed().as_secs_f64();

        Ok(())
    }

    /// One Störmer–Verlet step ([`crate::verlet`], steps 1–5 of its scheme) from the rates of
    /// the last step's end in `k1`; this step's end rates into `k2`.
    fn verlet_step(&mut self, dt: f64) -> Result<(), Failure> {
        if !self.k1_current {
            self.verlet_refresh()?;
        }
        let t0 = Instant::now();
        // Steps 1–2: v_{n+1/2} = v_n + dt/2 a_n; x_{n+1} = x_n + dt u_{n+1/2}.
        verlet::kick_drift(dt, &mut self.now, &self.k1, &self.mass, &mut self.prep);
        let t1 = Instant::now();
        // Step 3, pass A at (x_{n+1}, v_{n+1/2}): L, M, drho/dt, XSPH; the kernel kept.
        verlet::kinematic_pass(&self.phys, &self.neighbours, &self.prep, &mut self.passes);
        let t2 = Instant::now();
        // Step 3: rho_{n+1} = rho_n + dt drho/dt; S_{n+1} = return(S_n + dt dS/dt(L, S_n)).
        verlet::update(
            &self.phys,
            &self.material,
            Some(dt),
            &self.passes,
            &mut self.now,
            &mut self.eps_p,
            &mut self.plastic_increment,
            &mut self.prep,
            &mut self.k2,
        );
        let t3 = Instant::now();
        // Step 4, pass B at x_{n+1}: a_{n+1} from sigma_{n+1}, M^-1_{n+1} and Pi(v_{n+1/2}).
        verlet::force_pass(&self.phys, &self.prep, &mut self.passes, &mut self.k2);
        let t4 = Instant::now();
        // Step 4: the walls' contact at (x_{n+1}, v_{n+1/2}, t_{n+1}).
        let (now, t) = (&self.now, self.t + dt);
        let contact = self.contact;
        apply_contact(
            &self.walls,
            contact,
            self.spacing,
            &now.x,
            &now.v,
            &self.mass,
            t,
            &mut self.k2,
            &mut self.wall_force2,
            &mut self.clearance,
        )?;
        let t5 = Instant::now();
        // Step 5: v_{n+1} = v_{n+1/2} + dt/2 a_{n+1}.
        verlet::kick(dt, &mut self.now.v, &self.k2);
        let t6 = Instant::now();
        self.timers[Stage::Integrate as usize] += (t1 - t0).as_secs_f64() + (t6 - t5).as_secs_f64();
        self.timers[Stage::Assembly as usize] += (t2 - t1).as_secs_f64() + (t4 - t3).as_secs_f64();
        self.timers[Stage::Stress as usize] += (t3 - t2).as_secs_f64();
        self.timers[Stage::Contact as usize] += (t5 - t4).as_secs_f64();
        Ok(())
    }

    /// The Störmer–Verlet rates of the current state `(x_n, v_n, rho_n, S_n)` at time `t`
    /// into `k1` (passes A and B without a step: before the first step, or after the
    /// velocities were set from outside).
    fn verlet_refresh(&mut self) -> Result<(), Failure> {
        let t0 = Instant::now();
        verlet::gather(&self.now, &self.mass, &mut self.prep);
        verlet::kinematic_pass(&self.phys, &self.neighbours, &self.prep, &mut self.passes);
        verlet::update(
            &self.phys,
            &self.material,
            None,
            &self.passes,
            &mut self.now,
            &mut self.eps_p,
            &mut self.plastic_increment,
            &mut self.prep,
            &mut self.k1,
        );
        verlet::force_pass(&self.phys, &self.prep, &mut self.passes, &mut self.k1);
        let now = &self.now;
        let r = apply_contact(
            &self.walls,
            self.contact,
            self.spacing,
            &now.x,
            &now.v,
            &self.mass,
            self.t,
            &mut self.k1,
            &mut self.wall_force1,
            &mut self.clearance,
        );
        self.timers[Stage::Assembly as usize] += t0.elapsed().as_secs_f64();
        self.k1_current = true;
        r
    }

    fn rebuild_neighbours(&mut self) -> Result<(), Failure> {
        self.rebuilds += 1;
        self.displacement = 0.0;
        self.neighbours.rebuild(&self.now.x).map_err(|o| Failure {
            reason: format!(
                "particle {} has {} neighbours of higher index, more than the {} slots (particles clumped)",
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
        let st = if predicted { &self.pred } else { &self.now };
        // The correction matrix of the latest evaluation (one stage old).
        let minv_of = if predicted { &self.k1 } else { &self.k2 };
        prepare(&self.phys, st, &self.mass, minv_of, &mut self.prep);
        let t1 = Instant::now();
        let rates = if predicted { &mut self.k2 } else { &mut self.k1 };
        pair_pass(&self.phys, &self.neighbours, &self.prep, &st.s, rates, &mut self.pair_buffers);
        let t2 = Instant::now();
        let forces = if predicted { &mut self.wall_force2 } else { &mut self.wall_force1 };
        let r = apply_contact(
            &self.walls,
            self.contact,
            self.spacing,
            &st.x,
            &st.v,
            &self.mass,
            t,
            rates,
            forces,
            &mut self.clearance,
        );
        let t3 = Instant::now();
        self.timers[Stage::Stress as usize] += (t1 - t0).as_secs_f64();
        self.timers[Stage::Assembly as usize] += (t2 - t1).as_secs_f64();
        self.timers[Stage::Contact as usize] += (t3 - t2).as_secs_f64();
        r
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
        self.now.x.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.now.x.is_empty()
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
        &self.now.x
    }

    /// Current velocities, mm/s.
    pub fn velocities(&self) -> &[Vec2] {
        &self.now.v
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
        self.mass[a] / self.now.rho[a]
    }

    /// Pressure `K (rho/rho0 - 1)` of particle `a`, MPa.
    pub fn pressure(&self, a: usize) -> f64 {
        self.phys.bulk * (self.now.rho[a] / self.phys.rho0 - 1.0)
    }

    /// Cauchy stress `[xx, yy, zz, xy] = S - p I` of particle `a`, MPa.
    pub fn stress(&self, a: usize) -> [f64; 4] {
        let p = self.pressure(a);
        let s = self.now.s[a];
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

/// The walls' contact forces on particles at `x` moving at `v` at time `t`, added to
/// `rates` (the normal force per particle and wall into `forces`); a particle centre more
/// than `spacing/2` inside a wall is a failure.
#[allow(clippy::too_many_arguments)]
fn apply_contact(
    walls: &[Wall],
    law: ContactLaw,
    spacing: f64,
    x: &[Vec2],
    v: &[Vec2],
    mass: &[f64],
    t: f64,
    rates: &mut [Rate],
    forces: &mut [f64],
    clearance: &mut [Clearance],
) -> Result<(), Failure> {
    let worst = wall_contact(walls, law, x, v, mass, t, rates, forces, clearance);
    if let Some((d, a)) = worst
        && d > 0.5 * spacing
    {
        return Err(Failure {
            reason: format!(
                "particle {a} is {d:.4} mm inside a wall (tolerance {:.4} mm) at t = {t:.6e} s",
                0.5 * spacing
            ),
        });
    }
    Ok(())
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
