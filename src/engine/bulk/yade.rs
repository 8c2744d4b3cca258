//! YADE 2023.02a scripts of the bulk tests (`/work/shared/notes/yade.md` §1, §3,
//! gotchas G1–G10). YADE has no EEPA: the elastic-limit configuration (Hertz normal,
//! Mindlin tangential, Tsuji damping, rolling off) runs as
//! `Law2_ScGeom_MindlinPhys_Mindlin` with βn = βs = √(5/6)|β(e)| (the LIGGGHTS/EDEM
//! dashpot, Y §1c), `Ig2_*_Sphere_ScGeom(hertzian=True)` at walls (G2); the Luding
//! configuration (n = X = 1, constant kc) as `Law2_ScGeom_LudingPhys_Basic` in its
//! native mode (`LudingMat` k1, kp, kc, ks, PhiF, G0, frictionAngle; harmonic-mean
//! mixing; walls elastic with kp, G1; the time step is the configuration's, G3).
//! Always `NewtonIntegrator(damping=0)` (G4). Floor and platen are `utils.wall` planes;
//! the cylinder is a `geom.facetCylinder` whose faces are tangent to the true radius.
use super::CompressionGeometry;
use crate::contact::normal::Stiffness;
use crate::contact::{
    ContactLaw, DampingLaw, FrictionLimit, NormalLaw, RollingModel, TangentialModel,
    TangentialSpring,
};
use crate::engine::{Deck, EngineKind, num};
use crate::error::{Error, Result};
use crate::protocol::config::{BulkCommon, CompressionConfig, ReposeConfig};
use crate::protocol::export::{Packing, yade_text};
use crate::protocol::repose::Apparatus;

/// Facets around the cylinder.
pub const CYLINDER_SEGMENTS: usize = 48;

/// Steps per curve sample / force check of the platen.
pub const CHUNK_STEPS: u64 = 100;

fn check_mindlin(l: &ContactLaw, who: &str) -> Result<f64> {
    let bad = |m: String| Error::Invalid(format!("YADE bulk deck: {who}: {m}"));
    match l.normal {
        NormalLaw::Hertz(h) if matches!(h.k1, Stiffness::FromModulus) => {}
        NormalLaw::Eepa(_) => {
            return Err(bad(
                "YADE has no EEPA with n = 1.5 and adhesion; use the elastic-limit (hertz) configuration".into(),
            ));
        }
        other => return Err(bad(format!("no YADE bulk mapping for {other:?}"))),
    }
    if l.tangential.model != TangentialModel::Mindlin {
        return Err(bad("YADE Mindlin has the Mindlin k_t only".into()));
    }
    if l.rolling.model != RollingModel::None {
        return Err(bad(
            "rolling resistance is not mapped to YADE Mindlin".into()
        ));
    }
    match l.damping.normal {
        DampingLaw::None => Ok(0.0),
        DampingLaw::HertzTsuji => {
            Ok((5.0f64 / 6.0).sqrt() * crate::contact::damping::beta(l.damping.restitution).abs())
        }
        d => Err(bad(format!(
            "damping {d:?}: YADE Mindlin maps hertz_tsuji only"
        ))),
    }
}

/// Damping βn and friction coefficients (particle, wall) of a configuration in YADE,
/// with the mapping's restrictions checked.
fn mindlin_params(c: &BulkCommon) -> Result<(f64, f64, f64)> {
    let beta_pp = check_mindlin(&c.particle_law, "law.particle")?;
    let beta_pw = check_mindlin(&c.wall_law, "law.wall")?;
    if (beta_pp - beta_pw).abs() > 1e-12 {
        return Err(Error::Invalid(
            "YADE bulk deck: βn is one Ip2 attribute: particle and wall restitution must be equal"
                .into(),
        ));
    }
    let (mu_pp, mu_pw) = (
        c.particle_law.tangential.friction,
        c.wall_law.tangential.friction,
    );
    if mu_pw > mu_pp {
        return Err(Error::Invalid(format!(
            "YADE bulk deck: YADE takes the smaller friction angle of the two materials, so the wall friction {mu_pw} cannot exceed the particle friction {mu_pp}"
        )));
    }
    Ok((beta_pp, mu_pp, mu_pw))
}

