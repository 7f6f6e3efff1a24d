//! The reproduction's numbers: each row a quantity the paper gives, ours beside it.

use super::{CaseRuns, Ctx, paper};
use ecap_compare::metrics::contact_tolerance_mm;
use ecap_scene::iwahashi1996::{
    alkorta_strain, iwahashi_shear, iwahashi_strain, shear_angle, slip_line_pressure,
};
use ecap_scene::{Method, ResolutionName};

pub(super) fn f(v: Option<f64>, d: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.d$}"),
        _ => "–".to_string(),
    }
}

pub(super) fn pct(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{:+.0} %", 100.0 * x),
        _ => "–".to_string(),
    }
}

pub(super) fn rel(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b != 0.0 && a.is_finite() => Some((a - b) / b.abs()),
        _ => None,
    }
}

/// One line of the "paper against ours" table.
pub struct Row {
    /// Paper section / figure.
    pub figure: &'static str,
    /// What is compared.
    pub quantity: String,
    /// Unit.
    pub unit: &'static str,
    /// Ours, SPH.
    pub sph: Option<f64>,
    /// Ours, FEM.
    pub fem: Option<f64>,
    /// The paper's value for our SPH and for our FEM (the same number when the paper gives one).
    pub paper: (Option<f64>, Option<f64>),
    /// How the paper's value reads in the table (with its method).
    pub paper_text: String,
    /// Digits.
    pub digits: usize,
    /// Why ours differ.
    pub why: String,
    /// The cases the row's values come from (0 psi = 45°, 1 psi = 0, 2 psi = 0 with hardening).
    pub cases: Vec<usize>,
}

impl Row {
    pub(super) fn diff_text(&self) -> String {
        let one = |ours: Option<f64>, p: Option<f64>| match (ours, p) {
            (Some(o), Some(p)) if o.is_finite() && self.unit == "%" => format!("{:+.0} points", o - p),
            (Some(o), Some(p)) if o.is_finite() && p == 0.0 => format!("{:+.*}", self.digits, o - p),
            (Some(o), Some(p)) if o.is_finite() => {
                format!("{:+.*} ({})", self.digits, o - p, pct(rel(Some(o), Some(p))))
            }
            _ => "–".to_string(),
        };
        if self.paper.0.is_none() && self.paper.1.is_none() {
            return "–".to_string();
        }
        format!("SPH {} / FEM {}", one(self.sph, self.paper.0), one(self.fem, self.paper.1))
    }
}

pub(super) fn tip(c: &CaseRuns, m: Method) -> Option<f64> {
    c.metrics(m).tip.as_ref().map(|t| t.height_mm)
}
pub(super) fn abcd(c: &CaseRuns, m: Method) -> Option<f64> {
    c.metrics(m).abcd.as_ref().map(|a| a.mean)
}
pub(super) fn psi_eff(c: &CaseRuns, m: Method) -> Option<f64> {
    c.metrics(m).psi_eff_deg
}
pub(super) fn shear(c: &CaseRuns, m: Method) -> Option<f64> {
    c.metrics(m).shear.as_ref().map(|s| s.angle_deg)
}
pub(super) fn force(c: &CaseRuns, m: Method) -> Option<f64> {
    c.metrics(m).mean_force_n_per_mm
}
pub(super) fn per<T>(g: impl Fn(Method) -> T) -> (T, T) {
    (g(Method::Sph), g(Method::Fem))
}

fn both_within(v: (Option<f64>, Option<f64>), p: (Option<f64>, Option<f64>), tol: f64) -> bool {
    let ok = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() <= tol * b.abs(),
        (_, None) => true,
        _ => false,
    };
    ok(v.0, p.0) && ok(v.1, p.1)
}

