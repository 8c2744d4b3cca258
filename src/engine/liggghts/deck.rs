//! LIGGGHTS input decks (our own, adapted from the note's `in.pp_normal`,
//! `in.pw_normal` and `in.collision`; no LIGGGHTS code is copied).
//!
//! * Particle–particle path: atom 1 (body i) sits at the origin without an
//!   integrator; atom 2 (body j) is driven by one `fix move linear` per segment
//!   (L §2.1). δ = Ri + Rj − (x2 − x1), Fn = fx[2] (> 0 repulsive).
//! * Particle–wall path: the sphere sits at the origin; a planar STL mesh at
//!   x = Ri − δ0 is driven by `fix move/mesh … linear` (L §2.4). The wall position
//!   is tracked analytically per segment; Fn = −fx[1].
//! * Impact: both atoms (or the sphere alone) integrated with `fix nve/sphere`
//!   (L §1.6 `in.collision`).
//!
//! Run with `-screen /dev/null`: `-screen none` segfaults once an STL is read (L §2.4).

use std::fmt::Write;

use crate::case::{Case, Driver};
use crate::contact::Body;
use crate::engine::{Deck, EngineKind, EngineModel, HARNESS_VERSION, Mapping, num, segments};

/// Name of the deck's output file.
pub const OUTPUT: &str = "force_overlap.txt";

/// Youngs modulus range LIGGGHTS accepts without `soft_particles`/`hard_particles` (L §1.8).
const E_SOFT: f64 = 5e6;
const E_HARD: f64 = 1e9;

fn header(case: &Case, m: &Mapping) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# dem-xcheck {HARNESS_VERSION}: LIGGGHTS-PUBLIC 3.8.0 deck for case `{}`",
        case.name
    );
    let _ = writeln!(s, "# case sha256 {}", case.sha256);
    let _ = writeln!(s, "# model {} {}", m.model.keyword(), m.switches.join(" "));
    let _ = writeln!(
        s,
        "# Output {OUTPUT}: '#' comment lines, then whitespace-separated columns"
    );
    let _ = writeln!(
        s,
        "#   step time_s overlap_m force_n [relative_velocity_m_s]   (force_n > 0 repulsive, SI)"
    );
    let _ = writeln!(
        s,
        "# Run: liggghts -in in.xcheck -log log.liggghts -screen /dev/null"
    );
    s
}

/// Title line of the output file (the `fix print` title).
fn title(case: &Case, impact: bool) -> String {
    format!(
        "# dem-xcheck {HARNESS_VERSION} case {} sha256 {} | step time_s overlap_m force_n{}",
        case.name,
        case.sha256,
        if impact { " relative_velocity_m_s" } else { "" }
    )
}

/// Two-triangle square plane x = 0, half-size `h`, normal −x (as `plane_x.stl`).
pub fn plane_stl(h: f64) -> String {
    let (a, b) = (num(-h), num(h));
    format!(
        "solid plane_x\n facet normal -1 0 0\n  outer loop\n   vertex 0 {a} {a}\n   vertex 0 {b} {b}\n   vertex 0 {b} {a}\n  endloop\n endfacet\n \
         facet normal -1 0 0\n  outer loop\n   vertex 0 {a} {a}\n   vertex 0 {a} {b}\n   vertex 0 {b} {b}\n  endloop\n endfacet\nendsolid plane_x\n"
    )
}