/// The `cyl` facet cylinder (faces tangent to the true radius: vertices at R/cos(π/N))
/// and the constants `R_CYL`, `H_CYL`.
fn cylinder_bodies(r_cyl: f64, h_cyl: f64) -> String {
    format!(
        "R_CYL, H_CYL = {r}, {h}
# Faces tangent to the true radius: vertices at R/cos(pi/N).
cyl = O.bodies.append(geom.facetCylinder(center=(0, 0, H_CYL / 2), radius=R_CYL / math.cos(math.pi / {n}), height=H_CYL,
                      segmentsNumber={segs}, wallMask=4, material=steel, fixed=True))
",
        r = num(r_cyl),
        h = num(h_cyl),
        n = CYLINDER_SEGMENTS as f64,
        segs = CYLINDER_SEGMENTS,
    )
}

/// The `soil` and `steel` materials and the `InteractionLoop` functors of a bulk
/// script: Hertz–Mindlin (`FrictMat`, `Law2_ScGeom_MindlinPhys_Mindlin`) for the
/// elastic-limit configurations, Luding (`LudingMat`, `Law2_ScGeom_LudingPhys_Basic`)
/// for the Luding ones ([`luding_params`]).
fn materials_and_functors(c: &BulkCommon) -> Result<(String, String)> {
    if let NormalLaw::Luding(_) = c.particle_law.normal {
        let (soil, steel) = luding_params(c)?;
        let rho = c.species[0].material.density_kg_m3;
        let rhow = c.wall_material.density_kg_m3;
        let mat = |m: &LudingYade, rho: f64| {
            format!(
                "LudingMat(k1={}, kp={}, kc={}, ks={}, PhiF={}, G0={}, frictionAngle=math.atan({}), density={})",
                num(m.k1),
                num(m.kp),
                num(m.kc),
                num(m.ks),
                num(m.phi_f),
                num(m.g0),
                num(m.mu),
                num(rho)
            )
        };
        return Ok((
            format!(
                "# Luding (Y §1a): every constant mixed as 2ab/(a+b); steel = the values whose mean with\n\
                 # the soil's is the configuration's wall law; a* = 0 at walls and facets: elastic kp (G1).\n\
                 soil = O.materials.append({})\nsteel = O.materials.append({})\n",
                mat(&soil, rho),
                mat(&steel, rhow)
            ),
            "[Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom()],
        [Ip2_LudingMat_LudingMat_LudingPhys()],
        [Law2_ScGeom_LudingPhys_Basic()]"
                .into(),
        ));
    }
    let (beta, mu_pp, mu_pw) = mindlin_params(c)?;
    let soil = c.species[0].material;
    let w = c.wall_material;
    Ok((
        format!(
            "soil = O.materials.append(FrictMat(young={es}, poisson={nus}, density={rhos}, frictionAngle=math.atan({mu_pp})))
steel = O.materials.append(FrictMat(young={ew}, poisson={nuw}, density={rhow}, frictionAngle=math.atan({mu_pw})))
",
            es = num(soil.youngs_modulus_pa),
            nus = num(soil.poisson_ratio),
            rhos = num(soil.density_kg_m3),
            ew = num(w.youngs_modulus_pa),
            nuw = num(w.poisson_ratio),
            rhow = num(w.density_kg_m3),
            mu_pp = num(mu_pp),
            mu_pw = num(mu_pw),
        ),
        format!(
            "[Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom(hertzian=True), Ig2_Facet_Sphere_ScGeom(hertzian=True)],
        [Ip2_FrictMat_FrictMat_MindlinPhys(betan={beta}, betas={beta})],
        [Law2_ScGeom_MindlinPhys_Mindlin()]",
            beta = num(beta)
        ),
    ))
}

