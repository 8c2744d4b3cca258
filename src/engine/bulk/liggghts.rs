//! LIGGGHTS 3.8.0 deck of the sealed compression test. Keywords and properties from
//! `/work/shared/notes/liggghts-edinburgh.md` (§1.6–1.8 for `edinburgh`, §3 for the
//! lid-mesh compression deck `in.bulk_compress`): atom type 1 = particles, type 2 =
//! walls (steel), so every property is a 2×2 `peratomtypepair` matrix with the wall
//! law in the off-diagonal; floor = primitive `zplane`, cylinder = primitive
//! `zcylinder` (exact geometry), platen = planar STL mesh `lid.stl` driven by
//! `move/mesh linear`, its force read from `fix mesh/surface/stress` (`f_lid[3]`).

use glam::DVec3;

use super::CompressionGeometry;
use crate::contact::normal::{Adhesion, EepaVariant, Stiffness};
use crate::contact::{ContactLaw, DampingLaw, NormalLaw, RollingModel, TangentialModel};
use crate::engine::{Deck, EngineKind, num};
use crate::error::{Error, Result};
use crate::protocol::config::{BulkCommon, CompressionConfig, ReposeConfig};
use crate::protocol::export::{Packing, liggghts_data};
use crate::protocol::repose::Apparatus;

/// Steps per curve sample / force check of the platen.
pub const CHUNK_STEPS: u64 = 100;

/// A planar square mesh at z = 0 of half-width `h` (two facets, normal +z).
pub fn lid_stl(h: f64) -> String {
    let v = |x: f64, y: f64| format!("      vertex {} {} 0\n", num(x), num(y));
    let facet = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
        format!(
            "  facet normal 0 0 1\n    outer loop\n{}{}{}    endloop\n  endfacet\n",
            v(a.0, a.1),
            v(b.0, b.1),
            v(c.0, c.1)
        )
    };
    format!(
        "solid lid\n{}{}endsolid lid\n",
        facet((-h, -h), (h, -h), (h, h)),
        facet((-h, -h), (h, h), (-h, h))
    )
}

/// The engine keywords and `fix property/global` lines of a particle/wall law pair.
#[derive(Debug, Clone, PartialEq)]
pub struct LawLines {
    /// `model … tangential … [rolling_friction …]`.
    pub model: String,
    /// Switches at the end of the pair_style / wall line.
    pub switches: String,
    /// `fix … property/global …` lines.
    pub properties: Vec<String>,
    /// Differences from the native law that the engine cannot represent.
    pub differences: Vec<String>,
}

fn pair_matrix(name: &str, pp: f64, pw: f64) -> String {
    // Types 1 = particles, 2 = walls; the wall–wall entry is never used.
    format!(
        "property/global {name} peratomtypepair 2 {} {} {} {}",
        num(pp),
        num(pw),
        num(pw),
        num(pw)
    )
}