/// Builds the deck.
pub fn build(case: &Case, m: &Mapping) -> Deck {
    let wall = matches!(case.body_j, Body::Wall { .. });
    let ri = case.body_i.radius_m().unwrap_or(0.0);
    let rj = case.body_j.radius_m().unwrap_or(0.0);
    let (mi, mj) = (case.body_i.material(), case.body_j.material());
    let mut s = header(case, m);
    let reach = match &case.driver {
        Driver::Path(p) => p.waypoints_m.iter().fold(0.0f64, |a, w| a.max(-w)),
        Driver::Impact(i) => i.initial_gap_m,
    };
    let half = 3.0 * (ri + rj.max(ri)) + reach;
    let _ = writeln!(
        s,
        "atom_style   granular\natom_modify  map array\nboundary     f f f\nnewton       off\ncommunicate  single vel yes\nunits        si"
    );
    let es = [mi.youngs_modulus_pa, mj.youngs_modulus_pa];
    if es.iter().any(|&e| e < E_SOFT) {
        let _ = writeln!(s, "soft_particles yes   # some E < 5e6 Pa (L §1.8)");
    }
    if es.iter().any(|&e| e > E_HARD) {
        let _ = writeln!(s, "hard_particles yes   # some E > 1e9 Pa (L §1.8)");
    }
    let _ = writeln!(
        s,
        "region box block {} {} {} {} {} {} units box",
        num(-half),
        num(half),
        num(-half),
        num(half),
        num(-half),
        num(half)
    );
    let _ = writeln!(s, "create_box 2 box");
    let _ = writeln!(s, "neighbor {} bin\nneigh_modify delay 0", num(0.25 * ri));
    // Per-type properties: type 1 = body i, type 2 = body j (sphere or wall).
    let _ = writeln!(
        s,
        "fix p1 all property/global youngsModulus peratomtype {} {}",
        num(mi.youngs_modulus_pa),
        num(mj.youngs_modulus_pa)
    );
    let _ = writeln!(
        s,
        "fix p2 all property/global poissonsRatio peratomtype {} {}",
        num(mi.poisson_ratio),
        num(mj.poisson_ratio)
    );
    for (k, par) in m.params.iter().enumerate() {
        let scalar = matches!(par.name, "overlapExponent" | "adhesionExponent");
        let v = num(par.value);
        if scalar {
            let _ = writeln!(
                s,
                "fix q{k} all property/global {} scalar {v}   # {}",
                par.name, par.source
            );
        } else {
            let _ = writeln!(
                s,
                "fix q{k} all property/global {} peratomtypepair 2 {v} {v} {v} {v}   # {}",
                par.name, par.source
            );
        }
    }
    let model = m.model.keyword();
    let switches = m.switches.join(" ");
    let _ = writeln!(
        s,
        "pair_style gran model {model} tangential history {switches}\npair_coeff * *"
    );
    let dt = match &case.driver {
        Driver::Path(p) => p.time_step_s,
        Driver::Impact(i) => i.time_step_s,
    };
    let _ = writeln!(s, "timestep {}", num(dt));
    let mut files = vec![];
    let impact = matches!(case.driver, Driver::Impact(_));
    let nout = match &case.driver {
        Driver::Path(p) => p.output_every,
        Driver::Impact(i) => i.output_every,
    };
    let ttl = title(case, impact);
    let _ = writeln!(s, "variable stp equal step\nvariable t equal step*dt");
    let expected_points = match (&case.driver, wall) {
        (Driver::Path(p), false) => {
            let _ = writeln!(
                s,
                "create_atoms 1 single 0 0 0 units box\ncreate_atoms 2 single {} 0 0 units box",
                num(ri + rj - p.waypoints_m[0])
            );
            let _ = writeln!(
                s,
                "set atom 1 diameter {} density {}\nset atom 2 diameter {} density {}",
                num(2.0 * ri),
                num(mi.density_kg_m3),
                num(2.0 * rj),
                num(mj.density_kg_m3)
            );
            let _ = writeln!(s, "group mover id 2");
            let _ = writeln!(
                s,
                "variable delta equal {}-(x[2]-x[1])\nvariable fn equal fx[2]",
                num(ri + rj)
            );
            let _ = writeln!(s, "thermo 100000");
            let _ = writeln!(
                s,
                "fix out all print {nout} \"${{stp}} ${{t}} ${{delta}} ${{fn}}\" file {OUTPUT} screen no title \"{ttl}\""
            );
            let segs = segments(p);
            for (k, g) in segs.iter().enumerate() {
                // Atom 2 moves towards −x to increase the overlap.
                let v = -g.sign * p.speed_m_s;
                let _ = writeln!(
                    s,
                    "# segment {k}: {} steps from δ = {}",
                    g.steps,
                    num(g.start_m)
                );
                let _ = writeln!(
                    s,
                    "fix mv mover move linear {} 0 0\nrun {}\nunfix mv",
                    num(v),
                    g.steps
                );
            }
            (segs.iter().map(|g| g.steps).sum::<u64>() / nout) as usize
        }
        (Driver::Path(p), true) => {
            files.push(("plane_x.stl".to_string(), plane_stl(2.0 * ri)));
            let xw0 = ri - p.waypoints_m[0];
            let _ = writeln!(
                s,
                "fix wall all mesh/surface file plane_x.stl type 2 move {} 0 0",
                num(xw0)
            );
            let _ = writeln!(
                s,
                "fix wgran all wall/gran model {model} tangential history mesh n_meshes 1 meshes wall {switches}   # switches LAST (L §1.8)"
            );
            let _ = writeln!(
                s,
                "create_atoms 1 single 0 0 0 units box\nset atom 1 diameter {} density {}",
                num(2.0 * ri),
                num(mi.density_kg_m3)
            );
            let _ = writeln!(s, "variable fn equal -fx[1]\nthermo 100000");
            let segs = segments(p);
            let mut xw = xw0;
            for (k, g) in segs.iter().enumerate() {
                // The wall moves towards −x to increase the overlap; x_wall tracked analytically.
                let v = -g.sign * p.speed_m_s;
                let _ = writeln!(
                    s,
                    "# segment {k}: {} steps from δ = {}",
                    g.steps,
                    num(g.start_m)
                );
                let _ = writeln!(
                    s,
                    "variable xwall equal {}+({})*(step-{})*dt",
                    num(xw),
                    num(v),
                    g.first_step
                );
                let _ = writeln!(s, "variable delta equal {}-v_xwall", num(ri));
                if k == 0 {
                    let _ = writeln!(
                        s,
                        "fix out all print {nout} \"${{stp}} ${{t}} ${{delta}} ${{fn}}\" file {OUTPUT} screen no title \"{ttl}\""
                    );
                }
                let _ = writeln!(
                    s,
                    "fix mv all move/mesh mesh wall linear {} 0 0\nrun {}\nunfix mv",
                    num(v),
                    g.steps
                );
                xw += v * (g.steps as f64 * p.time_step_s);
            }
            (segs.iter().map(|g| g.steps).sum::<u64>() / nout) as usize
        }
        (Driver::Impact(i), _) => {
            let n = crate::engine::impact_steps(case);
            if wall {
                files.push(("plane_x.stl".to_string(), plane_stl(2.0 * ri)));
                let _ = writeln!(
                    s,
                    "fix wall all mesh/surface file plane_x.stl type 2 move {} 0 0",
                    num(ri + i.initial_gap_m)
                );
                let _ = writeln!(
                    s,
                    "fix wgran all wall/gran model {model} tangential history mesh n_meshes 1 meshes wall {switches}   # switches LAST (L §1.8)"
                );
                let _ = writeln!(
                    s,
                    "create_atoms 1 single 0 0 0 units box\nset atom 1 diameter {} density {}",
                    num(2.0 * ri),
                    num(mi.density_kg_m3)
                );
                let _ = writeln!(
                    s,
                    "velocity all set 0 0 0 units box\nset atom 1 vx {}",
                    num(i.normal_speed_m_s)
                );
                let _ = writeln!(
                    s,
                    "variable delta equal {}-({}-x[1])\nvariable fn equal -fx[1]\nvariable vrel equal vx[1]",
                    num(ri),
                    num(ri + i.initial_gap_m)
                );
            } else {
                let _ = writeln!(
                    s,
                    "create_atoms 1 single 0 0 0 units box\ncreate_atoms 2 single {} 0 0 units box",
                    num(ri + rj + i.initial_gap_m)
                );
                let _ = writeln!(
                    s,
                    "set atom 1 diameter {} density {}\nset atom 2 diameter {} density {}",
                    num(2.0 * ri),
                    num(mi.density_kg_m3),
                    num(2.0 * rj),
                    num(mj.density_kg_m3)
                );
                let _ = writeln!(
                    s,
                    "velocity all set 0 0 0 units box\nset atom 1 vx {}",
                    num(i.normal_speed_m_s)
                );
                let _ = writeln!(
                    s,
                    "variable delta equal {}-(x[2]-x[1])\nvariable fn equal fx[2]\nvariable vrel equal vx[1]-vx[2]",
                    num(ri + rj)
                );
            }
            let _ = writeln!(s, "fix integr all nve/sphere\nthermo 100000");
            let _ = writeln!(
                s,
                "fix out all print {nout} \"${{stp}} ${{t}} ${{delta}} ${{fn}} ${{vrel}}\" file {OUTPUT} screen no title \"{ttl}\""
            );
            let _ = writeln!(s, "run {n}");
            (n / nout) as usize
        }
    };
    debug_assert!(matches!(
        m.model,
        EngineModel::Edinburgh
            | EngineModel::EdinburghStiffness
            | EngineModel::LiggghtsHertz
            | EngineModel::LiggghtsLuding
    ));
    files.insert(0, ("in.xcheck".to_string(), s));
    Deck {
        engine: EngineKind::Liggghts,
        case: case.name.clone(),
        case_sha256: case.sha256.clone(),
        files,
        output: OUTPUT.to_string(),
        args: [
            "-in",
            "in.xcheck",
            "-log",
            "log.liggghts",
            "-screen",
            "/dev/null",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        expected_points,
        // Two-particle decks run ≈ 1e5 steps/s (L §2.2: 48 000 steps in 0.4–0.6 s), ×4 margin.
        timeout_s: 60 + expected_points as u64 * nout / 25_000,
    }
}