/// The constants of one YADE `LudingMat` (or of one Luding contact).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LudingYade {
    /// Loading stiffness k1 [N/m].
    pub k1: f64,
    /// Limit unloading stiffness kp [N/m].
    pub kp: f64,
    /// Adhesive stiffness kc [N/m].
    pub kc: f64,
    /// Tangential spring ks [N/m].
    pub ks: f64,
    /// Plasticity depth PhiF [-].
    pub phi_f: f64,
    /// Viscous coefficient G0 [N·s/m] (normal and tangential).
    pub g0: f64,
    /// Friction coefficient tan φ.
    pub mu: f64,
}

/// YADE's `Ip2_LudingMat_LudingMat_LudingPhys::reduced`: 2/(1/a + 1/b), a zero value
/// skipped (so (0, b) gives 2b, and (0, 0) gives 0).
pub fn yade_reduced(a: f64, b: f64) -> f64 {
    let s = if a != 0.0 { 1.0 / a } else { 0.0 } + if b != 0.0 { 1.0 / b } else { 0.0 };
    2.0 * if s != 0.0 { 1.0 / s } else { 0.0 }
}

/// The partner value b with `yade_reduced(a, b) = w`: b = a·w/(2a − w) (b = w/2 when a = 0).
fn partner(a: f64, w: f64, what: &str) -> Result<f64> {
    let b = if a == 0.0 {
        w / 2.0
    } else if w == 0.0 {
        f64::NAN
    } else {
        a * w / (2.0 * a - w)
    };
    if b.is_finite() && b >= 0.0 && (yade_reduced(a, b) - w).abs() <= 1e-12 * w.abs().max(1e-300) {
        Ok(b)
    } else {
        Err(Error::Invalid(format!(
            "YADE bulk deck: the wall {what} {w} is not the harmonic mean 2ab/(a+b) of the particle value {a} with any steel value (needs 0 < wall < 2·particle, or both 0)"
        )))
    }
}

/// The Luding constants of one law (k_t = K_tm·k1, G0 from the viscous coefficient),
/// with the restrictions of YADE's Luding Law2 checked.
fn luding_of(l: &ContactLaw, who: &str) -> Result<LudingYade> {
    let bad = |m: String| Error::Invalid(format!("YADE bulk deck: {who}: {m}"));
    let NormalLaw::Luding(x) = l.normal else {
        return Err(bad(
            "particle and wall laws must both be Luding (one Ip2 per material pair)".into(),
        ));
    };
    let Some(phi_f) = x.plasticity_depth else {
        return Err(bad(
            "YADE's bulk Luding runs in native mode (the per-contact override of Y §1b is impractical in bulk): set plasticity_depth (PhiF)".into(),
        ));
    };
    let ks = match l.tangential.model {
        TangentialModel::None => 0.0,
        TangentialModel::Linear => l.tangential.stiffness_factor * x.k1,
        TangentialModel::Mindlin => {
            return Err(bad(
                "YADE Luding has a constant ks only: use tangential model = \"linear\"".into(),
            ));
        }
    };
    if ks > 0.0 {
        if l.tangential.spring != TangentialSpring::TotalDisplacement {
            return Err(bad(
                "YADE's Luding Law2 caps only the spring part of the shear force (G0·v_t is added uncapped while sticking): use spring = \"total_displacement\" (with a constant ks it is the incremental spring otherwise)".into(),
            ));
        }
        if l.tangential.friction_limit != FrictionLimit::TotalNormal {
            return Err(bad(
                "YADE caps the shear force at tanφ·|F_n| (friction_limit = \"total_normal\")"
                    .into(),
            ));
        }
    }
    if l.rolling.model != RollingModel::None {
        return Err(bad("YADE Luding has no rolling resistance".into()));
    }
    let d = &l.damping;
    let g0 = match (d.normal, d.tangential) {
        (DampingLaw::None, DampingLaw::None) => 0.0,
        (DampingLaw::Viscous, DampingLaw::Viscous) => d.coefficient_ns_m,
        (n, t) => {
            return Err(bad(format!(
                "damping {n:?}/{t:?}: YADE Luding has one viscous G0 for both directions (viscous/viscous or none/none)"
            )));
        }
    };
    if d.limit_force && x.k_adh == 0.0 && g0 > 0.0 {
        return Err(bad(
            "YADE never clips the G0 force: set limit_force = false".into(),
        ));
    }
    Ok(LudingYade {
        k1: x.k1,
        kp: x.k2,
        kc: x.k_adh,
        ks,
        phi_f,
        g0,
        mu: l.tangential.friction,
    })
}

