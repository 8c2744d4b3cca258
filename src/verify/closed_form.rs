//! Closed forms, restated here from the literature and independent of the law
//! code in `contact::normal`, so that a check compares two derivations.
//!
//! Sources: Hertz theory and Chung & Ooi (2011, Granular Matter 13:643) for
//! impacts; Thakur et al. (2014) and Morrissey (2013) for EEPA; the LIGGGHTS note
//! §1.4 for the `liggghts` variant; Luding (2008) / YADE note §1b for Luding.

use std::f64::consts::PI;

use crate::case::{Case, Driver, Expect};
use crate::contact::NormalLaw;
use crate::contact::normal::{Adhesion, ContactRadius, EepaVariant, Stiffness};
use crate::pair::Sample;

type R = Result<f64, String>;

/// The EEPA-like description of any normal law: f = f0 + k1 δⁿ on loading.
struct Law {
    k1: f64,
    k2: f64,
    n: f64,
    x: f64,
    f0: f64,
    lambda_p: f64,
}

fn law(case: &Case) -> Law {
    let p = case.pair();
    match case.law.normal {
        NormalLaw::Eepa(e) => {
            let k1 = match (e.k1, e.variant) {
                (Stiffness::Given(k), _) => k,
                // LIGGGHTS note §1.2: 2E*R* for n = 1, (4/3)E*√R* otherwise.
                (Stiffness::FromModulus, EepaVariant::Liggghts) if e.n == 1.0 => {
                    2.0 * p.e_star * p.r_star
                }
                (Stiffness::FromModulus, EepaVariant::Liggghts) => {
                    4.0 / 3.0 * p.e_star * p.r_star.sqrt()
                }
                // LAMMPS epa_nonlinear / Morrissey: (4/3)E* R*^(2−n).
                (Stiffness::FromModulus, EepaVariant::Thakur) => {
                    4.0 / 3.0 * p.e_star * p.r_star.powf(2.0 - e.n)
                }
            };
            Law {
                k1,
                k2: k1 / (1.0 - e.lambda_p),
                n: e.n,
                x: e.x,
                f0: e.f0_n,
                lambda_p: e.lambda_p,
            }
        }
        NormalLaw::Hertz(h) => {
            let k1 = match h.k1 {
                Stiffness::Given(k) => k,
                Stiffness::FromModulus => 4.0 / 3.0 * p.e_star * p.r_star.sqrt(),
            };
            Law {
                k1,
                k2: k1,
                n: 1.5,
                x: 1.0,
                f0: 0.0,
                lambda_p: 0.0,
            }
        }
        NormalLaw::Luding(l) => Law {
            k1: l.k1,
            k2: l.k2,
            n: 1.0,
            x: 1.0,
            f0: 0.0,
            lambda_p: 1.0 - l.k1 / l.k2,
        },
        NormalLaw::Linear(l) => Law {
            k1: l.k,
            k2: l.k,
            n: 1.0,
            x: 1.0,
            f0: 0.0,
            lambda_p: 0.0,
        },
    }
}

/// Largest prescribed overlap up to the end of segment `seg` (all when `None`).
fn max_overlap(case: &Case, seg: Option<usize>) -> R {
    match &case.driver {
        Driver::Path(p) => {
            let end = seg
                .map(|k| k + 2)
                .unwrap_or(p.waypoints_m.len())
                .min(p.waypoints_m.len());
            Ok(p.waypoints_m[..end]
                .iter()
                .cloned()
                .fold(f64::MIN, f64::max))
        }
        Driver::Impact(_) => Err("this closed form needs a path driver".into()),
    }
}

