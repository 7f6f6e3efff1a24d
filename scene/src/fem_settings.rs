//! The FEM numerics of a case file (`[fem]`) and their checks.
//!
//! A file of its own so the SPH's solver revision does not hash it: a FEM-only setting
//! never re-keys a cached SPH run (`src/revision.rs`).

use crate::error::CaseError;
use crate::validate::Check;
use serde::{Deserialize, Serialize};

/// The element formulation.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Element {
    /// 4-node quadrilateral with F-bar (de Souza Neto et al. 1996): free of volumetric locking.
    #[default]
    Q4Fbar,
    /// Plain 4-node quadrilateral, full integration: locks in isochoric flow (for studies).
    Q4,
}

/// FEM numerics; every default states its unit and reason.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FemSettings {
    /// Element size in mm; set from the chosen resolution.
    #[serde(skip)]
    pub element_mm: f64,
    /// Element formulation.
    pub element: Element,
    /// Initial and largest piston increment as a fraction of the element size (0.25: a
    /// node crosses at most a quarter element per increment around the corner).
    pub increment_ratio: f64,
    /// Smallest largest increment, mm (0: none): below the element size where
    /// `increment_ratio` reaches it, refining the mesh refines space only.
    pub increment_floor_mm: f64,
    /// Newton convergence: relative residual norm (1e-8).
    pub newton_tolerance: f64,
    /// Newton iterations per increment before a cut-back (12).
    pub max_newton_iterations: usize,
    /// Cut-backs (halvings) of one increment before the run fails (8).
    pub max_cutbacks: usize,
    /// Contact penalty as a multiple of E / element size (N/mm³ per mm; 10: penetration
    /// about 1 % of the element at yield pressure).
    pub penalty: f64,
    /// Penetration beyond which the run fails, as a fraction of the element size (0.25).
    pub max_penetration_ratio: f64,
}

impl Default for FemSettings {
    fn default() -> Self {
        FemSettings {
            element_mm: 0.0,
            element: Element::Q4Fbar,
            increment_ratio: 0.25,
            increment_floor_mm: 0.0,
            newton_tolerance: 1e-8,
            max_newton_iterations: 12,
            max_cutbacks: 8,
            penalty: 10.0,
            max_penetration_ratio: 0.25,
        }
    }
}

/// The FEM numerics: ranges the solver accepts.
pub(crate) fn check(c: &Check, fe: &FemSettings) -> Result<(), CaseError> {
    c.positive("fem.increment_ratio", fe.increment_ratio)?;
    if !(fe.increment_floor_mm >= 0.0 && fe.increment_floor_mm.is_finite()) {
        return Err(
            c.fail("fem.increment_floor_mm", "an increment floor must be zero (none) or positive, in mm")
        );
    }
    c.positive("fem.newton_tolerance", fe.newton_tolerance)?;
    if fe.newton_tolerance >= 1.0 {
        return Err(c.fail("fem.newton_tolerance", "a relative tolerance must be below 1"));
    }
    if fe.max_newton_iterations < 2 {
        return Err(c.fail("fem.max_newton_iterations", "at least 2 iterations are needed"));
    }
    c.positive("fem.penalty", fe.penalty)?;
    c.positive("fem.max_penetration_ratio", fe.max_penetration_ratio)?;

    Ok(())
}