/// The soil and steel `LudingMat` constants: the soil's are the particle law's (equal
/// materials mix to the material value); the steel's are those whose harmonic mean with
/// the soil's is the wall law (PhiF is unused at walls: a* = 0, G1, so the soil's).
pub fn luding_params(c: &BulkCommon) -> Result<(LudingYade, LudingYade)> {
    let p = luding_of(&c.particle_law, "law.particle")?;
    let w = luding_of(&c.wall_law, "law.wall")?;
    if w.mu > p.mu {
        return Err(Error::Invalid(format!(
            "YADE bulk deck: YADE takes the smaller friction angle of the two materials, so the wall friction {} cannot exceed the particle friction {}",
            w.mu, p.mu
        )));
    }
    let steel = LudingYade {
        k1: partner(p.k1, w.k1, "k1")?,
        kp: partner(p.kp, w.kp, "k2 (kp)")?,
        kc: partner(p.kc, w.kc, "k_adh (kc)")?,
        ks: partner(p.ks, w.ks, "ks")?,
        phi_f: p.phi_f,
        g0: partner(p.g0, w.g0, "G0")?,
        mu: w.mu,
    };
    Ok((p, steel))
}

/// Materials, plate, the apparatus bodies (`apparatus`: Python lines), the packing, the
/// engines and the helpers `emit`, `rms`, `coordination`, `top`: the part every bulk
/// script shares. Ends after the settling phase of the native protocol with the
/// `XCHECK SETTLED` line.
fn setup_and_settle(c: &BulkCommon, dt: f64, apparatus: &str, particles: &str) -> Result<String> {
    let (materials, functors) = materials_and_functors(c)?;
    Ok(format!(
        "import math
from yade import ymport, geom
DT, V_STOP, T_MAX = {dt}, {vstop}, {tmax}
out = open('bulk.out', 'w')
def emit(s):
    out.write('XCHECK ' + s + '\\n'); out.flush()
O.reset()
{materials}floor = O.bodies.append(utils.wall(0.0, axis=2, sense=1, material=steel))
{apparatus}{particles}sphs = set(sph)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb(), Bo1_Facet_Aabb()], verletDist={skin}),
    InteractionLoop(
        {functors}),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, -9.81)),
]
O.dt = DT
def rms():
    return math.sqrt(sum(O.bodies[i].state.vel.squaredNorm() for i in sph) / len(sph))
def coordination():
    n = sum(1 for i in O.interactions if i.isReal and i.id1 in sphs and i.id2 in sphs)
    return 2.0 * n / len(sph)
def top():
    return max(O.bodies[i].state.pos[2] + O.bodies[i].shape.radius for i in sph)
check = max(1, int(round(1e-3 / DT)))
O.run(max(1, int(round(0.05 / DT))), True)
t_end = T_MAX
while O.time < t_end and rms() >= V_STOP:
    O.run(check, True)
mass = sum(O.bodies[i].state.mass for i in sph)
zcm = sum(O.bodies[i].state.mass * O.bodies[i].state.pos[2] for i in sph) / mass
emit('SETTLED %.9e %d %.9e %.9e %.9e %.9e' % (O.time, len(sph), rms(), coordination(), top(), zcm))
",
        dt = num(dt),
        vstop = num(c.solver.settle_velocity_m_s),
        tmax = num(c.solver.max_settle_time_s),
        skin = num(c.solver.skin_m),
    ))
}

/// The free spheres of `packing.txt`, read by `ymport.text` (material `soil`).
const FREE_SPHERES: &str = "sph = O.bodies.append(ymport.text('packing.txt', material=soil))\n";

