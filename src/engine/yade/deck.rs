//! YADE scripts for `yade -n -x script.py` (our own, adapted from the note's
//! `two_particle.py` and `probe_luding_wall.py`; no YADE code is copied).
//!
//! * Path: both bodies `fixed=True`; a PyRunner between InteractionLoop and
//!   NewtonIntegrator (`initRun=True`) first reads this step's force, then sets the
//!   velocity of body 1 that Newton integrates (Y §2). Iteration k therefore holds
//!   the force at the overlap reached after k moves, as `pair::path` step k.
//! * Particle–particle: body 0 = sphere i at the origin, body 1 = sphere j on +x,
//!   Fn = f(1)·x. Particle–wall: body 0 = `utils.wall` x = 0, body 1 = sphere i on −x,
//!   Fn = −f(1)·x. Forces are read from `O.forces` (includes any viscous part).
//! * Luding override (Y §1b): on the first contact step, DeltPMax → 1e-30 and
//!   DeltPNull → 1e30 (k2 ≡ kp, uncapped δp).
//! * Impact: dynamic bodies, `NewtonIntegrator(damping=0)` (Y §4 G4).

use std::fmt::Write;

use crate::case::{Case, Driver};
use crate::contact::Body;
use crate::engine::{Deck, EngineKind, EngineModel, HARNESS_VERSION, Mapping, num, segments};

/// Name of the script's output file.
pub const OUTPUT: &str = "force_overlap.txt";

const SCRIPT_BODY: &str = r#"
# ---- fixed part of the script (dem-xcheck); parameters above ----
O.reset()
O.dt = DT
if LAW == 'mindlin':
    # Hertz-Mindlin: kno = 4/3 E* sqrt(R*), c_n = 2 betan sqrt(m* kn) (yade note 1c)
    mi = O.materials.append(FrictMat(young=YOUNG_I, poisson=NU_I, frictionAngle=0.0, density=RHO_I))
    mj = O.materials.append(FrictMat(young=YOUNG_J, poisson=NU_J, frictionAngle=0.0, density=RHO_J))
    ip2 = Ip2_FrictMat_FrictMat_MindlinPhys(betan=BETAN, betas=BETAN) if BETAN > 0 else Ip2_FrictMat_FrictMat_MindlinPhys()
    law = Law2_ScGeom_MindlinPhys_Mindlin()
else:
    # Luding: identical k1/kp/kc/PhiF/G0 in both materials, so the Ip2 harmonic mean
    # 2 p1 p2/(p1 + p2) returns the material values (yade note 1a)
    def lud(rho):
        return LudingMat(k1=K1, kp=KP, kc=KC, ks=0.0, PhiF=PHIF, G0=G0, frictionAngle=0.0, density=rho)
    mi = O.materials.append(lud(RHO_I))
    mj = O.materials.append(lud(RHO_J))
    ip2 = Ip2_LudingMat_LudingMat_LudingPhys()
    law = Law2_ScGeom_LudingPhys_Basic()

FIXED = (DRIVER == 'path')
if WALL:
    O.bodies.append(utils.wall(0.0, axis=0, sense=0, material=mj))
    O.bodies.append(sphere((X1, 0, 0), RI, material=mi, fixed=FIXED))
    SIGN = -1.0
else:
    O.bodies.append(sphere((0, 0, 0), RI, material=mi, fixed=FIXED))
    O.bodies.append(sphere((X1, 0, 0), RJ, material=mj, fixed=FIXED))
    SIGN = 1.0
if DRIVER == 'impact':
    # body i moves towards +x with the approach speed
    bi = 1 if WALL else 0
    O.bodies[bi].state.vel = Vector3(V0, 0, 0)

out = open(OUTPUT, 'w')
out.write(TITLE + '\n')
seg = [0]


def overlap():
    if WALL:
        return RI - (0.0 - O.bodies[1].state.pos[0])
    return RI + RJ - (O.bodies[1].state.pos[0] - O.bodies[0].state.pos[0])


