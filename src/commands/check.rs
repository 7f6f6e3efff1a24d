//! `ecap-bench check`: a case's derived geometry, discretisation and resource estimates, and
//! a refusal (exit 2) when one of its named resolutions would not fit in memory.

use anyhow::{Context, Result};
use ecap_scene::{AnyCase, Case, Method, ResolutionName, RingsCase};

/// Validates `case` (file or bundled name) and prints what it derives.
pub fn check(case: &str) -> Result<()> {
    match ecap_scene::resolve_any(case)? {
        AnyCase::Ecap(c) => {
            print_check(&c);
            for name in [ResolutionName::Coarse, ResolutionName::Paper] {
                let r = c.resolution(name);
                for (method, h) in [(Method::Sph, r.sph_spacing_mm), (Method::Fem, r.fem_element_mm)] {
                    crate::estimate::check_memory(&c, method, h).with_context(|| {
                        format!(
                            "{}: resolution.{}",
                            c.origin,
                            crate::studies::reproduce::resolution_word(name)
                        )
                    })?;
                }
            }
        }
        AnyCase::Rings(r) => print_check_rings(&r),
    }
    Ok(())
}

/// What `check` prints for the rings case.
fn print_check_rings(case: &RingsCase) {
    let f = &case.file;
    let r = &f.rings;
    let s = case.sph_settings();
    let setup = ecap_sph::rings::setup(case, &s);
    println!("case {} ({})", f.name, case.origin);
    println!("  {}", f.description);
    println!(
        "rings: radii {} / {} mm, gap {} mm, each at {:.1} m/s ({} of the bulk sound speed), until {:.0} µs",
        r.inner_radius_mm,
        r.outer_radius_mm,
        r.gap_mm,
        case.speed / 1000.0,
        r.speed_over_bulk_sound_speed,
        1e6 * r.end_time_s
    );
    println!(
        "material: rho {} kg/m³, E {} MPa, nu {} (elastic); P-wave speed {:.0} m/s",
        f.material.density_kg_m3,
        f.material.youngs_modulus_mpa,
        f.material.poisson_ratio,
        case.material.wave_speed() / 1000.0
    );
    println!(
        "SPH: spacing {} mm, {} particles, h/dx {}, {:?}",
        s.spacing_mm,
        setup.body.len(),
        s.smoothing_ratio,
        s.kernel
    );
    println!("run it with: ecap-bench stability {}", f.name);
}

/// `12 s`, `7.5 min`, `2.3 h`.
fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// The case's Coulomb coefficients, or "frictionless" when both are zero.
pub fn friction_line(c: &ecap_scene::case::ContactSpec) -> String {
    if c.is_frictionless() {
        "frictionless: Coulomb mu = 0 at the die walls and the piston face".to_string()
    } else {
        format!("Coulomb friction: die walls mu = {}, piston face mu = {}", c.die_friction, c.piston_friction)
    }
}