/// Maps the particle and wall laws of a configuration to LIGGGHTS.
pub fn law_lines(
    particle: &ContactLaw,
    wall: &ContactLaw,
    soil: &crate::contact::Material,
    steel: &crate::contact::Material,
) -> Result<LawLines> {
    let bad = |m: String| Error::Invalid(format!("LIGGGHTS bulk deck: {m}"));
    let mut differences = Vec::new();
    let mut props = vec![
        format!(
            "property/global youngsModulus peratomtype {} {}",
            num(soil.youngs_modulus_pa),
            num(steel.youngs_modulus_pa)
        ),
        format!(
            "property/global poissonsRatio peratomtype {} {}",
            num(soil.poisson_ratio),
            num(steel.poisson_ratio)
        ),
    ];
    let (model, damping_law) = match (particle.normal, wall.normal) {
        (NormalLaw::Eepa(p), NormalLaw::Eepa(w)) => {
            if p.n != w.n || p.x != w.x {
                return Err(bad(format!(
                    "overlapExponent/adhesionExponent are global scalars: the particle (n = {}, X = {}) and wall (n = {}, X = {}) laws must share them",
                    p.n, p.x, w.n, w.x
                )));
            }
            for (e, who) in [(p, "law.particle"), (w, "law.wall")] {
                if e.variant != EepaVariant::Liggghts {
                    differences.push(format!("{who}: Thakur variant run as LIGGGHTS `edinburgh` (cap, wall Δγ, reload radius differ)"));
                }
                if !matches!(e.k1, Stiffness::FromModulus) {
                    return Err(bad(format!(
                        "{who}.normal.k1 is given; `edinburgh` derives k1 from E* (use the modulus)"
                    )));
                }
                if !matches!(e.adhesion, Adhesion::SurfaceEnergy(_)) {
                    return Err(bad(format!(
                        "{who}: fixed k_adh needs `fixKc on`, which is wrong for n ≠ 1 (L §1.7 item 6)"
                    )));
                }
            }
            let g = |e: &crate::contact::normal::Eepa| match e.adhesion {
                Adhesion::SurfaceEnergy(g) => g,
                Adhesion::Fixed(_) => 0.0,
            };
            props.push(pair_matrix(
                "UnloadingStiffness",
                1.0 / (1.0 - p.lambda_p),
                1.0 / (1.0 - w.lambda_p),
            ));
            props.push(pair_matrix("coefficientAdhesionStiffness", 0.0, 0.0));
            props.push(pair_matrix("pullOffForce", p.f0_n, w.f0_n));
            props.push(pair_matrix("surfaceEnergy", g(&p), g(&w)));
            props.push(format!(
                "property/global overlapExponent scalar {}",
                num(p.n)
            ));
            props.push(format!(
                "property/global adhesionExponent scalar {}",
                num(p.x)
            ));
            ("edinburgh", DampingLaw::LinearK1)
        }
        (NormalLaw::Hertz(p), NormalLaw::Hertz(w)) => {
            if !matches!(p.k1, Stiffness::FromModulus) || !matches!(w.k1, Stiffness::FromModulus) {
                return Err(bad(
                    "`hertz` derives k1 from E*; the configuration gives k1".into(),
                ));
            }
            ("hertz", DampingLaw::HertzTsuji)
        }
        (a, b) => {
            return Err(bad(format!(
                "no bulk mapping for particle law {a:?} with wall law {b:?} (mapped: EEPA/EEPA → edinburgh, Hertz/Hertz → hertz)"
            )));
        }
    };
    let cor = |l: &ContactLaw, who: &str| -> Result<f64> {
        match l.damping.normal {
            DampingLaw::None => Ok(1.0),
            d if d == damping_law => Ok(l.damping.restitution),
            d => Err(bad(format!(
                "{who}.damping.normal = {d:?}: LIGGGHTS `{model}` damps with {damping_law:?} only"
            ))),
        }
    };
    props.push(pair_matrix(
        "coefficientRestitution",
        cor(particle, "law.particle")?,
        cor(wall, "law.wall")?,
    ));
    props.push(pair_matrix(
        "coefficientFriction",
        particle.tangential.friction,
        wall.tangential.friction,
    ));
    for (l, who) in [(particle, "law.particle"), (wall, "law.wall")] {
        match l.tangential.model {
            TangentialModel::Mindlin => {}
            TangentialModel::Linear => differences.push(format!(
                "{who}.tangential: K_tm = {} (linear) is not representable; LIGGGHTS `{model}` uses Mindlin k_t = 8G*√(R*δ) (L §1.6)",
                l.tangential.stiffness_factor
            )),
            TangentialModel::None => {
                return Err(bad(format!("{who}.tangential.model = none: use friction 0 with mindlin instead")));
            }
        }
        if l.tangential.friction_limit != crate::contact::FrictionLimit::TotalNormal {
            differences.push(format!(
                "{who}: Thakur friction limit; LIGGGHTS uses μ|F_n| (L §1.7 item 9)"
            ));
        }
    }
    let rolling = match (particle.rolling.model, wall.rolling.model) {
        (RollingModel::None, RollingModel::None) => "",
        (RollingModel::Cdt, RollingModel::Cdt)
        | (RollingModel::CdtKnDelta, RollingModel::CdtKnDelta) => " rolling_friction cdt",
        (RollingModel::Epsd2, RollingModel::Epsd2) => " rolling_friction epsd2",
        (a, b) => {
            return Err(bad(format!(
                "one rolling model for particles and walls (LIGGGHTS has one per run): {a:?} vs {b:?}"
            )));
        }
    };
    if model == "edinburgh" && particle.rolling.model == RollingModel::Cdt {
        // B14: LIGGGHTS `cdt` takes kn·δ as its load, and `edinburgh` sets kn = k1, so the
        // torque is μr R* k1 δ instead of μr R* F_el (native `cdt_kn_delta` matches it).
        differences.push(
            "rolling: LIGGGHTS `cdt` under `edinburgh` loads the torque with k1·δ, not the elastic force (B14); the native twin of this deck is `model = \"cdt_kn_delta\"`".into(),
        );
    }
    if !rolling.is_empty() {
        props.push(pair_matrix(
            "coefficientRollingFriction",
            particle.rolling.friction,
            wall.rolling.friction,
        ));
    }
    let limit = if particle.damping.limit_force {
        "limitForce on"
    } else {
        "limitForce off"
    };
    let tdamp = if particle.damping.tangential == DampingLaw::None {
        " tangential_damping off"
    } else {
        " tangential_damping on"
    };
    let switches = if model == "edinburgh" {
        format!("fixKc off {limit}{tdamp}")
    } else {
        format!("{limit}{tdamp}")
    };
    Ok(LawLines {
        model: format!("model {model} tangential history{rolling}"),
        switches,
        properties: props,
        differences,
    })
}

