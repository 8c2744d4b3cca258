//! Differential testing against an engine: random valid two-particle cases over
//! documented ranges (below), run on the engine and on the Rust law, compared
//! under the tolerance policy. A disagreement is shrunk (waypoints dropped while
//! it persists) and saved with its case file and deck; a known quirk is named
//! when one explains it.
//!
//! Ranges (SI): radius 1–3 mm; Young's modulus 2e6–5e7 Pa (`eepa`, `hertz`),
//! ν 0.2–0.4, ρ 1000–3000; EEPA λp 0–0.8, n = X = 1.5 with Δγ 0–40 J/m² and
//! f0 −5e-3–0 N, or n = X = 1 with k1 1e3–2e4 N/m, λp 0.2–0.8 and fixed k_adh
//! 0–k1; Luding k1 1e3–2e4 N/m, k2/k1 1.2–3, kc 0–k1, PhiF absent or 0.005–0.05;
//! contact sphere–sphere or sphere–wall. The path visits every branch: gap →
//! δ1 (loading) → 0.3–0.5 δ1 (unloading, adhesive) → 1.2–1.6 δ1 (reloading past
//! δ1) → gap, with δ1 = 0.5–3 % of R and 1000–3000 steps per δ1.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::case::{self, Case};
use crate::compare::{Check, check_engine};
use crate::engine::{EngineKind, mapping, run_case};
use crate::error::{Error, Result};