/// Pull-off force magnitude f_min = (3/2)πΔγa (Morrissey 2013) with the contact
/// radius at δp, and (total pull-off force, its overlap, k_adh) on first unloading.
fn pull_off(case: &Case, dp: f64) -> Result<(f64, f64, f64), String> {
    let NormalLaw::Eepa(e) = case.law.normal else {
        return Err("pull-off closed forms need an EEPA law".into());
    };
    let l = law(case);
    let p = case.pair();
    let dgamma = match e.adhesion {
        Adhesion::SurfaceEnergy(g) => g,
        Adhesion::Fixed(k_adh) => {
            // Fixed k_adh: the k2 line k2(δⁿ − δpⁿ) meets −k_adh δ^X; for n = X = 1,
            // δ_min = k2 δp/(k2 + k_adh) (Luding 2008).
            if l.n != 1.0 || l.x != 1.0 {
                return Err("fixed-k_adh pull-off closed form needs n = X = 1".into());
            }
            let d_min = l.k2 * dp / (l.k2 + k_adh);
            return Ok((l.f0 - k_adh * d_min, d_min, k_adh));
        }
    };
    let a = match (e.variant, e.contact_radius, p.radius_j) {
        (EepaVariant::Liggghts, _, None) => 0.0, // LIGGGHTS: no Δγ adhesion at walls (note §1.9)
        (_, ContactRadius::Hertz, _) => (p.r_star * dp).sqrt(),
        (_, ContactRadius::Geometric, None) => (2.0 * p.radius_i * dp - dp * dp).sqrt(),
        (_, ContactRadius::Geometric, Some(rj)) => {
            // Intersection circle of spheres with centres Ri + Rj − δp apart.
            let (ri, d) = (p.radius_i, p.radius_i + rj - dp);
            let s = (d * d - rj * rj + ri * ri) / (2.0 * d);
            (ri * ri - s * s).sqrt()
        }
    };
    let f_min = 1.5 * PI * dgamma * a;
    let dpn = dp.powf(l.n);
    Ok(match e.variant {
        EepaVariant::Liggghts => {
            // f0 is added after the branch choice; the cap ½k2δpⁿ with δ_min = δp/2.
            let (f_min, d_min) = if f_min > 0.5 * l.k2 * dpn {
                (0.5 * l.k2 * dpn, 0.5 * dp)
            } else {
                (f_min, (dpn - f_min / l.k2).powf(1.0 / l.n))
            };
            let k_adh = if d_min > 0.0 {
                f_min / d_min.powf(l.x)
            } else {
                0.0
            };
            (l.f0 - f_min, d_min, k_adh)
        }
        EepaVariant::Thakur => {
            // The total force reaches f_min = −(3/2)πΔγa, f0 included.
            let d_min = (dpn - (f_min + l.f0) / l.k2).powf(1.0 / l.n);
            (-f_min, d_min, (l.f0 + f_min) / d_min.powf(l.x))
        }
    })
}

fn impact_speed(case: &Case) -> Result<(f64, f64), String> {
    match &case.driver {
        Driver::Impact(i) => Ok((i.normal_speed_m_s, i.tangential_speed_m_s)),
        Driver::Path(_) => Err("this closed form needs an impact driver".into()),
    }
}

