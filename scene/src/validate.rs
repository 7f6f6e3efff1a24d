//! Validation of a parsed case: every non-physical or unusable value is an error naming
//! the field and the reason.

use crate::case::{CaseFile, Scene};
use crate::die::Die;
use crate::error::CaseError;
use crate::material::Material;

/// 1 kg/m³ in t/mm³.
const KG_M3: f64 = 1e-12;

pub(crate) struct Check<'a> {
    pub(crate) origin: &'a str,
}

impl Check<'_> {
    pub(crate) fn fail(&self, field: &str, reason: impl Into<String>) -> CaseError {
        CaseError::Invalid { path: self.origin.to_string(), field: field.to_string(), reason: reason.into() }
    }

    pub(crate) fn finite(&self, field: &str, v: f64) -> Result<(), CaseError> {
        if v.is_finite() { Ok(()) } else { Err(self.fail(field, format!("{v} is not a finite number"))) }
    }

    pub(crate) fn positive(&self, field: &str, v: f64) -> Result<(), CaseError> {
        self.finite(field, v)?;
        if v > 0.0 { Ok(()) } else { Err(self.fail(field, format!("must be > 0, got {v}"))) }
    }

    pub(crate) fn non_negative(&self, field: &str, v: f64) -> Result<(), CaseError> {
        self.finite(field, v)?;
        if v >= 0.0 { Ok(()) } else { Err(self.fail(field, format!("must be >= 0, got {v}"))) }
    }

    /// A plausibility window that catches values given in the wrong unit.
    pub(crate) fn unit_window(
        &self,
        field: &str,
        v: f64,
        lo: f64,
        hi: f64,
        unit: &str,
        hint: &str,
    ) -> Result<(), CaseError> {
        if v < lo || v > hi {
            Err(self.fail(
                field,
                format!("{v} {unit} is outside the plausible range [{lo}, {hi}] {unit}; {hint}"),
            ))
        } else {
            Ok(())
        }
    }
}