def control():
    # 1) read this step's force (InteractionLoop already ran), 2) set the velocity
    # NewtonIntegrator integrates for step i -> i+1 (yade note 2)
    i = O.iter
    fn = 0.0
    if O.interactions.has(0, 1) and O.interactions[0, 1].isReal:
        I = O.interactions[0, 1]
        if OVERRIDE and I.phys.DeltPNull < 1.0:
            # per-contact override: k2 == kp, uncapped plastic overlap (yade note 1b)
            I.phys.DeltPMax = 1e-30
            I.phys.DeltPNull = 1e30
        fn = SIGN * O.forces.f(1)[0]
    if i % NOUT == 0:
        row = '%d %.17g %.17g %.17g' % (i, i * DT, overlap(), fn)
        if DRIVER == 'impact':
            vrel = O.bodies[1].state.vel[0] if WALL else O.bodies[0].state.vel[0] - O.bodies[1].state.vel[0]
            row += ' %.17g' % vrel
        out.write(row + '\n')
    if DRIVER == 'path':
        while seg[0] < len(SCHED) and i >= SCHED[seg[0]][1]:
            seg[0] += 1
        v = SCHED[seg[0]][2] if seg[0] < len(SCHED) else 0.0
        O.bodies[1].state.vel = Vector3(v, 0, 0)


# hertzian=True gives the wall R = 1e8 R, i.e. R* = R (yade note 4 G2)
ig2 = [Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom(hertzian=True) if LAW == 'mindlin' else Ig2_Wall_Sphere_ScGeom()]
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop(ig2, [ip2], [law]),
    PyRunner(command='control()', iterPeriod=1, initRun=True),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),  # no Cundall damping (yade note 4 G4)
]
O.run(NSTEPS + 1, True)
out.close()
print('XCHECK done steps=%d' % O.iter)
"#;