/// Largest stable `edinburgh` step as a fraction of the smallest Rayleigh time, measured
/// here on `ci/compression_eepa.toml` at scale 0.25 (e = 0.4, d = 3/5 mm): 6.0e-6 s
/// (3.8 % T_R) heats the bed until particles are lost, 3e-6 s (1.9 %) keeps an RMS jitter
/// of 0.1 m/s, 2e-6 s (1.3 %) settles to 0.03 m/s. The native solver is stable at its own
/// limit; the dashpot of L §1.6 (constant k1 used as if in N/m) is what needs the cut.
pub const EDINBURGH_RAYLEIGH_FRACTION: f64 = 0.01;

/// Time step of the deck: the native step, cut to `EDINBURGH_RAYLEIGH_FRACTION`·T_R
/// for a damped `edinburgh` law (the n = 1.5 damping quirk, L §1.6).
pub fn time_step(c: &BulkCommon, native_s: f64, law: &LawLines) -> f64 {
    let damped = law
        .properties
        .iter()
        .any(|l| l.contains("coefficientRestitution") && !l.ends_with("1e0 1e0 1e0 1e0"));
    if !law.model.contains("edinburgh") || !damped {
        return native_s;
    }
    let t_r = crate::bulk::timestep::min_rayleigh_time(&c.species);
    native_s.min(EDINBURGH_RAYLEIGH_FRACTION * t_r)
}

/// The `# DIFFERENCE:` header lines of a law mapping.
fn differences_block(law: &LawLines) -> String {
    if law.differences.is_empty() {
        "# Differences from the native law: none beyond docs/engines.md, Bulk.\n".into()
    } else {
        law.differences
            .iter()
            .map(|d| format!("# DIFFERENCE: {d}\n"))
            .collect()
    }
}

/// A `fix wall/gran` line with the law of the deck.
fn wall_line(law: &LawLines, id: &str, geo: &str) -> String {
    format!(
        "fix {id} all wall/gran {} {geo} {}\n",
        law.model, law.switches
    )
}

/// Atom style, box from `data.bulk` (one rank, no sorting: B4), the granular law,
/// time step and gravity: the part every bulk deck shares.
fn setup_block(c: &BulkCommon, law: &LawLines, dt: f64) -> String {
    let e_soil = c.species[0].material.youngs_modulus_pa;
    let e_max = e_soil.max(c.wall_material.youngs_modulus_pa);
    let mut flags = String::new();
    if e_soil < 5e6 {
        flags += "soft_particles yes\n";
    }
    if e_max > 1e9 {
        flags += "hard_particles yes\n";
    }
    let props: String = law
        .properties
        .iter()
        .enumerate()
        .map(|(k, l)| format!("fix m{} all {l}\n", k + 1))
        .collect();
    format!(
        "atom_style   granular
atom_modify  map array sort 0 0.0
boundary     f f f
newton       off
communicate  single vel yes
units        si
{flags}processors   * * 1
read_data    data.bulk
neighbor     {skin} bin
neigh_modify delay 0
{props}pair_style gran {model} {switches}
pair_coeff * *
timestep {dt}
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
",
        skin = num(c.solver.skin_m),
        model = law.model,
        switches = law.switches,
        dt = num(dt),
    )
}