/// Checks the case and builds the scene in code units.
pub fn validate(f: &CaseFile, origin: &str) -> Result<Scene, CaseError> {
    let c = Check { origin };
    if f.name.trim().is_empty() || !f.name.chars().all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch))
    {
        return Err(c.fail(
            "name",
            "must be non-empty and use only letters, digits, '-', '_' and '.' (it names the report folder)",
        ));
    }

    // Die.
    let w = f.die.channel_width_mm;
    c.positive("die.channel_width_mm", w)?;
    c.unit_window("die.channel_width_mm", w, 0.1, 1000.0, "mm", "is it in metres or micrometres?")?;
    let phi = f.die.channel_angle_deg;
    c.finite("die.channel_angle_deg", phi)?;
    if !(45.0..180.0).contains(&phi) {
        return Err(c.fail("die.channel_angle_deg", format!("must be in [45, 180) degrees, got {phi}")));
    }
    let psi = f.die.outer_angle_deg;
    c.finite("die.outer_angle_deg", psi)?;
    if psi < 0.0 || psi > 180.0 - phi + 1e-9 {
        return Err(c.fail(
            "die.outer_angle_deg",
            format!("must be in [0, 180 - channel_angle] = [0, {}] degrees, got {psi}", 180.0 - phi),
        ));
    }
    let r_in = f.die.inner_radius_mm;
    c.non_negative("die.inner_radius_mm", r_in)?;
    if r_in > w {
        return Err(
            c.fail("die.inner_radius_mm", format!("{r_in} mm is larger than the channel width {w} mm"))
        );
    }
    let die = Die::new(w, phi.to_radians(), psi.to_radians(), r_in);

    // Billet.
    let bw = f.billet.width_mm;
    c.positive("billet.width_mm", bw)?;
    if bw > w * (1.0 + 1e-12) {
        return Err(
            c.fail("billet.width_mm", format!("the billet ({bw} mm) is wider than the channel ({w} mm)"))
        );
    }
    let bl = f.billet.length_mm;
    c.positive("billet.length_mm", bl)?;
    c.unit_window("billet.length_mm", bl, 0.1, 10_000.0, "mm", "is it in metres?")?;
    let y0 = match f.billet.y0_mm {
        Some(y0) => {
            c.finite("billet.y0_mm", y0)?;
            let corners = [[-w, y0], [-w + bw, y0]];
            if corners.iter().any(|&p| die.distance(p) > 1e-9 * w) {
                return Err(c.fail(
                    "billet.y0_mm",
                    format!("a billet with its lower face at y = {y0} mm pokes into the die"),
                ));
            }
            y0
        }
        None => resting_height(&die, bw),
    };

    // Material.
    let m = &f.material;
    c.positive("material.density_kg_m3", m.density_kg_m3)?;
    c.unit_window(
        "material.density_kg_m3",
        m.density_kg_m3,
        100.0,
        30_000.0,
        "kg/m³",
        "is it in g/cm³ or t/mm³?",
    )?;
    c.positive("material.youngs_modulus_mpa", m.youngs_modulus_mpa)?;
    c.unit_window(
        "material.youngs_modulus_mpa",
        m.youngs_modulus_mpa,
        1.0,
        2.0e6,
        "MPa",
        "is it in Pa or GPa?",
    )?;
    let nu = m.poisson_ratio;
    check_poisson(&c, nu)?;
    c.positive("material.yield_stress_mpa", m.yield_stress_mpa)?;
    if m.yield_stress_mpa >= m.youngs_modulus_mpa {
        return Err(c.fail(
            "material.yield_stress_mpa",
            format!(
                "{} MPa is not below Young's modulus {} MPa: units mixed up?",
                m.yield_stress_mpa, m.youngs_modulus_mpa
            ),
        ));
    }
    c.non_negative("material.hardening_modulus_mpa", m.hardening_modulus_mpa)?;
    if m.hardening_modulus_mpa >= m.youngs_modulus_mpa {
        return Err(c.fail("material.hardening_modulus_mpa", "must be below Young's modulus"));
    }
    let material = Material {
        density: m.density_kg_m3 * KG_M3,
        youngs_modulus: m.youngs_modulus_mpa,
        poisson_ratio: nu,
        yield_stress: m.yield_stress_mpa,
        hardening_modulus: m.hardening_modulus_mpa,
    };

    // Process.
    let p = &f.process;
    c.positive("process.stroke_mm", p.stroke_mm)?;
    let travel_max = y0 + bl - corner_top(&die);
    if p.stroke_mm > travel_max {
        return Err(c.fail(
            "process.stroke_mm",
            format!(
                "{} mm is longer than the piston can travel before it reaches the exit channel ({travel_max:.2} mm)",
                p.stroke_mm
            ),
        ));
    }
    c.positive("process.piston_speed_mm_s", p.piston_speed_mm_s)?;
    let mach = p.piston_speed_mm_s / material.wave_speed();
    if mach > 0.05 {
        return Err(c.fail(
            "process.piston_speed_mm_s",
            format!(
                "{} mm/s is {:.1} % of the elastic wave speed: not a quasi-static pressing",
                p.piston_speed_mm_s,
                100.0 * mach
            ),
        ));
    }
    c.non_negative("process.ramp_mm", p.ramp_mm)?;
    if p.ramp_mm > p.stroke_mm {
        return Err(c.fail("process.ramp_mm", "the ramp is longer than the stroke"));
    }
    let mut frames = Vec::new();
    for (i, &fr) in p.frames.iter().enumerate() {
        if !(fr > 0.0 && fr <= 1.0) {
            return Err(c.fail(
                &format!("process.frames[{i}]"),
                format!("stroke fractions must be in (0, 1], got {fr}"),
            ));
        }
        frames.push(fr);
    }
    frames.push(1.0);
    frames.sort_by(f64::total_cmp);
    frames.dedup();

    // Friction.
    for (field, mu) in [
        ("contact.die_friction", f.contact.die_friction),
        ("contact.piston_friction", f.contact.piston_friction),
    ] {
        c.finite(field, mu)?;
        if !(0.0..=1.0).contains(&mu) {
            return Err(c.fail(field, format!("a Coulomb coefficient must be in [0, 1], got {mu}")));
        }
    }

    // Numerics.
    crate::sph_settings::check(&c, &f.sph)?;
    crate::fem_settings::check(&c, &f.fem)?;

    let res = &f.resolution;
    for (name, r) in [("coarse", &res.coarse), ("paper", &res.paper)] {
        let fld = format!("resolution.{name}.sph_spacing_mm");
        c.positive(&fld, r.sph_spacing_mm)?;
        if r.sph_spacing_mm > bw / 4.0 {
            return Err(c.fail(
                &fld,
                format!(
                    "{} mm is larger than W/4 = {} mm: fewer than 4 particles across",
                    r.sph_spacing_mm,
                    bw / 4.0
                ),
            ));
        }
        let fld = format!("resolution.{name}.fem_element_mm");
        c.positive(&fld, r.fem_element_mm)?;
        if r.fem_element_mm > bw / 4.0 {
            return Err(c.fail(
                &fld,
                format!(
                    "{} mm is larger than W/4 = {} mm: fewer than 4 elements across",
                    r.fem_element_mm,
                    bw / 4.0
                ),
            ));
        }
    }
    for (name, ladder) in [("sph_ladder_mm", &res.sph_ladder_mm), ("fem_ladder_mm", &res.fem_ladder_mm)] {
        for (i, &v) in ladder.iter().enumerate() {
            let fld = format!("resolution.{name}[{i}]");
            c.positive(&fld, v)?;
            if v > bw / 4.0 {
                return Err(c.fail(&fld, format!("{v} mm is larger than W/4 = {} mm", bw / 4.0)));
            }
        }
    }

    if let Some(b) = &f.regions.abcd {
        c.finite("regions.abcd.from_mm", b.from_mm)?;
        c.finite("regions.abcd.to_mm", b.to_mm)?;
        if b.from_mm < 0.0 || b.to_mm > bl || b.from_mm >= b.to_mm {
            return Err(c.fail(
                "regions.abcd",
                format!("the band must satisfy 0 <= from_mm < to_mm <= billet length {bl} mm"),
            ));
        }
    }
    if f.metrics.tip_tolerance_mm.is_some() {
        return Err(c.fail(
            "metrics.tip_tolerance_mm",
            "retired: the tip is now measured on the whole outline at a depth behind its foremost \
             point given in channel widths; use metrics.tip_depth_w (default 0.1) instead",
        ));
    }
    if let Some(d) = f.metrics.tip_depth_w {
        c.positive("metrics.tip_depth_w", d)?;
        if d > 2.0 {
            return Err(c.fail(
                "metrics.tip_depth_w",
                format!("{d} W reaches beyond the 2 W front region; must be at most 2"),
            ));
        }
    }
    c.positive("gate.tip_height_rel_tolerance", f.gate.tip_height_rel_tolerance)?;
    if let Some(t) = f.gate.front_distance_w {
        c.positive("gate.front_distance_w", t)?;
    }
    for (i, r) in f.references.iter().enumerate() {
        c.finite(&format!("reference[{i}].value"), r.value)?;
        c.non_negative(&format!("reference[{i}].tolerance"), r.tolerance)?;
        if !["sph", "fem", "any"].contains(&r.method.as_str()) {
            return Err(c.fail(
                &format!("reference[{i}].method"),
                format!("must be `sph`, `fem` or `any`, got `{}`", r.method),
            ));
        }
        if r.source.trim().is_empty() {
            return Err(c.fail(&format!("reference[{i}].source"), "say where the value comes from"));
        }
    }

    Ok(Scene {
        die,
        material,
        billet_width: bw,
        billet_length: bl,
        billet_origin: [-w, y0],
        stroke: p.stroke_mm,
        piston_speed: p.piston_speed_mm_s,
        ramp: p.ramp_mm,
        frames,
        die_friction: f.contact.die_friction,
        piston_friction: f.contact.piston_friction,
    })
}

