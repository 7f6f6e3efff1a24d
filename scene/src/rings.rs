//! The colliding elastic rings of Gray, Monaghan & Swift (2001): two rings moving head-on,
//! the field's standard test of the tensile instability. An SPH-only case file with a
//! `[rings]` table instead of a die and a billet.

use crate::case::SphSettings;
use crate::error::CaseError;
use crate::material::Material;
use crate::validate::{Check, check_poisson};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Yield stress of the elastic rings, MPa: finite (the plastic work is a product with it)
/// and far above any stress an elastic impact reaches.
pub const ELASTIC_YIELD_MPA: f64 = 1e30;

/// One rings case file as written.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RingsFile {
    /// Short identifier, used for report folders.
    pub name: String,
    /// One line saying what the case is.
    pub description: String,
    /// Where the case comes from.
    #[serde(default)]
    pub source: String,
    /// Geometry, speed and duration.
    pub rings: RingsSpec,
    /// The rings' elastic material.
    pub material: ElasticSpec,
    /// SPH numerics (resolution-independent part).
    #[serde(default)]
    pub sph: SphSettings,
    /// Particle spacing.
    pub resolution: RingsResolution,
}

/// Two equal rings on the x axis, approaching each other.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RingsSpec {
    /// Inner radius in mm.
    pub inner_radius_mm: f64,
    /// Outer radius in mm.
    pub outer_radius_mm: f64,
    /// Gap between the rings' outer surfaces at the start, mm.
    pub gap_mm: f64,
    /// Speed of each ring towards the other as a fraction of the bulk sound speed sqrt(K/rho).
    pub speed_over_bulk_sound_speed: f64,
    /// Duration of the run in s.
    pub end_time_s: f64,
    /// Fractions (0, 1] of the duration at which frames are kept; 1.0 is always added.
    #[serde(default)]
    pub frames: Vec<f64>,
}

/// Isotropic elastic material in engineering units (no yield).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ElasticSpec {
    /// Density in kg/m³.
    pub density_kg_m3: f64,
    /// Young's modulus in MPa.
    pub youngs_modulus_mpa: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
}

/// The rings' particle spacing.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RingsResolution {
    /// Particle spacing in mm.
    pub spacing_mm: f64,
}

/// A validated rings case in code units (mm, t, s, N, MPa).
#[derive(Clone, Debug)]
pub struct RingsCase {
    /// The file as written.
    pub file: RingsFile,
    /// Where it was read from.
    pub origin: String,
    /// The elastic material (yield stress [`ELASTIC_YIELD_MPA`]: never reached).
    pub material: Material,
    /// Speed of each ring, mm/s.
    pub speed: f64,
    /// Frame times in s, ascending, ending at the end time.
    pub frame_times: Vec<f64>,
}

impl RingsCase {
    /// The SPH settings at the case's spacing.
    pub fn sph_settings(&self) -> SphSettings {
        let mut s = self.file.sph.clone();
        s.spacing_mm = self.file.resolution.spacing_mm;
        s
    }

    /// Centres of the left and right ring, mm.
    pub fn centres(&self) -> [[f64; 2]; 2] {
        let d = self.file.rings.outer_radius_mm + 0.5 * self.file.rings.gap_mm;
        [[-d, 0.0], [d, 0.0]]
    }

    /// Reads and validates a rings case file.
    pub fn load(path: &Path) -> Result<RingsCase, CaseError> {
        RingsCase::parse(&crate::case::read(path)?, &path.display().to_string())
    }

    /// Parses and validates rings case text; `origin` names it in messages.
    pub fn parse(text: &str, origin: &str) -> Result<RingsCase, CaseError> {
        let file: RingsFile = toml::from_str(text).map_err(|e| CaseError::Parse {
            path: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        validate(file, origin)
    }
}

fn validate(file: RingsFile, origin: &str) -> Result<RingsCase, CaseError> {
    let c = Check { origin };
    if file.name.trim().is_empty()
        || !file.name.chars().all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch))
    {
        return Err(c.fail("name", "must be non-empty and use only letters, digits, '-', '_' and '.'"));
    }
    let r = &file.rings;
    c.positive("rings.inner_radius_mm", r.inner_radius_mm)?;
    c.positive("rings.outer_radius_mm", r.outer_radius_mm)?;
    c.unit_window("rings.outer_radius_mm", r.outer_radius_mm, 0.1, 10_000.0, "mm", "is it in metres?")?;
    if r.inner_radius_mm >= r.outer_radius_mm {
        return Err(c.fail(
            "rings.inner_radius_mm",
            format!("{} mm is not below the outer radius {} mm", r.inner_radius_mm, r.outer_radius_mm),
        ));
    }
    c.non_negative("rings.gap_mm", r.gap_mm)?;
    c.positive("rings.speed_over_bulk_sound_speed", r.speed_over_bulk_sound_speed)?;
    if r.speed_over_bulk_sound_speed >= 1.0 {
        return Err(c.fail("rings.speed_over_bulk_sound_speed", "a supersonic impact is not this benchmark"));
    }
    c.positive("rings.end_time_s", r.end_time_s)?;
    let m = &file.material;
    c.positive("material.density_kg_m3", m.density_kg_m3)?;
    c.positive("material.youngs_modulus_mpa", m.youngs_modulus_mpa)?;
    let nu = m.poisson_ratio;
    check_poisson(&c, nu)?;
    crate::sph_settings::check(&c, &file.sph)?;
    let dx = file.resolution.spacing_mm;
    c.positive("resolution.spacing_mm", dx)?;
    let wall = r.outer_radius_mm - r.inner_radius_mm;
    if dx > wall / 4.0 {
        return Err(c.fail(
            "resolution.spacing_mm",
            format!(
                "{dx} mm is larger than a quarter of the ring wall ({wall} mm): fewer than 4 particles across"
            ),
        ));
    }
    let mut frame_times = Vec::new();
    for (i, &f) in r.frames.iter().enumerate() {
        if !(f > 0.0 && f <= 1.0) {
            return Err(
                c.fail(&format!("rings.frames[{i}]"), format!("fractions must be in (0, 1], got {f}"))
            );
        }
        frame_times.push(f * r.end_time_s);
    }
    frame_times.push(r.end_time_s);
    frame_times.sort_by(f64::total_cmp);
    frame_times.dedup();
    let material = Material {
        density: m.density_kg_m3 * 1e-12,
        youngs_modulus: m.youngs_modulus_mpa,
        poisson_ratio: nu,
        yield_stress: ELASTIC_YIELD_MPA,
        hardening_modulus: 0.0,
    };
    let speed = r.speed_over_bulk_sound_speed * (material.bulk_modulus() / material.density).sqrt();
    Ok(RingsCase { origin: origin.to_string(), material, speed, frame_times, file })
}