/// Integrator and the observables every bulk deck prints (RMS speed, coordination,
/// highest sphere top, centre-of-mass height), sampled every `check` steps.
fn observe_block(check: u64) -> String {
    format!(
        "fix integr all nve/sphere
variable v2 atom vx*vx+vy*vy+vz*vz
compute v2sum all reduce sum v_v2
variable rmsv equal sqrt(c_v2sum/count(all))
compute cn all contact/atom
compute cnsum all reduce sum c_cn
variable coord equal c_cnsum/count(all)
compute rad all property/atom radius
variable zt atom z+c_rad
compute ztop all reduce max v_zt
variable ztopv equal c_ztop
variable zcm equal xcm(all,z)
variable natoms equal count(all)
variable snow equal step
variable tnow equal step*dt
thermo_style custom step atoms ke v_rmsv v_coord c_ztop v_zcm
thermo {check}
thermo_modify lost ignore norm no
"
    )
}

/// The settling phase of the native protocol (`protocol::settle`): at least 0.05 s,
/// then until the RMS speed < `settle_velocity_m_s` (checked every 1 ms) or
/// `max_settle_time_s`; ends with the `XCHECK SETTLED` line.
fn settle_block(c: &BulkCommon, dt: f64) -> String {
    let steps = |t: f64| ((t / dt).round() as u64).max(1);
    let check = steps(1e-3);
    format!(
        "run {min_steps}
variable k loop {max_checks}
label settle
if \"${{rmsv}} < {vstop}\" then \"jump SELF settled\"
run {check} pre no post no
next k
jump SELF settle
label settled
print \"XCHECK SETTLED ${{tnow}} ${{natoms}} ${{rmsv}} ${{coord}} ${{ztopv}} ${{zcm}}\"
",
        min_steps = steps(0.05),
        max_checks = (steps(c.solver.max_settle_time_s) / check).max(1),
        vstop = num(c.solver.settle_velocity_m_s),
    )
}

/// Steps per check (1 ms) at step `dt`.
fn check_steps(dt: f64) -> u64 {
    ((1e-3 / dt).round() as u64).max(1)
}