/// SplitMix64 (Steele, Lea & Flood 2014): a small, seedable PRNG.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    fn log_range(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.unit()).exp()
    }
    fn pick(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// One disagreement beyond the policy.
#[derive(Debug, Clone, Serialize)]
pub struct Disagreement {
    /// Case name.
    pub case: String,
    /// Saved (shrunk) case file.
    pub case_file: PathBuf,
    /// Saved deck directory.
    pub deck_dir: PathBuf,
    /// Failing rows.
    pub failures: Vec<Check>,
    /// A known quirk that explains it, if any.
    pub known_quirk: Option<String>,
}

/// Outcome of a fuzzing campaign.
#[derive(Debug, Clone, Serialize)]
pub struct FuzzReport {
    /// Engine.
    pub engine: EngineKind,
    /// Seed.
    pub seed: u64,
    /// Cases run on the engine.
    pub cases_run: usize,
    /// Disagreements.
    pub disagreements: Vec<Disagreement>,
}

fn material(r: &mut Rng, e_range: (f64, f64)) -> String {
    format!(
        "[materials.m]\nyoungs_modulus_pa = {:e}\npoisson_ratio = {:.3}\ndensity_kg_m3 = {:.1}\n",
        r.log_range(e_range.0, e_range.1),
        r.range(0.2, 0.4),
        r.range(1000.0, 3000.0)
    )
}

/// The law table (`[law.normal]` body) for `kind`, from the documented ranges.
fn law(r: &mut Rng, kind: EngineKind) -> String {
    let choice = match kind {
        EngineKind::Liggghts => [0, 0, 1, 2, 3][r.pick(5)],
        EngineKind::Yade => [1, 3, 4, 4][r.pick(4)],
    };
    match choice {
        0 => format!(
            "model = \"eepa\"\nvariant = \"liggghts\"\nlambda_p = {:.3}\nn = 1.5\nx = 1.5\nsurface_energy_j_m2 = {:.3}\nf0_n = {:e}\n",
            r.range(0.0, 0.8),
            r.range(0.0, 40.0),
            if r.pick(2) == 0 {
                0.0
            } else {
                -r.range(0.0, 5e-3)
            }
        ),
        1 => {
            let k1 = r.log_range(1e3, 2e4);
            format!(
                "model = \"eepa\"\nvariant = \"liggghts\"\nk1 = {k1:e}\nlambda_p = {:.3}\nn = 1.0\nx = 1.0\nk_adh = {:e}\n",
                r.range(0.2, 0.8),
                r.range(0.0, 1.0) * k1
            )
        }
        2 => "model = \"hertz\"\n".to_string(),
        3 => "model = \"eepa\"\nvariant = \"liggghts\"\nlambda_p = 0.0\nn = 1.5\nx = 1.5\n"
            .to_string(),
        _ => {
            let k1 = r.log_range(1e3, 2e4);
            let mut s = format!(
                "model = \"luding\"\nk1 = {k1:e}\nk2 = {:e}\nk_adh = {:e}\n",
                k1 * r.range(1.2, 3.0),
                k1 * r.range(0.0, 1.0)
            );
            if r.pick(2) == 0 {
                s.push_str(&format!("plasticity_depth = {:.4}\n", r.range(0.005, 0.05)));
            }
            s
        }
    }
}

/// Case TOML text of fuzz case `i` (deterministic in `seed`, `i`).
pub fn case_text(
    kind: EngineKind,
    seed: u64,
    i: usize,
    waypoints: Option<&[f64]>,
) -> (String, String) {
    let mut r = Rng(seed ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    let name = format!("fuzz_{}_{seed}_{i}", kind.name());
    let radius = r.range(1e-3, 3e-3);
    let wall = r.pick(2) == 0;
    let mat = material(&mut r, (2e6, 5e7));
    let law = law(&mut r, kind);
    let d1 = r.range(0.005, 0.03) * radius;
    let gap = 0.1 * d1;
    let default = [
        -gap,
        d1,
        r.range(0.3, 0.5) * d1,
        r.range(1.2, 1.6) * d1,
        -gap,
    ];
    let w = waypoints.unwrap_or(&default);
    let steps_per_d1 = r.range(1000.0, 3000.0);
    let dt = 1e-7;
    let speed = d1 / steps_per_d1 / dt;
    let body_j = if wall {
        "{ wall = true, material = \"m\" }".to_string()
    } else {
        format!("{{ radius_m = {radius:e}, material = \"m\" }}")
    };
    let wps: Vec<String> = w.iter().map(|x| format!("{x:e}")).collect();
    let text = format!(
        "# Generated by engine::fuzz (seed {seed}, case {i}).\n[case]\nname = \"{name}\"\ndescription = \"differential fuzz case\"\n\n{mat}\n[bodies]\ni = {{ radius_m = {radius:e}, material = \"m\" }}\nj = {body_j}\n\n[law.normal]\n{law}\n[driver]\nkind = \"path\"\nwaypoints_m = [{}]\nspeed_m_s = {speed:e}\ntime_step_s = {dt:e}\noutput_every = 10\n",
        wps.join(", ")
    );
    (name, text)
}

/// Writes and validates a case text; halves the time step (keeping the step size)
/// until it passes the stability check.
fn materialise(dir: &Path, name: &str, text: &str) -> Result<Case> {
    let mut text = text.to_string();
    for _ in 0..12 {
        let file = dir.join(format!("{name}.toml"));
        crate::io::write_atomic(&file, text.as_bytes())?;
        match case::load(&file) {
            Ok(c) => return Ok(c),
            Err(e) if e.to_string().contains("stability limit") => {
                let (dt, v) = extract(&text);
                text = text
                    .replace(
                        &format!("time_step_s = {dt:e}"),
                        &format!("time_step_s = {:e}", dt / 2.0),
                    )
                    .replace(
                        &format!("speed_m_s = {v:e}"),
                        &format!("speed_m_s = {:e}", v * 2.0),
                    );
            }
            Err(e) => return Err(e.into()),
        }
    }
    Err(Error::Invalid(format!("{name}: no stable time step found")))
}

fn extract(text: &str) -> (f64, f64) {
    let get = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or(f64::NAN)
    };
    (get("time_step_s = "), get("speed_m_s = "))
}

/// A known quirk that explains failing rows, if any.
pub fn known_quirk(case: &Case, kind: EngineKind, failures: &[Check]) -> Option<String> {
    use crate::contact::NormalLaw;
    let only_touching = failures.iter().all(|r| r.quantity.contains("separation"));
    match (kind, case.law.normal) {
        (EngineKind::Liggghts, NormalLaw::Eepa(e)) if e.f0_n != 0.0 && only_touching => {
            Some("LIGGGHTS decides contact from rsq < radsum² (L §4): f0 is not applied at exact touching".into())
        }
        (EngineKind::Yade, NormalLaw::Luding(_)) if case.pair().is_wall() => {
            Some("YADE Luding at a wall: a* = 0, the first contact step is 0/0 (Y §4 G1)".into())
        }
        (EngineKind::Yade, NormalLaw::Luding(l)) if l.plasticity_depth.is_some() => {
            Some("YADE Luding native: k2 from the previous step's δmax (Y §1a step 1)".into())
        }
        _ => None,
    }
}

fn failing(case: &Case, kind: EngineKind, dir: &Path) -> Result<Vec<Check>> {
    let run = run_case(kind, case, dir)?;
    Ok(check_engine(case, kind, &run.output.curve, run.restitution)
        .into_iter()
        .filter(|r| !r.pass)
        .collect())
}

/// Runs `n_cases` random cases on `kind` (seeded) and reports disagreements
/// beyond the policy, each saved under `out_dir/disagreements/<case>/` with its
/// shrunk case file and deck. Engine failures (crash, NaN, early stop) are errors.
pub fn fuzz_engines(
    kind: EngineKind,
    n_cases: usize,
    seed: u64,
    out_dir: &Path,
) -> Result<FuzzReport> {
    let work = out_dir.join("work");
    let cases_dir = out_dir.join("cases");
    let mut report = FuzzReport {
        engine: kind,
        seed,
        cases_run: 0,
        disagreements: vec![],
    };
    let mut i = 0;
    while report.cases_run < n_cases && i < 20 * n_cases + 20 {
        let (name, text) = case_text(kind, seed, i, None);
        i += 1;
        let case = materialise(&cases_dir, &name, &text)?;
        if mapping(kind, &case).is_err() {
            continue;
        }
        report.cases_run += 1;
        let mut fails = failing(&case, kind, &work)?;
        if fails.is_empty() {
            continue;
        }
        // Shrink: drop interior waypoints while the disagreement persists.
        let crate::case::Driver::Path(p) = &case.driver else {
            unreachable!("fuzz cases use the path driver")
        };
        let mut w = p.waypoints_m.clone();
        let mut best = case.clone();
        let mut k = 1;
        while k + 1 < w.len() && w.len() > 3 {
            let mut trial = w.clone();
            trial.remove(k);
            let (_, t) = case_text(kind, seed, i - 1, Some(&trial));
            match materialise(&cases_dir, &format!("{name}_shrink"), &t)
                .and_then(|c| Ok((failing(&c, kind, &work)?, c)))
            {
                Ok((f, c)) if !f.is_empty() && c.name == case.name => {
                    w = trial;
                    fails = f;
                    best = c;
                }
                _ => k += 1,
            }
        }
        let dest = out_dir.join("disagreements").join(&name);
        let (_, text) = case_text(kind, seed, i - 1, Some(&w));
        let case_file = dest.join(format!("{name}.toml"));
        crate::io::write_atomic(&case_file, text.as_bytes())?;
        let deck = crate::engine::deck(kind, &best)?;
        let deck_dir = dest.join("deck");
        deck.write(&deck_dir)?;
        let rows: Vec<String> = fails.iter().map(|r| r.line()).collect();
        crate::io::write_atomic(
            &dest.join("failures.txt"),
            (rows.join("\n") + "\n").as_bytes(),
        )?;
        let known_quirk = known_quirk(&best, kind, &fails);
        report.disagreements.push(Disagreement {
            case: name,
            case_file,
            deck_dir,
            failures: fails,
            known_quirk,
        });
    }
    let json =
        serde_json::to_string_pretty(&report).map_err(|e| Error::Invalid(e.to_string()))? + "\n";
    crate::io::write_atomic(&out_dir.join("fuzz-report.json"), json.as_bytes())?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Branch;

    #[test]
    fn generated_cases_are_valid_and_visit_every_branch() {
        let dir = tempfile::tempdir().unwrap();
        let mut seen_wall = false;
        let mut seen_pair = false;
        for kind in EngineKind::ALL {
            for i in 0..12 {
                let (name, text) = case_text(kind, 7, i, None);
                let case = materialise(dir.path(), &name, &text).unwrap();
                seen_wall |= case.pair().is_wall();
                seen_pair |= !case.pair().is_wall();
                let run = crate::pair::run(&case);
                let has = |b: Branch| run.samples.iter().any(|s| s.branch == b);
                assert!(has(Branch::Separated), "{name}\n{text}");
                // YADE G1: a native Luding wall contact is an elastic kp spring (no loading branch).
                let g1 = matches!(case.law.normal, crate::contact::NormalLaw::Luding(l) if l.plasticity_depth.is_some())
                    && case.pair().is_wall();
                if g1 {
                    continue;
                }
                assert!(has(Branch::Loading), "{name}\n{text}");
                let k = case.law.normal.constants(&case.pair());
                // Elastic laws (λp = 0) stay on the loading curve; plastic ones visit all k2 branches.
                if k.k2 > k.k1 * (1.0 + 1e-9) {
                    assert!(
                        has(Branch::Unloading) && has(Branch::Reloading),
                        "{name}: no k2 branch\n{text}"
                    );
                }
            }
        }
        assert!(seen_wall && seen_pair);
    }

    #[test]
    fn case_text_is_deterministic() {
        assert_eq!(
            case_text(EngineKind::Yade, 3, 5, None),
            case_text(EngineKind::Yade, 3, 5, None)
        );
        assert_ne!(
            case_text(EngineKind::Yade, 3, 5, None).1,
            case_text(EngineKind::Yade, 4, 5, None).1
        );
    }
}