/// The spheres and rigid clumps of a five-column `packing.txt` (`export::yade_text`):
/// each clump is `O.bodies.appendClumped(members, discretization=N)`, whose mass and
/// inertia YADE integrates from the members' material density over the union on a
/// grid of N cells per radius (YADE `Clump::updateProperties`), so the members are
/// `soil` spheres (the configured density) and the clump mass is ρ·V_union = the
/// native clump mass (π/6·d³·ρ, `bulk::clump::Dimer`). `sph` lists every sphere
/// (members included: `NewtonIntegrator` moves and gives them the clump's velocity
/// field); the clumps and their total mass go to `XCHECK CLUMPS <count> <mass_kg>`.
fn clumped_spheres() -> String {
    format!(
        "def load_packing():
    free, groups = [], {{}}
    for line in open('packing.txt'):
        w = line.split()
        if not w or w[0].startswith('#'):
            continue
        s = utils.sphere((float(w[0]), float(w[1]), float(w[2])), float(w[3]), material=soil)
        if int(w[4]) < 0:
            free.append(s)
        else:
            groups.setdefault(int(w[4]), []).append(s)
    ids, clumps = list(O.bodies.append(free)), []
    for k in sorted(groups):
        cid, members = O.bodies.appendClumped(groups[k], discretization={disc})
        ids += members
        clumps.append(cid)
    return ids, clumps
sph, clumps = load_packing()
emit('CLUMPS %d %.9e' % (len(clumps), sum(O.bodies[c].state.mass for c in clumps)))
",
        disc = crate::engine::yade::clump::DISCRETIZATION
    )
}

/// The deck files and run line of a bulk script.
fn script_deck(name: &str, sha: &str, text: String, packing: String) -> Deck {
    Deck {
        engine: EngineKind::Yade,
        case: name.to_string(),
        case_sha256: sha.to_string(),
        files: vec![("bulk.py".into(), text), ("packing.txt".into(), packing)],
        output: "bulk.out".into(),
        args: vec!["-n".into(), "-j1".into(), "-x".into(), "bulk.py".into()],
        expected_points: 0,
        timeout_s: 3600,
    }
}

/// The header note of a clumped compression script: YADE's damping mass of a clump
/// member (docs/engines.md, Bulk). Member sphere over clump mass of a dimer:
/// r³/R³ = 2/[4 − (1 + α)(2 − α)²] (`bulk::clump::Dimer`).
fn clump_difference(c: &BulkCommon) -> String {
    let a = c.shape.map_or(1.0, |d| d.aspect_ratio);
    let ratio = 2.0 / (4.0 - (1.0 + a) * (2.0 - a).powi(2));
    format!(
        "# DIFFERENCE: the Mindlin viscous damping of a contact uses the masses of the two
# bodies in contact (Law2_ScGeom_MindlinPhys_Mindlin::go, mbar from Body::byId(id)->state->mass);
# for a clump member that is the member's own sphere mass rho*4/3*pi*r^3, which YADE leaves on
# the member ({ratio:.3} of the clump mass at aspect ratio {a}), not the clump mass the native
# rule (LAMMPS mass_rigid) takes, so YADE damps a clump contact by sqrt({ratio:.3}) = {s:.3} of it.
",
        s = ratio.sqrt()
    )
}