/// The rows of the comparison table, with templated reasons.
pub fn rows(ctx: &Ctx) -> Vec<Row> {
    let mut rows = Vec::new();
    let res = ctx.res_text();
    let coarse = ctx.resolution == ResolutionName::Coarse;
    let w = ctx.psi45.case.scene.die.width;
    let tol_tip = ctx.psi45.case.tip_depth_mm();
    let deg = |x: f64| x.to_degrees();
    let phi = ctx.psi0.case.scene.die.phi;

    // Fig. 3: tip heights.
    let t = per(|m| tip(ctx.psi45, m));
    let paper_tip = (Some(paper::TIP_SPH_MM), Some(paper::TIP_FEM_MM));
    let close = both_within(t, paper_tip, 0.15);
    rows.push(Row {
        figure: "Fig. 3",
        cases: vec![0],
        quantity: "tip height at the end of the stroke, psi = 45°".into(),
        unit: "mm",
        sph: t.0,
        fem: t.1,
        paper: paper_tip,
        paper_text: format!("{} (SPH) / {} (FEM)", paper::TIP_SPH_MM, paper::TIP_FEM_MM),
        digits: 2,
        why: format!(
            "{} The tip height is SPEC §5.1's (the paper defines none): on the billet's outline taken on the \
             material's surface, the cross-channel extent of the part within {tol_tip:.3} mm (0.1 W) of the foremost \
             point, after a 40 mm stroke counted from the billet resting on the die. In both methods the front \
             is the billet's lower-inner corner, still nearly a right angle, turned to about 45° to the exit axis, \
             so at any small depth d the tip height is about 2d (2.5 mm at 0.1 W) whatever the method: see the \
             front profile and the plain-Q4 run in section 1 for what separates the fronts{}.",
            if close { "Both within 15 % of the paper's." } else { "Not both within 15 % of the paper's." },
            if coarse { "; the coarse runs resolve the front end least" } else { "" }
        ),
    });
    let rd = rel(t.0, t.1);
    rows.push(Row {
        figure: "Fig. 3",
        cases: vec![0],
        quantity: "tip height (SPH − FEM) / FEM, psi = 45°".into(),
        unit: "%",
        sph: rd.map(|x| 100.0 * x),
        fem: None,
        paper: (Some(100.0 * paper::TIP_REL_DIFF), None),
        paper_text: format!("+{:.0} %", 100.0 * paper::TIP_REL_DIFF),
        digits: 0,
        why: format!(
            "Both of our methods share the die, the contact is frictionless in both, and the tip is measured by \
             the same code on the material's surface (SPH: the outer particles' outline moved out by dx/2; FEM: \
             the boundary nodes): {} at {res}. At 0.1 W the tip height is set by the front corner's angle, which \
             both methods turn alike; the front-shape distance (section 1) is what tells the fronts apart.",
            match rd {
                Some(x) if x.abs() <= paper::TIP_REL_DIFF => "the two methods agree as closely as the paper's did (or closer)",
                Some(_) => "the methods disagree more than the paper's",
                None => "one method has no tip (see its run status)",
            }
        ),
    });
    let fl = ctx.psi45.cmp.field.as_ref().map(|d| d.l2_rel);
    rows.push(Row {
        figure: "Fig. 2",
        cases: vec![0],
        quantity: "PEEQ field difference ‖SPH − FEM‖₂ / ‖FEM‖₂, psi = 45°".into(),
        unit: "-",
        sph: fl,
        fem: None,
        paper: (None, None),
        paper_text: "qualitative: \"good agreement\"; SPH higher at the lower and upper edges".into(),
        digits: 3,
        why: format!(
            "Sampled on one grid inside both deformed billets (max |Δ| {}). The difference map below shows \
             where it sits: at the front end's contacts with the upper and lower walls, where SPH has local PEEQ \
             peaks; the paper too saw SPH higher at the lower and upper edges and put it down to the contact \
             treatment (here: SPH wall penalty acting over a spacing, FEM node-to-surface penalty).",
            f(ctx.psi45.cmp.field.as_ref().map(|d| d.max_abs), 2)
        ),
    });

    // Table 1.
    let a0 = per(|m| abcd(ctx.psi0, m));
    let a1 = per(|m| abcd(ctx.hard, m));
    let e0 = iwahashi_strain(phi, 0.0);
    rows.push(Row {
        figure: "Table 1",
        cases: vec![1],
        quantity: "ABCD mean PEEQ, psi = 0, H = 0".into(),
        unit: "-",
        sph: a0.0,
        fem: a0.1,
        paper: (Some(paper::ABCD_H0), Some(paper::ABCD_H0)),
        paper_text: format!("{} (SPH)", paper::ABCD_H0),
        digits: 3,
        why: format!(
            "Iwahashi gives {e0:.3} for a billet that follows the sharp corner; the paper's SPH is 20 % below it. \
             Ours is {} (SPH) / {} (FEM) from Iwahashi: {}. The band (material initially {}–{} mm above the lower face, full width) is \
             our reading of the paper's ABCD, which Fig. 1 shows without coordinates.",
            pct(rel(a0.0, Some(e0))),
            pct(rel(a0.1, Some(e0))),
            if a0.0.zip(a0.1).is_some_and(|(s, f)| s < 0.9 * e0 && f < 0.9 * e0) {
                "the corner is not filled sharply (the material rounds it, like a die with psi > 0), which lowers the strain below the sharp-corner formula in both methods"
            } else {
                "near the sharp-corner formula, i.e. the material follows the sharp corner more closely than in the paper's SPH"
            },
            ctx.psi0.case.file.regions.abcd.map_or(0.0, |b| b.from_mm),
            ctx.psi0.case.file.regions.abcd.map_or(0.0, |b| b.to_mm),
        ),
    });
    rows.push(Row {
        figure: "Table 1",
        cases: vec![2],
        quantity: "ABCD mean PEEQ, psi = 0, H = 1.86 GPa".into(),
        unit: "-",
        sph: a1.0,
        fem: a1.1,
        paper: (Some(paper::ABCD_H186), Some(paper::ABCD_H186)),
        paper_text: format!("{} (SPH)", paper::ABCD_H186),
        digits: 3,
        why: format!(
            "Hardening makes the billet leave the outer corner (a corner gap), so it turns on a rounder path and \
             is strained less; {} Same band as for H = 0.",
            if both_within(a1, (Some(paper::ABCD_H186), Some(paper::ABCD_H186)), 0.1) {
                "ours is within 10 % of the paper's."
            } else {
                "the size of the gap, and so the strain, depends on how the billet's outer surface is resolved \
                 in the corner; the paper's SPH lies below ours at H = 0 too (row above), so part of this \
                 difference is the one that already separates the H = 0 values."
            }
        ),
    });
    let red = |a: (Option<f64>, Option<f64>), b: (Option<f64>, Option<f64>)| {
        (a.0.zip(b.0).map(|(x, y)| 100.0 * (1.0 - y / x)), a.1.zip(b.1).map(|(x, y)| 100.0 * (1.0 - y / x)))
    };
    let hr = red(a0, a1);
    let paper_hr = 100.0 * (1.0 - paper::ABCD_H186 / paper::ABCD_H0);
    rows.push(Row {
        figure: "Table 1",
        cases: vec![1, 2],
        quantity: "strain reduction by hardening, 1 − ε(H=1.86)/ε(H=0)".into(),
        unit: "%",
        sph: hr.0,
        fem: hr.1,
        paper: (Some(paper_hr), Some(paper_hr)),
        paper_text: format!("{paper_hr:.0} % (SPH, \"about 15 %\")"),
        digits: 0,
        why: "A ratio of the two rows above, so resolution errors common to both cases partly cancel.".into(),
    });
    let pe = per(|m| psi_eff(ctx.hard, m));
    rows.push(Row {
        figure: "Fig. 5",
        cases: vec![2],
        quantity: "effective outer angle psi_eff, H = 1.86 GPa".into(),
        unit: "°",
        sph: pe.0,
        fem: pe.1,
        paper: (Some(paper::PSI_EFF_DEG), Some(paper::PSI_EFF_DEG)),
        paper_text: format!("≈ {} (SPH)", paper::PSI_EFF_DEG),
        digits: 1,
        why: format!(
            "Ours is Kim's construction made exact (SPEC §5.4: the Iwahashi arc ending at the mean distance of the \
             two points where the billet leaves the entry wall and meets the exit floor; a boundary point counts as \
             touching within {:.2} mm (SPH) / {:.2} mm (FEM)); the paper reads its ≈ 56° off the picture. A \
             circle fitted to the free surface gives {} / {}° (SPH / FEM).",
            contact_tolerance_mm(&ctx.hard.sph),
            contact_tolerance_mm(&ctx.hard.fem),
            f(ctx.hard.cmp.sph.psi_circle_deg, 0),
            f(ctx.hard.cmp.fem.psi_circle_deg, 0)
        ),
    });
    let pe0 = per(|m| psi_eff(ctx.psi0, m));
    rows.push(Row {
        figure: "Fig. 6a",
        cases: vec![1],
        quantity: "effective outer angle psi_eff, H = 0".into(),
        unit: "°",
        sph: pe0.0,
        fem: pe0.1,
        paper: (Some(0.0), Some(0.0)),
        paper_text: "0 (\"completely fills the corner\")".into(),
        digits: 1,
        why: if pe0.0.zip(pe0.1).is_some_and(|(a, b)| a < 10.0 && b < 10.0) {
            "Both fill the corner (psi_eff < 10°), as in the paper.".to_string()
        } else {
            format!(
                "Our perfectly plastic billet leaves a gap in the corner (corner-gap area {} / {} mm² SPH / FEM): \
                 it rounds the corner instead of filling it; see the corner section.",
                f(ctx.psi0.cmp.sph.corner_gap_mm2, 1),
                f(ctx.psi0.cmp.fem.corner_gap_mm2, 1)
            )
        },
    });
    for (c, name, paper_val) in
        [(ctx.psi0, "H = 0", paper::ANALYTIC_H0), (ctx.hard, "H = 1.86 GPa", paper::IWAHASHI_H186)]
    {
        let iw = per(|m| psi_eff(c, m).map(|p| iwahashi_strain(phi, p.to_radians())));
        rows.push(Row {
            figure: "Table 1",
            cases: vec![if c.case.scene.material.hardening_modulus > 0.0 { 2 } else { 1 }],
            quantity: format!("Iwahashi strain at our psi_eff, {name}"),
            unit: "-",
            sph: iw.0,
            fem: iw.1,
            paper: (Some(paper_val), Some(paper_val)),
            paper_text: format!(
                "{paper_val} ({})",
                if c.case.scene.material.hardening_modulus > 0.0 { "at ≈ 56°" } else { "at psi = 0" }
            ),
            digits: 3,
            why: "The formula is exact; the difference is only that of our psi_eff from the paper's angle."
                .into(),
        });
    }
    let al = per(|m| psi_eff(ctx.hard, m).map(|p| alkorta_strain(phi, p.to_radians())));
    rows.push(Row {
        figure: "Table 1",
        cases: vec![2],
        quantity: "Alkorta–Gil Sevillano strain at our psi_eff, H = 1.86 GPa".into(),
        unit: "-",
        sph: al.0,
        fem: al.1,
        paper: (Some(paper::ALKORTA_H186), Some(paper::ALKORTA_H186)),
        paper_text: format!("{} (at ≈ 56°)", paper::ALKORTA_H186),
        digits: 3,
        why: "As above: the formula (2 cot((phi+psi)/2) + psi)/√3 at our measured angle.".into(),
    });

    // Figs. 6–8.
    let s0 = per(|m| shear(ctx.psi0, m));
    let sh0 = deg(shear_angle(iwahashi_shear(phi, 0.0)));
    rows.push(Row {
        figure: "Fig. 7a",
        cases: vec![1],
        quantity: "shear angle of initially horizontal lines, psi = 0".into(),
        unit: "°",
        sph: s0.0,
        fem: s0.1,
        paper: (Some(paper::SHEAR_PSI0_DEG), Some(paper::SHEAR_PSI0_DEG)),
        paper_text: format!("{} (Zhu et al., matched by their SPH)", paper::SHEAR_PSI0_DEG),
        digits: 1,
        why: format!(
            "Ours is the mean angle to the exit axis of straight-line fits to the rows of the band that have \
             wholly passed the corner's shear plane (SPEC §5.6); simple shear γ = 2 gives {sh0:.1}°. {}",
            if s0.0.zip(s0.1).is_some_and(|(a, b)| a > sh0 + 2.0 && b > sh0 + 2.0) {
                "A larger angle means less shear than γ = 2: the material rounds the sharp corner (consistent with \
                 the ABCD strain below Iwahashi's)."
            } else {
                "Close to simple shear of the sharp corner."
            }
        ),
    });
    let s45 = per(|m| shear(ctx.psi45, m));
    let sh45 = deg(shear_angle(iwahashi_shear(phi, ctx.psi45.case.scene.die.psi)));
    rows.push(Row {
        figure: "Fig. 7b",
        cases: vec![0, 1],
        quantity: "shear angle, psi = 45°".into(),
        unit: "°",
        sph: s45.0,
        fem: s45.1,
        paper: (None, None),
        paper_text: format!("larger than for psi = 0 (no number); Iwahashi γ gives {sh45:.1}"),
        digits: 1,
        why: format!(
            "{} psi = 0 in both methods, as the paper describes.",
            if s45.0.zip(s0.0).is_some_and(|(a, b)| a > b) && s45.1.zip(s0.1).is_some_and(|(a, b)| a > b) {
                "Larger than for"
            } else {
                "Not larger than for"
            }
        ),
    });
    let a45 = per(|m| abcd(ctx.psi45, m));
    rows.push(Row {
        figure: "Fig. 6",
        cases: vec![0, 1],
        quantity: "ABCD mean PEEQ, psi = 45°, H = 0".into(),
        unit: "-",
        sph: a45.0,
        fem: a45.1,
        paper: (None, None),
        paper_text: format!(
            "lower than for psi = 0 (no number); Iwahashi {:.3}",
            iwahashi_strain(phi, ctx.psi45.case.scene.die.psi)
        ),
        digits: 3,
        why: format!(
            "{} than at psi = 0 in both methods.",
            if a45.0.zip(a0.0).is_some_and(|(a, b)| a < b) && a45.1.zip(a0.1).is_some_and(|(a, b)| a < b) {
                "Lower"
            } else {
                "Not lower"
            }
        ),
    });
    let f0 = per(|m| force(ctx.psi0, m));
    let f45 = per(|m| force(ctx.psi45, m));
    let slip = slip_line_pressure(ctx.psi0.case.scene.material.yield_stress) * w;
    rows.push(Row {
        figure: "Fig. 8",
        cases: vec![1],
        quantity: "mean piston force over the 2nd half of the stroke, psi = 0".into(),
        unit: "N/mm",
        sph: f0.0,
        fem: f0.1,
        paper: (Some(slip), Some(slip)),
        paper_text: format!("curve only; slip-line 2k·W = {slip:.0}"),
        digits: 0,
        why: {
            let word = |v: Option<f64>| match rel(v, Some(slip)) {
                Some(r) if r.abs() <= 0.05 => format!("within 5 % of it ({})", pct(Some(r))),
                Some(r) if r < 0.0 => format!("below it ({})", pct(Some(r))),
                Some(r) => format!("above it ({})", pct(Some(r))),
                None => "not available".to_string(),
            };
            format!(
                "The paper's Fig. 8 has no numbers we can read; the slip-line field of a frictionless sharp die \
                 is the analytical steady value. SPH is {}, FEM {}; their ABCD strains are {} / {} from \
                 Iwahashi's, and the energy balance (section 4) ties the force to the strain.",
                word(f0.0),
                word(f0.1),
                pct(rel(a0.0, Some(e0))),
                pct(rel(a0.1, Some(e0)))
            )
        },
    });
    rows.push(Row {
        figure: "Fig. 8",
        cases: vec![0],
        quantity: "mean piston force over the 2nd half of the stroke, psi = 45°".into(),
        unit: "N/mm",
        sph: f45.0,
        fem: f45.1,
        paper: (None, None),
        paper_text: "curve only".into(),
        digits: 0,
        why: "See the energy balance below for the check against the strain.".into(),
    });
    let fr = red(f0, f45);
    rows.push(Row {
        figure: "Fig. 8",
        cases: vec![0, 1],
        quantity: "mean-force reduction 1 − F(45°)/F(0°)".into(),
        unit: "%",
        sph: fr.0,
        fem: fr.1,
        paper: (Some(100.0 * paper::FORCE_REDUCTION), Some(100.0 * paper::FORCE_REDUCTION)),
        paper_text: format!("{:.0} % (SPH)", 100.0 * paper::FORCE_REDUCTION),
        digits: 0,
        why: format!(
            "Our mean is over the second half of the stroke (the paper does not say over what it averaged). \
             Iwahashi's strains predict 1 − ε(45°)/ε(0°) = {:.0} % for perfectly plastic material; {}",
            100.0 * (1.0 - iwahashi_strain(phi, ctx.psi45.case.scene.die.psi) / e0),
            {
                let sr = red(a0, a45);
                format!(
                    "our ABCD strain falls by {} (SPH) / {} (FEM) from psi = 0 to 45°, so the force follows the \
                     strain (energy balance, section 4); at psi = 45° our strain is below Iwahashi's {:.3} \
                     (corner gap along the arc: SPH {} mm², FEM {} mm²).",
                    f(sr.0, 0) + " %",
                    f(sr.1, 0) + " %",
                    iwahashi_strain(phi, ctx.psi45.case.scene.die.psi),
                    f(ctx.psi45.cmp.sph.corner_gap_mm2, 1),
                    f(ctx.psi45.cmp.fem.corner_gap_mm2, 1)
                )
            }
        ),
    });
    rows
}