/// The compression deck: `in.bulk`, `data.bulk`, `lid.stl`.
pub fn compression_deck(
    cfg: &CompressionConfig,
    p: &Packing,
    seed: u64,
    scale: f64,
    sha: &str,
) -> Result<Deck> {
    p.refuse_clumps("the LIGGGHTS compression deck")?;
    let c = &cfg.common;
    let g = CompressionGeometry::of(cfg, scale);
    let soil = c.species[0].material;
    let law = law_lines(&c.particle_law, &c.wall_law, &soil, &c.wall_material)?;
    let dt = time_step(c, p.time_step_s, &law);
    let r = g.radius_m;
    let lo = DVec3::new(-r - 3e-3, -r - 3e-3, -2e-3);
    let hi = DVec3::new(r + 3e-3, r + 3e-3, g.height_m + 0.02);
    let data = liggghts_data(
        p,
        &format!("{} seed {seed} scale {scale}", c.name),
        2,
        lo,
        hi,
    );
    let gap = c.solver.skin_m.max(1e-3);
    let max_chunks = (2.0 * g.height_m / cfg.rate_m_s / dt / CHUNK_STEPS as f64) as u64 + 10;
    let text = format!(
        "# dem-xcheck {ver}: sealed uniaxial compression `{name}` (seed {seed}, scale {scale})
# config sha256 {sha}
# time_step_s {dt}
# Same particles as the native run (data.bulk, from the native insertion), same law,
# same protocol: settle until the RMS speed < {vstop} m/s (checked every 1 ms after 0.05 s,
# at most {tmax} s), platen {gap} m above the top sphere, down at {rate} m/s until the
# force reaches {target} N, then up at the same rate until the force returns to 0.
# Output: XCHECK lines in log.bulk (src/engine/bulk/parse.rs).
{diffs}{setup}{floor}{cyl}{observe}{settle}variable z0 equal ${{ztopv}}+{gap}
fix lid all mesh/surface/stress file lid.stl type 2 move 0.0 0.0 ${{z0}}
{wlid}fix mvlid all move/mesh mesh lid linear 0.0 0.0 -{rate}
variable s0 equal ${{snow}}
variable zl equal ${{z0}}-{rate}*(step-${{s0}})*dt
variable tc equal (step-${{s0}})*dt
variable fz equal f_lid[3]
thermo_style custom step atoms ke v_zl v_fz
thermo {chunk}
run {chunk} post no
print \"XCHECK CURVE ${{tc}} ${{zl}} ${{fz}} 1\"
variable j loop {max_chunks}
label load
if \"${{fz}} >= {target}\" then \"jump SELF unload\"
run {chunk} pre no post no
print \"XCHECK CURVE ${{tc}} ${{zl}} ${{fz}} 1\"
next j
jump SELF load
print \"XCHECK DONE stroke\"
jump SELF finish
label unload
variable zsw equal ${{zl}}
variable s1 equal ${{snow}}
unfix mvlid
fix mvlid2 all move/mesh mesh lid linear 0.0 0.0 {rate}
variable zl2 equal ${{zsw}}+{rate}*(step-${{s1}})*dt
thermo_style custom step atoms ke v_zl2 v_fz
run {chunk} post no
print \"XCHECK CURVE ${{tc}} ${{zl2}} ${{fz}} 2\"
variable m loop {max_chunks}
label unloading
if \"${{fz}} <= 0.0\" then \"jump SELF left\"
if \"${{zl2}} > ${{z0}}\" then \"jump SELF stroke\"
run {chunk} pre no post no
print \"XCHECK CURVE ${{tc}} ${{zl2}} ${{fz}} 2\"
next m
jump SELF unloading
label stroke
print \"XCHECK DONE stroke\"
jump SELF finish
label left
print \"XCHECK DONE left\"
label finish
",
        ver = crate::engine::HARNESS_VERSION,
        name = c.name,
        vstop = num(c.solver.settle_velocity_m_s),
        tmax = c.solver.max_settle_time_s,
        gap = num(gap),
        rate = num(cfg.rate_m_s),
        target = num(g.target_n),
        diffs = differences_block(&law),
        setup = setup_block(c, &law, dt),
        observe = observe_block(check_steps(dt)),
        settle = settle_block(c, dt),
        floor = wall_line(&law, "wfloor", "primitive type 2 zplane 0.0"),
        cyl = wall_line(
            &law,
            "wcyl",
            &format!("primitive type 2 zcylinder {} 0.0 0.0", num(r))
        ),
        wlid = wall_line(&law, "wlid", "mesh n_meshes 1 meshes lid"),
        dt = num(dt),
        chunk = CHUNK_STEPS,
    );
    Ok(Deck {
        engine: EngineKind::Liggghts,
        case: c.name.clone(),
        case_sha256: sha.to_string(),
        files: vec![
            ("in.bulk".into(), text),
            ("data.bulk".into(), data),
            ("lid.stl".into(), lid_stl(r + 1e-3)),
        ],
        output: "log.bulk".into(),
        args: deck_args("in.bulk"),
        expected_points: 0,
        timeout_s: 3600,
    })
}