/// Builds the script.
pub fn build(case: &Case, m: &Mapping) -> Deck {
    let wall = matches!(case.body_j, Body::Wall { .. });
    let ri = case.body_i.radius_m().unwrap_or(0.0);
    let rj = case.body_j.radius_m().unwrap_or(0.0);
    let (mi, mj) = (case.body_i.material(), case.body_j.material());
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# dem-xcheck {HARNESS_VERSION}: YADE 2023.02a script for case `{}`",
        case.name
    );
    let _ = writeln!(s, "# case sha256 {}", case.sha256);
    let _ = writeln!(s, "# law {} {}", m.model.keyword(), m.switches.join(" "));
    let _ = writeln!(
        s,
        "# Output {OUTPUT}: '#' comment lines, then whitespace-separated columns"
    );
    let _ = writeln!(
        s,
        "#   step time_s overlap_m force_n [relative_velocity_m_s]   (force_n > 0 repulsive, SI)"
    );
    let _ = writeln!(s, "# Run: yade -n -j1 -x xcheck.py");
    let law = if m.model == EngineModel::YadeMindlin {
        "mindlin"
    } else {
        "luding"
    };
    let _ = writeln!(s, "LAW = '{law}'");
    let _ = writeln!(
        s,
        "OVERRIDE = {}",
        if m.model == EngineModel::YadeLudingOverride {
            "True"
        } else {
            "False"
        }
    );
    let _ = writeln!(s, "WALL = {}", if wall { "True" } else { "False" });
    let _ = writeln!(s, "OUTPUT = '{OUTPUT}'");
    let _ = writeln!(s, "RI = {}\nRJ = {}", num(ri), num(rj));
    let _ = writeln!(
        s,
        "RHO_I = {}\nRHO_J = {}",
        num(mi.density_kg_m3),
        num(mj.density_kg_m3)
    );
    let _ = writeln!(
        s,
        "NU_I = {}\nNU_J = {}",
        num(mi.poisson_ratio),
        num(mj.poisson_ratio)
    );
    // Mindlin: kno = 4/3 E*√R* (Y §1c). Pick equal Young's moduli giving the case's k1:
    // E* = E/[(1 − νi²) + (1 − νj²)]  ⇒  E = (3 k1 / (4√R*))·[(1 − νi²) + (1 − νj²)].
    let r_star = case.pair().r_star;
    let k1 = m.param("kno").unwrap_or(0.0);
    let young = 3.0 * k1 / (4.0 * r_star.sqrt())
        * ((1.0 - mi.poisson_ratio.powi(2)) + (1.0 - mj.poisson_ratio.powi(2)));
    let _ = writeln!(s, "YOUNG_I = {}\nYOUNG_J = {}", num(young), num(young));
    let _ = writeln!(s, "BETAN = {}", num(m.param("betan").unwrap_or(0.0)));
    for name in ["k1", "kp", "kc", "PhiF", "G0"] {
        let v = m.param(name).unwrap_or(0.0);
        let _ = writeln!(s, "{} = {}", name.to_uppercase(), num(v));
    }
    let title = format!(
        "# dem-xcheck {HARNESS_VERSION} case {} sha256 {} | step time_s overlap_m force_n{}",
        case.name,
        case.sha256,
        if matches!(case.driver, Driver::Impact(_)) {
            " relative_velocity_m_s"
        } else {
            ""
        }
    );
    let _ = writeln!(s, "TITLE = {title:?}");
    let nout = match &case.driver {
        Driver::Path(p) => p.output_every,
        Driver::Impact(i) => i.output_every,
    };
    let expected_points = match &case.driver {
        Driver::Path(p) => {
            let segs = segments(p);
            let total: u64 = segs.iter().map(|g| g.steps).sum();
            let _ = writeln!(
                s,
                "DRIVER = 'path'\nDT = {}\nNOUT = {}\nNSTEPS = {total}\nV0 = 0.0",
                num(p.time_step_s),
                p.output_every
            );
            // Body 1 position: pp on +x (moves −x to load), wall case on −x (moves +x).
            let x1 = if wall {
                -(ri - p.waypoints_m[0])
            } else {
                ri + rj - p.waypoints_m[0]
            };
            let _ = writeln!(s, "X1 = {}", num(x1));
            let dir = if wall { 1.0 } else { -1.0 };
            let rows: Vec<String> = segs
                .iter()
                .map(|g| {
                    format!(
                        "({}, {}, {})",
                        g.first_step,
                        g.first_step + g.steps,
                        num(dir * g.sign * p.speed_m_s)
                    )
                })
                .collect();
            let _ = writeln!(s, "SCHED = [{}]", rows.join(", "));
            (total / p.output_every + 1) as usize
        }
        Driver::Impact(i) => {
            let n = crate::engine::impact_steps(case);
            let _ = writeln!(
                s,
                "DRIVER = 'impact'\nDT = {}\nNOUT = {}\nNSTEPS = {n}\nV0 = {}",
                num(i.time_step_s),
                i.output_every,
                num(i.normal_speed_m_s)
            );
            let x1 = if wall {
                -(ri + i.initial_gap_m)
            } else {
                ri + rj + i.initial_gap_m
            };
            let _ = writeln!(s, "X1 = {}\nSCHED = []", num(x1));
            (n / i.output_every + 1) as usize
        }
    };
    s.push_str(SCRIPT_BODY);
    Deck {
        engine: EngineKind::Yade,
        case: case.name.clone(),
        case_sha256: case.sha256.clone(),
        files: vec![("xcheck.py".to_string(), s)],
        output: OUTPUT.to_string(),
        args: ["-n", "-j1", "-x", "xcheck.py"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        expected_points,
        // ≈ 35 k steps/s with the per-step PyRunner (yade note §2), ×4 margin, plus start-up.
        timeout_s: 120 + expected_points as u64 * nout / 10_000,
    }
}