/// The compression script: `bulk.py` and `packing.txt` (rigid clumps: [`clumped_spheres`]).
pub fn compression_deck(
    cfg: &CompressionConfig,
    p: &Packing,
    seed: u64,
    scale: f64,
    sha: &str,
) -> Result<Deck> {
    let c = &cfg.common;
    let g = CompressionGeometry::of(cfg, scale);
    let dt = p.time_step_s;
    let (particles, note) = if p.has_clumps() {
        (clumped_spheres(), clump_difference(c))
    } else {
        (FREE_SPHERES.to_string(), String::new())
    };
    let text = format!(
        "# dem-xcheck {ver}: sealed uniaxial compression `{name}` (seed {seed}, scale {scale})
# config sha256 {sha}
# time_step_s {dt}
# Run: yade -n -j1 -x bulk.py   (output: XCHECK lines in bulk.out, src/engine/bulk/parse.rs)
{note}{setup}GAP, RATE = {gap}, {rate}
TARGET, CHUNK = {target}, {chunk}
z_top = top()
platen = O.bodies.append(utils.wall(z_top + GAP, axis=2, sense=-1, material=steel))
O.bodies[platen].state.vel = (0, 0, -RATE)
t0 = O.time
max_chunks = int(2 * H_CYL / RATE / DT / CHUNK) + 10
def sample(phase):
    # Force of the spheres on the platen, + when the bed pushes it up.
    f = O.forces.f(platen)[2]
    emit('CURVE %.9e %.9e %.9e %d' % (O.time - t0, O.bodies[platen].state.pos[2], f, phase))
    return f
done = 'stroke'
for k in range(max_chunks):
    O.run(CHUNK, True)
    if sample(1) >= TARGET:
        O.bodies[platen].state.vel = (0, 0, RATE)
        for m in range(max_chunks):
            O.run(CHUNK, True)
            if sample(2) <= 0.0:
                done = 'left'
                break
            if O.bodies[platen].state.pos[2] > z_top + GAP:
                break
        break
emit('DONE ' + done)
out.close()
",
        ver = crate::engine::HARNESS_VERSION,
        name = c.name,
        dt = num(dt),
        setup = setup_and_settle(c, dt, &cylinder_bodies(g.radius_m, g.height_m), &particles)?,
        gap = num(c.solver.skin_m.max(1e-3)),
        rate = num(cfg.rate_m_s),
        target = num(g.target_n),
        chunk = CHUNK_STEPS,
    );
    Ok(script_deck(
        &c.name,
        sha,
        text,
        yade_text(p, &format!("{} seed {seed} scale {scale}", c.name)),
    ))
}