/// Poisson's ratio of a stable isotropic solid, `material.poisson_ratio` in (-1, 0.5).
pub(crate) fn check_poisson(c: &Check, nu: f64) -> Result<(), CaseError> {
    c.finite("material.poisson_ratio", nu)?;
    if nu <= -1.0 || nu >= 0.5 {
        return Err(c.fail(
            "material.poisson_ratio",
            format!("must be in (-1, 0.5) for a stable isotropic solid, got {nu}"),
        ));
    }
    Ok(())
}

/// Height of the entry channel's lowest point where the piston must stop (the top of the
/// exit channel on the entry side: y = 0 for the inner corner).
fn corner_top(_die: &Die) -> f64 {
    0.0
}

/// The lowest lower-face height at which a billet of width `bw` (flush with the outer
/// wall) still lies inside the channels: it rests on the die (SPEC §1).
pub fn resting_height(die: &Die, bw: f64) -> f64 {
    let w = die.width;
    let fits = |y0: f64| -> bool {
        let n = 400;
        (0..=n).all(|i| die.distance([-w + bw * i as f64 / n as f64, y0]) <= 1e-12 * w)
    };
    let (mut lo, mut hi) = (-4.0 * w, 0.0);
    if (die.phi - std::f64::consts::FRAC_PI_2).abs() < 1e-12 {
        // Exact for phi = 90°: the lower-left corner touches the arc's upper end
        // (psi > 0), or the face lies on the exit floor (psi = 0).
        if die.psi == 0.0 {
            return -w;
        }
        if bw >= w {
            return die.geometry().arc_end_entry_mm[1];
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if fits(mid) { hi = mid } else { lo = mid }
    }
    hi
}