/// Evaluates a named scalar closed form.
pub fn evaluate(name: &str, case: &Case, e: &Expect) -> R {
    let l = law(case);
    let p = case.pair();
    let dp_of = |seg| -> R { Ok(l.lambda_p.powf(1.0 / l.n) * max_overlap(case, seg)?) };
    match name {
        "eepa_peak_force" => Ok(l.f0 + l.k1 * max_overlap(case, e.segment)?.powf(l.n)),
        "eepa_plastic_overlap" => dp_of(e.segment),
        // W = ∫0^δm k1 δⁿ dδ.
        "eepa_loading_work" => {
            Ok(l.k1 * max_overlap(case, e.segment)?.powf(l.n + 1.0) / (l.n + 1.0))
        }
        // W = ∫δp^δm k2(δⁿ − δpⁿ) dδ.
        "eepa_recovered_work" => {
            let (dm, dp) = (max_overlap(case, e.segment)?, dp_of(e.segment)?);
            Ok(l.k2
                * ((dm.powf(l.n + 1.0) - dp.powf(l.n + 1.0)) / (l.n + 1.0)
                    - dp.powf(l.n) * (dm - dp)))
        }
        "eepa_pull_off_force" => Ok(pull_off(case, dp_of(e.segment)?)?.0),
        "eepa_pull_off_overlap" => Ok(pull_off(case, dp_of(e.segment)?)?.1),
        "eepa_k_adh" => Ok(pull_off(case, dp_of(e.segment)?)?.2),
        // Reload from the adhesive branch at the turning overlap δt (end of the
        // previous segment): δp_newⁿ = δtⁿ + (k_adh/k2)δt^X (Thakur 2014 §2.2).
        "eepa_reload_plastic_overlap" => {
            let k = e.segment.ok_or("needs the reload segment")?;
            let Driver::Path(path) = &case.driver else {
                return Err("needs a path".into());
            };
            let dt = path.waypoints_m[k];
            let (_, _, k_adh) = pull_off(
                case,
                dp_of(Some(
                    k.checked_sub(2)
                        .ok_or("needs a loading and an unloading segment first")?,
                ))?,
            )?;
            Ok((dt.powf(l.n) + k_adh / l.k2 * dt.powf(l.x)).powf(1.0 / l.n))
        }
        // Chung & Ooi (2011) / Hertz: δmax = (15 m* v²/(16 E* √R*))^(2/5).
        "hertz_peak_overlap" => {
            let v = impact_speed(case)?.0;
            Ok((15.0 * p.m_star * v * v / (16.0 * p.e_star * p.r_star.sqrt())).powf(0.4))
        }
        "hertz_peak_force" => {
            let v = impact_speed(case)?.0;
            let dm = (15.0 * p.m_star * v * v / (16.0 * p.e_star * p.r_star.sqrt())).powf(0.4);
            Ok(4.0 / 3.0 * p.e_star * p.r_star.sqrt() * dm.powf(1.5))
        }
        // t_c = 2.868 (m*²/(R* E*² v))^(1/5) (Johnson 1985, §11.4).
        "hertz_contact_time" => {
            let v = impact_speed(case)?.0;
            Ok(2.868 * (p.m_star * p.m_star / (p.r_star * p.e_star * p.e_star * v)).powf(0.2))
        }
        "input_restitution" => Ok(case.law.damping.restitution),
        // Undamped EEPA without adhesion: e² = W_recovered/W_loading, a function of λp and n only.
        "plastic_restitution" => {
            let lam = l.lambda_p.powf(1.0 / l.n);
            let w_rec =
                l.k2 * ((1.0 - lam.powf(l.n + 1.0)) / (l.n + 1.0) - lam.powf(l.n) * (1.0 - lam));
            Ok((w_rec * (l.n + 1.0) / l.k1).sqrt())
        }
        // Gross sliding against a wall (Chung & Ooi 2011 §3.4): Δv_t = μ(1+e)v_n,
        // ω' = −(5/2)μ(1+e)v_n/R for v_t along +y (spin about −z).
        "oblique_sliding_tangential_velocity" => {
            let (vn, vt) = impact_speed(case)?;
            Ok(vt - case.law.tangential.friction * (1.0 + case.law.damping.restitution) * vn)
        }
        "oblique_sliding_angular_velocity" => {
            let (vn, _) = impact_speed(case)?;
            Ok(
                -2.5 * case.law.tangential.friction * (1.0 + case.law.damping.restitution) * vn
                    / p.radius_i,
            )
        }
        // Luding (2008): δ_min = λp k2 δmax/(k2 + k_c), f_min = −k_c δ_min (yade note §1b).
        "luding_pull_off_force" | "luding_pull_off_overlap" => {
            let NormalLaw::Luding(lu) = case.law.normal else {
                return Err("needs the luding law".into());
            };
            let d_min = l.lambda_p * lu.k2 * max_overlap(case, e.segment)? / (lu.k2 + lu.k_adh);
            Ok(if name == "luding_pull_off_force" {
                -lu.k_adh * d_min
            } else {
                d_min
            })
        }
        other => Err(format!("unknown closed form \"{other}\"")),
    }
}

/// Max |F − F_cf(δ)| / max|F_cf| over `pts` for a named closed-form curve.
pub fn curve_deviation(name: &str, case: &Case, pts: &[&Sample]) -> R {
    if pts.is_empty() {
        return Err(format!("no samples to compare with {name}"));
    }
    let l = law(case);
    let p = case.pair();
    let f: Box<dyn Fn(f64) -> f64> = match name {
        "virgin_loading" => Box::new(move |d: f64| l.f0 + l.k1 * d.powf(l.n)),
        "hertz" => Box::new(move |d: f64| 4.0 / 3.0 * p.e_star * p.r_star.sqrt() * d.powf(1.5)),
        "first_unloading" => {
            let dp = l.lambda_p.powf(1.0 / l.n) * max_overlap(case, Some(0))?;
            Box::new(move |d: f64| l.f0 + l.k2 * (d.powf(l.n) - dp.powf(l.n)))
        }
        "first_adhesive" => {
            let dp = l.lambda_p.powf(1.0 / l.n) * max_overlap(case, Some(0))?;
            let k_adh = pull_off(case, dp)?.2;
            let f0 = match case.law.normal {
                NormalLaw::Eepa(e) => e.f0_n,
                _ => 0.0,
            };
            Box::new(move |d: f64| f0 - k_adh * d.powf(l.x))
        }
        other => return Err(format!("unknown closed-form curve \"{other}\"")),
    };
    let scale = pts.iter().map(|s| f(s.overlap_m).abs()).fold(0.0, f64::max);
    let dev = pts
        .iter()
        .map(|s| (s.force_n - f(s.overlap_m)).abs())
        .fold(0.0, f64::max);
    Ok(if scale > 0.0 { dev / scale } else { dev })
}