/// The angle-of-repose script: `bulk.py`, `packing.txt` (+ `apparatus.stl` and
/// `plug.stl` for the funnel). Cylinder: the facet cylinder of the compression script,
/// given the lift speed as a kinematic velocity (fixed bodies keep their velocity and
/// are moved by `NewtonIntegrator`). Funnel: the facets of `apparatus.stl`
/// (`ymport.stl`, the LIGGGHTS deck's mesh) and a plug of two facets at the outlet,
/// erased at the release. The protocol is `protocol::repose`'s (see
/// [`super::liggghts::repose_deck`]); the final bed goes to `final.particles` in the
/// format of [`super::parse::final_bed`].
pub fn repose_deck(
    cfg: &ReposeConfig,
    p: &Packing,
    apparatus: &Apparatus,
    seed: u64,
    scale: f64,
    sha: &str,
) -> Result<Deck> {
    p.refuse_clumps("the YADE repose deck")?;
    let c = &cfg.common;
    let dt = p.time_step_s;
    let (bodies, release, done, funnel) = match *apparatus {
        Apparatus::Cylinder {
            radius_m,
            height_m,
            lift_speed_m_s,
            ..
        } => (
            cylinder_bodies(radius_m, height_m),
            format!(
                "V_LIFT = {}\nfor i in cyl:\n    O.bodies[i].state.vel = (0, 0, V_LIFT)\n",
                num(lift_speed_m_s)
            ),
            "V_LIFT * t > top()",
            false,
        ),
        Apparatus::Funnel {
            z_out_m,
            plug_radius_m,
            ..
        } => (
            format!(
                "Z_OUT, R_PLUG = {}, {}
funnel = O.bodies.append(ymport.stl('apparatus.stl', material=steel, fixed=True))
plug = O.bodies.append([utils.facet([(-R_PLUG, -R_PLUG, Z_OUT), (R_PLUG, -R_PLUG, Z_OUT), (R_PLUG, R_PLUG, Z_OUT)], material=steel, fixed=True),
                        utils.facet([(-R_PLUG, -R_PLUG, Z_OUT), (R_PLUG, R_PLUG, Z_OUT), (-R_PLUG, R_PLUG, Z_OUT)], material=steel, fixed=True)])
",
                num(z_out_m),
                num(plug_radius_m)
            ),
            "for i in plug:\n    O.bodies.erase(i)\ndef n_in():\n    return sum(1 for i in sph if O.bodies[i].state.pos[2] > Z_OUT)\nn_last, t_last = -1, 0.0\n".to_string(),
            "t - t_last > 0.2",
            true,
        ),
    };
    let track = if funnel {
        "    n = n_in()\n    if n != n_last:\n        n_last, t_last = n, t\n"
    } else {
        ""
    };
    let text = format!(
        "# dem-xcheck {ver}: angle of repose `{name}` (seed {seed}, scale {scale})
# config sha256 {sha}
# time_step_s {dt}
# Run: yade -n -j1 -x bulk.py   (output: XCHECK lines in bulk.out, final bed in final.particles)
{setup}T_RELEASE = {tmaxr}
{release}t0 = O.time
emit('RELEASED %.9e' % t0)
steps = 0
max_steps = int(T_RELEASE / DT)
done = 'timeout'
while steps + check < max_steps:
    O.run(check, True)
    steps += check
    t = O.time - t0
{track}    if t > 0.1 and rms() < V_STOP and {done}:
        done = 'rested'
        break
emit('DONE %s %.9e' % (done, O.time - t0))
with open('final.particles.tmp', 'w') as f:
    f.write('ITEM: NUMBER OF ATOMS\\n%d\\nITEM: ATOMS x y z radius vx vy vz mass\\n' % len(sph))
    for i in sph:
        b = O.bodies[i]
        x, v = b.state.pos, b.state.vel
        f.write('%.9e %.9e %.9e %.9e %.9e %.9e %.9e %.9e\\n' % (x[0], x[1], x[2], b.shape.radius, v[0], v[1], v[2], b.state.mass))
import os
os.replace('final.particles.tmp', 'final.particles')
out.close()
",
        ver = crate::engine::HARNESS_VERSION,
        name = c.name,
        dt = num(dt),
        setup = setup_and_settle(c, dt, &bodies, FREE_SPHERES)?,
        tmaxr = num(cfg.max_time_s),
    );
    let mut d = script_deck(
        &c.name,
        sha,
        text,
        yade_text(p, &format!("{} seed {seed} scale {scale}", c.name)),
    );
    if funnel {
        d.files.push((
            "apparatus.stl".into(),
            crate::bulk::stl::to_ascii("apparatus", &super::liggghts::apparatus_mesh(apparatus)),
        ));
    }
    Ok(d)
}