/// What `check` prints for an ECAP case.
fn print_check(case: &Case) {
    let s = &case.scene;
    let g = s.die.geometry();
    let f = &case.file;
    println!("case {} ({})", f.name, case.origin);
    println!("  {}", f.description);
    println!("die");
    println!(
        "  W = {} mm, phi = {}°, psi = {}°, inner fillet {} mm",
        s.die.width, f.die.channel_angle_deg, f.die.outer_angle_deg, s.die.r_inner
    );
    println!("  outer arc radius R = W / sin((phi+psi)/2) = {:.3} mm", g.arc_radius_mm);
    println!(
        "  arc ends ({:.3}, {:.3}) and ({:.3}, {:.3}) mm; sharp outer corner ({:.3}, {:.3}) mm",
        g.arc_end_entry_mm[0],
        g.arc_end_entry_mm[1],
        g.arc_end_exit_mm[0],
        g.arc_end_exit_mm[1],
        g.sharp_outer_corner_mm[0],
        g.sharp_outer_corner_mm[1]
    );
    println!("billet");
    println!(
        "  {} x {} mm, lower face at y0 = {:.3} mm ({}), piston starts at y = {:.3} mm",
        s.billet_width,
        s.billet_length,
        s.billet_origin[1],
        if f.billet.y0_mm.is_some() { "given" } else { "resting on the die" },
        s.piston_start()
    );
    let m = &s.material;
    println!("material");
    println!(
        "  rho = {} kg/m³, E = {} MPa, nu = {}, sigma_y0 = {} MPa, H = {} MPa",
        f.material.density_kg_m3, m.youngs_modulus, m.poisson_ratio, m.yield_stress, m.hardening_modulus
    );
    println!(
        "  G = {:.0} MPa, K = {:.0} MPa, P-wave speed {:.0} m/s",
        m.shear_modulus(),
        m.bulk_modulus(),
        m.wave_speed() / 1000.0
    );
    println!("process");
    println!(
        "  stroke {} mm at {} m/s (ramp {} mm), frames at {:?} of the stroke",
        s.stroke,
        s.piston_speed / 1000.0,
        s.ramp,
        s.frames
    );
    println!("contact");
    println!("  {}", friction_line(&f.contact));
    println!("analytical (phi, psi of the die)");
    let (phi, psi) = (s.die.phi, s.die.psi);
    println!(
        "  Iwahashi strain {:.4}, Alkorta-Gil Sevillano (Goforth) strain {:.4}",
        ecap_scene::iwahashi1996::iwahashi_strain(phi, psi),
        ecap_scene::iwahashi1996::alkorta_strain(phi, psi),
    );
    let b = ecap_scene::iwahashi1996::pressure_bound(
        phi,
        psi,
        s.die.r_inner,
        m.yield_stress,
        m.hardening_modulus,
    );
    println!(
        "  pressing pressure {}: {:.1} MPa ({:.0} N/mm), {}{}",
        b.name,
        b.pressure,
        b.pressure * s.die.width,
        if b.exact { "exact (slip-line solution)" } else { "upper bound" },
        if m.hardening_modulus > 0.0 {
            " of the perfectly plastic billet (H > 0 raises the force)"
        } else {
            ""
        }
    );
    if !f.contact.is_frictionless() {
        println!("  (the bound is frictionless: friction at the walls raises the force)");
    }
    for (label, r) in [("coarse", &f.resolution.coarse), ("paper", &f.resolution.paper)] {
        let nx = (s.billet_width / r.sph_spacing_mm).round() as usize;
        let ny = (s.billet_length / r.sph_spacing_mm).round() as usize;
        let h = f.sph.smoothing_ratio * r.sph_spacing_mm;
        let dt = f.sph.cfl * h / (m.wave_speed() + s.piston_speed);
        let steps = s.piston_motion().time_at(s.stroke) / dt;
        let ex = (s.billet_width / r.fem_element_mm).round() as usize;
        let ey = (s.billet_length / r.fem_element_mm).round() as usize;
        println!("resolution {label}");
        println!(
            "  SPH dx = {} mm: {} x {} = {} particles, h = {:.3} mm, dt ≈ {:.3e} s, ≈ {:.0} steps for the stroke",
            r.sph_spacing_mm,
            nx,
            ny,
            nx * ny,
            h,
            dt,
            steps
        );
        println!(
            "  FEM h = {} mm: {} x {} = {} elements, {} nodes, {} dofs",
            r.fem_element_mm,
            ex,
            ey,
            ex * ey,
            (ex + 1) * (ey + 1),
            2 * (ex + 1) * (ey + 1)
        );
        for (method, h) in [(Method::Sph, r.sph_spacing_mm), (Method::Fem, r.fem_element_mm)] {
            let e = crate::estimate::estimate(case, method, h, 2);
            println!(
                "  {method} estimate on 2 threads: ≈ {} wall, ≈ {:.0} MB peak memory",
                duration(e.wall_s),
                e.memory_bytes / 1e6
            );
        }
    }
    if let Some(b) = &f.regions.abcd {
        println!("regions");
        println!("  ABCD band: {} to {} mm above the initial lower face", b.from_mm, b.to_mm);
    }
    println!(
        "metrics: tip depth {} W = {:.3} mm; gate |tip_SPH - tip_FEM|/tip_FEM <= {}{}",
        case.tip_depth_w(),
        case.tip_depth_mm(),
        f.gate.tip_height_rel_tolerance,
        f.gate.front_distance_w.map_or(String::new(), |t| format!(", mean front distance / W <= {t}"))
    );
    for r in &f.references {
        println!(
            "  reference {} ({}) = {} ± {:.0} %: {}",
            r.metric,
            r.method,
            r.value,
            100.0 * r.tolerance,
            r.source
        );
    }
}