/// `-in <input> -log log.bulk -screen /dev/null`.
fn deck_args(input: &str) -> Vec<String> {
    ["-in", input, "-log", "log.bulk", "-screen", "/dev/null"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// Facets of the lifting-cylinder and generated funnel meshes (the same count as the
/// YADE facet cylinder).
pub const CYLINDER_SEGMENTS: usize = 48;

/// The radius of an N-gon's vertices whose faces are tangent to a circle of radius `r`:
/// r/cos(π/N).
pub fn tangent_vertex_radius(r: f64) -> f64 {
    r / (std::f64::consts::PI / CYLINDER_SEGMENTS as f64).cos()
}

/// The apparatus mesh of a repose run (triangles in m): the cylinder or the generated
/// funnel as `CYLINDER_SEGMENTS` facets tangent to the true radii, or the configured STL.
pub fn apparatus_mesh(apparatus: &Apparatus) -> Vec<[DVec3; 3]> {
    use crate::protocol::repose::funnel_mesh;
    match apparatus {
        Apparatus::Cylinder {
            radius_m, height_m, ..
        } => {
            let r = tangent_vertex_radius(*radius_m);
            funnel_mesh(r, r, *height_m, 0.0, CYLINDER_SEGMENTS)
        }
        Apparatus::Funnel { mesh: Some(t), .. } => t.clone(),
        Apparatus::Funnel {
            r_out_m,
            r_top_m,
            height_m,
            z_out_m,
            mesh: None,
            ..
        } => funnel_mesh(
            tangent_vertex_radius(*r_out_m),
            tangent_vertex_radius(*r_top_m),
            *height_m,
            *z_out_m,
            CYLINDER_SEGMENTS,
        ),
    }
}

/// The angle-of-repose deck: `in.bulk`, `data.bulk`, `apparatus.stl`. Plate = primitive
/// `zplane 0`; the cylinder or funnel = `fix mesh/surface` of [`apparatus_mesh`]; the
/// funnel's outlet plug = primitive `zplane` at the outlet height. Protocol of
/// `protocol::repose`: settle; release (cylinder: `move/mesh linear` at the lift speed;
/// funnel: the plug wall removed with `unfix`); then every 1 ms stop when more than 0.1 s have passed, the RMS speed <
/// `settle_velocity_m_s` and (cylinder) its lower rim is above the highest sphere or
/// (funnel) the count of spheres above the outlet has not changed for 0.2 s; at most
/// `max_time_s`. The final bed goes to `final.particles` (format in
/// [`super::parse::final_bed`]).
pub fn repose_deck(
    cfg: &ReposeConfig,
    p: &Packing,
    apparatus: &Apparatus,
    seed: u64,
    scale: f64,
    sha: &str,
) -> Result<Deck> {
    p.refuse_clumps("the LIGGGHTS repose deck")?;
    let c = &cfg.common;
    let soil = c.species[0].material;
    let law = law_lines(&c.particle_law, &c.wall_law, &soil, &c.wall_material)?;
    let dt = time_step(c, p.time_step_s, &law);
    let check = check_steps(dt);
    // Checks after the release: the first run sets up the new fixes (`pre yes`), the
    // others are the loop; no check after the last one (the native run stops there too).
    let max_checks = ((cfg.max_time_s / dt / check as f64) as u64).max(2);
    let loops = max_checks - 1;
    let vstop = num(c.solver.settle_velocity_m_s);
    let wall = wall_line(&law, "wapp", "mesh n_meshes 1 meshes app");
    // Room for the heap to spread (any slope down to ≈ 18° within the box).
    let (reach, top, what, walls, release, stop, funnel) = match *apparatus {
        Apparatus::Cylinder {
            radius_m: r,
            height_m: h,
            lift_speed_m_s: v,
            ..
        } => (
            r + 3.0 * h,
            h + v * cfg.max_time_s,
            format!(
                "lifting cylinder (R = {} m, H = {} m) lifted at {} m/s",
                num(r),
                num(h),
                num(v)
            ),
            wall.clone(),
            format!(
                "fix mvapp all move/mesh mesh app linear 0.0 0.0 {v}\nvariable zrim equal {v}*(step-${{s0}})*dt\nthermo_style custom step atoms ke v_rmsv c_ztop v_zrim\n",
                v = num(v)
            ),
            "${zrim} > ${ztopv}".to_string(),
            false,
        ),
        Apparatus::Funnel {
            r_top_m,
            height_m,
            z_out_m,
            ..
        } => (
            r_top_m + 3.0 * z_out_m,
            z_out_m + height_m,
            format!(
                "funnel (outlet {} m above the plate) opened by removing the plug",
                num(z_out_m)
            ),
            // One mesh wall per run in LIGGGHTS ("More than one wall of type 'mesh' is
            // not supported"): the plug is the primitive plane at the outlet height;
            // before the release every sphere is above it and inside the outlet, where
            // the native plug disc is.
            format!(
                "{wall}{wplug}",
                wplug = wall_line(
                    &law,
                    "wplug",
                    &format!("primitive type 2 zplane {}", num(z_out_m))
                )
            ),
            format!(
                "unfix wplug\nregion above block INF INF INF INF {z} INF units box\nvariable nin equal count(all,above)\nvariable nlast equal -1\nvariable tlast equal 0.0\nvariable still equal v_tr-v_tlast\nthermo_style custom step atoms ke v_rmsv c_ztop v_nin\n",
                z = num(z_out_m)
            ),
            "${still} > 0.2".to_string(),
            true,
        ),
    };
    let track = if funnel {
        "if \"${nin} != ${nlast}\" then \"variable nlast equal ${nin}\" \"variable tlast equal ${tr}\"\n"
    } else {
        ""
    };
    let spread = reach + 0.02;
    let lo = DVec3::new(-spread, -spread, -2e-3);
    let hi = DVec3::new(spread, spread, top + 0.02);
    let data = liggghts_data(
        p,
        &format!("{} seed {seed} scale {scale}", c.name),
        2,
        lo,
        hi,
    );
    let text = format!(
        "# dem-xcheck {ver}: angle of repose `{name}` (seed {seed}, scale {scale})
# config sha256 {sha}
# time_step_s {dt}
# Same particles as the native run (data.bulk, from the native insertion), same law,
# same protocol: settle until the RMS speed < {vstop} m/s (checked every 1 ms after 0.05 s,
# at most {tmax} s); {what}; every 1 ms after 0.1 s, stop when the RMS speed < {vstop} m/s
# and the release is complete (at most {tmaxr} s). Output: XCHECK lines in log.bulk, the
# final bed in final.particles (src/engine/bulk/parse.rs).
{diffs}{setup}{floor}fix app all mesh/surface file apparatus.stl type 2
{walls}{observe}{settle}variable s0 equal ${{snow}}
variable tr equal (step-${{s0}})*dt
{release}print \"XCHECK RELEASED ${{tnow}}\"
run {check} post no
variable j loop {loops}
label release
{track}if \"${{tr}} > 0.1 && ${{rmsv}} < {vstop} && {stop}\" then \"jump SELF rested\"
run {check} pre no post no
next j
jump SELF release
print \"XCHECK DONE timeout ${{tr}}\"
jump SELF measure
label rested
print \"XCHECK DONE rested ${{tr}}\"
label measure
dump fin all custom 1 final.particles x y z radius vx vy vz mass
dump_modify fin format \"%.9e %.9e %.9e %.9e %.9e %.9e %.9e %.9e\"
run 0
undump fin
",
        ver = crate::engine::HARNESS_VERSION,
        name = c.name,
        tmax = c.solver.max_settle_time_s,
        tmaxr = cfg.max_time_s,
        diffs = differences_block(&law),
        setup = setup_block(c, &law, dt),
        observe = observe_block(check),
        settle = settle_block(c, dt),
        floor = wall_line(&law, "wfloor", "primitive type 2 zplane 0.0"),
        dt = num(dt),
    );
    let files = vec![
        ("in.bulk".into(), text),
        ("data.bulk".into(), data),
        (
            "apparatus.stl".into(),
            crate::bulk::stl::to_ascii("apparatus", &apparatus_mesh(apparatus)),
        ),
    ];
    Ok(Deck {
        engine: EngineKind::Liggghts,
        case: c.name.clone(),
        case_sha256: sha.to_string(),
        files,
        output: "log.bulk".into(),
        args: deck_args("in.bulk"),
        expected_points: 0,
        timeout_s: 3600,
    })
}

/// The settle deck: the perf-settle `in.settle` of `protocol::settle` (same data file),
/// with the result written as `XCHECK SETTLE z_cm coordination atoms`.
pub fn settle_deck(name: &str, c: &crate::protocol::settle::SettleCase, sha: &str) -> Deck {
    let sys = crate::protocol::settle::system(c);
    let text = crate::protocol::settle::liggghts_deck(c)
        .replace("c_csum/atoms", "c_csum/count(all)")
        .replace(
            "atom_modify  map array",
            "atom_modify  map array sort 0 0.0",
        )
        + "variable natoms equal count(all)\nprint \"XCHECK SETTLE ${zcm} ${coord} ${natoms}\"\n";
    Deck {
        engine: EngineKind::Liggghts,
        case: name.to_string(),
        case_sha256: sha.to_string(),
        files: vec![
            (
                "in.settle".into(),
                format!(
                    "# dem-xcheck settle `{name}` seed {} config sha256 {sha}\n# time_step_s {}\n{text}",
                    c.seed,
                    num(c.time_step_s)
                ),
            ),
            (
                "data.settle".into(),
                crate::protocol::settle::liggghts_data(&sys, c),
            ),
        ],
        output: "log.bulk".into(),
        args: deck_args("in.settle"),
        expected_points: 0,
        timeout_s: 3600,
    }
}