/// The settle script: the perf-settle case (`protocol::settle`) on YADE Hertz–Mindlin:
/// the same jittered lattice, five `utils.wall` planes (`hertzian=True`), E = 3.6 MPa,
/// ν = 0.38, ρ = 1251, μ = 0.55, βn = βs = √(5/6)|β(0.4)|, no rolling, no numerical
/// damping, the same step and step count.
pub fn settle_deck(name: &str, c: &crate::protocol::settle::SettleCase, sha: &str) -> Deck {
    let sys = crate::protocol::settle::system(c);
    let m = crate::protocol::settle::material();
    let beta = (5.0f64 / 6.0).sqrt() * crate::contact::damping::beta(0.4).abs();
    let l = c.n_side as f64 * c.spacing_m;
    let mut pk = format!("# settle `{name}` seed {}: x y z r [m]\n", c.seed);
    for i in 0..sys.particles.len() {
        let x = sys.particles.position[i];
        pk += &format!(
            "{:e} {:e} {:e} {:e}\n",
            x.x, x.y, x.z, sys.particles.radius[i]
        );
    }
    let text = format!(
        "# dem-xcheck {ver}: settle `{name}` (seed {seed}) config sha256 {sha}
# time_step_s {dt}
import math
from yade import ymport
out = open('bulk.out', 'w')
O.reset()
mat = O.materials.append(FrictMat(young={e}, poisson={nu}, density={rho}, frictionAngle=math.atan(0.55)))
L = {l}
for w in [utils.wall(0, axis=2, sense=1, material=mat), utils.wall(0, axis=0, sense=1, material=mat),
          utils.wall(L, axis=0, sense=-1, material=mat), utils.wall(0, axis=1, sense=1, material=mat),
          utils.wall(L, axis=1, sense=-1, material=mat)]:
    O.bodies.append(w)
sph = O.bodies.append(ymport.text('packing.txt', material=mat))
sphs = set(sph)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()], verletDist={skin}),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom(hertzian=True)],
                    [Ip2_FrictMat_FrictMat_MindlinPhys(betan={beta}, betas={beta})],
                    [Law2_ScGeom_MindlinPhys_Mindlin()]),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, -9.81)),
]
O.dt = {dt}
O.run({steps}, True)
mass = sum(O.bodies[i].state.mass for i in sph)
zcm = sum(O.bodies[i].state.mass * O.bodies[i].state.pos[2] for i in sph) / mass
n = sum(1 for i in O.interactions if i.isReal and i.id1 in sphs and i.id2 in sphs)
out.write('XCHECK SETTLE %.9e %.9e %d\\n' % (zcm, 2.0 * n / len(sph), len(sph)))
out.close()
",
        ver = crate::engine::HARNESS_VERSION,
        seed = c.seed,
        dt = num(c.time_step_s),
        e = num(m.youngs_modulus_pa),
        nu = num(m.poisson_ratio),
        rho = num(m.density_kg_m3),
        l = num(l),
        skin = num(c.skin_m),
        beta = num(beta),
        steps = c.steps,
    );
    Deck {
        engine: EngineKind::Yade,
        case: name.to_string(),
        case_sha256: sha.to_string(),
        files: vec![("bulk.py".into(), text), ("packing.txt".into(), pk)],
        output: "bulk.out".into(),
        args: vec!["-n".into(), "-j1".into(), "-x".into(), "bulk.py".into()],
        expected_points: 0,
        timeout_s: 3600,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn luding_mixing_is_yade_reduced_and_partner_inverts_it() {
        assert_eq!(yade_reduced(3.0, 3.0), 3.0);
        assert_eq!(yade_reduced(0.0, 3.0), 6.0);
        assert_eq!(yade_reduced(0.0, 0.0), 0.0);
        assert!((yade_reduced(2.0, 6.0) - 3.0).abs() < 1e-15);
        let b = partner(2.0, 3.0, "k1").unwrap();
        assert!((b - 6.0).abs() < 1e-12, "{b}");
        assert_eq!(partner(2.0, 2.0, "k1").unwrap(), 2.0);
        assert_eq!(partner(0.0, 0.0, "kc").unwrap(), 0.0);
        assert!(partner(2.0, 4.0, "k1").is_err());
        assert!(partner(2.0, 0.0, "k1").is_err());
    }

    #[test]
    fn the_luding_compression_deck_runs_yade_luding_in_native_mode() {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("fixtures/bulk/ci/compression_luding.toml");
        let d = crate::engine::bulk::deck_bulk(EngineKind::Yade, &path, 1, 0.25).unwrap();
        let t = &d.files[0].1;
        for want in [
            "LudingMat(k1=3.93e3, kp=8.6e3, kc=2e2, ks=1.122857142857143e3, PhiF=5e-2, G0=2.2e-1, frictionAngle=math.atan(5.5e-1), density=1.251e3)",
            "[Ip2_LudingMat_LudingMat_LudingPhys()]",
            "[Law2_ScGeom_LudingPhys_Basic()]",
            "O.dt = DT",
            "DT, V_STOP, T_MAX = 2.5e-6,",
            "NewtonIntegrator(damping=0.0",
        ] {
            assert!(t.contains(want), "{want}\n{t}");
        }
        assert!(!t.contains("DeltPMax"), "no per-contact override in bulk");
        assert_eq!(crate::engine::bulk::deck_time_step(&d), Some(2.5e-6));
    }
}
