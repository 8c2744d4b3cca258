//! The observables the bulk decks write, and the metrics computed from them. Both
//! engines write the same whitespace-separated lines (SI units), LIGGGHTS through
//! `print` into its log, YADE into `bulk.out`; every other line is ignored:
//!
//! ```text
//! XCHECK SETTLED <time_s> <atoms> <rms_speed_m_s> <coordination> <top_m> <z_cm_m>
//! XCHECK CURVE <time_s> <platen_z_m> <platen_force_n> <phase>     (1 loading, 2 unloading)
//! XCHECK DONE <left|stroke>
//! ```
//!
//! A YADE compression of rigid clumps also writes `XCHECK CLUMPS <count> <mass_kg>`
//! (the clumps built and their total mass; not a metric).
//!
//! The repose decks write `XCHECK SETTLED` (as above), `XCHECK RELEASED <time_s>`,
//! `XCHECK DONE <rested|timeout> <time_since_release_s>`, and the final bed in
//! `final.particles`: a LAMMPS `dump custom` snapshot (LIGGGHTS writes it with `dump`,
//! YADE writes the same section); only the section that starts with the line
//! `ITEM: ATOMS x y z radius vx vy vz mass` is read (columns found by name, in any
//! order; m, m, m/s, kg), one sphere a line, until the next `ITEM:` line or the end.
//! The heap is read from it by `protocol::repose::read_heap`, the native reading.
//!
//! The metrics follow the native protocol (`protocol::compression`): h0 is the platen
//! height where the force first reaches the seating force, h1 where it first returns to
//! zero while unloading (both linearly interpolated between the two samples around the
//! crossing), ε = (h0 − h1)/h0 (the paper's Eq. 1), peak stress = max F / A, solid
//! fraction = particle volume / (A·h0), coordination = 2·(sphere–sphere contacts)/N
//! after settling.

use std::collections::BTreeMap;

use crate::protocol::config::Seating;

/// Metrics and the loading curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed {
    /// Metrics by name.
    pub metrics: BTreeMap<String, f64>,
    /// Loading curve (strain, stress).
    pub curve: Vec<(f64, f64)>,
}

/// One `CURVE` sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time [s].
    pub time_s: f64,
    /// Platen height [m].
    pub z_m: f64,
    /// Platen force [N], positive when the bed pushes the platen up.
    pub force_n: f64,
    /// 1 loading, 2 unloading.
    pub phase: u8,
}

/// The settled state line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    /// Simulated settling time [s].
    pub time_s: f64,
    /// Particles left.
    pub atoms: f64,
    /// RMS speed [m/s].
    pub rms_m_s: f64,
    /// Coordination number.
    pub coordination: f64,
    /// Highest sphere top [m].
    pub top_m: f64,
    /// Centre of mass height [m].
    pub z_cm_m: f64,
}

/// Every `XCHECK` line parsed; errors name the line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Output {
    /// SETTLED line.
    pub settled: Option<Settled>,
    /// CURVE lines.
    pub curve: Vec<Sample>,
    /// DONE reason.
    pub done: Option<String>,
}

fn nums(w: &[&str], n: usize, line: usize) -> Result<Vec<f64>, String> {
    if w.len() < n {
        return Err(format!("line {line}: expected {n} values, got {}", w.len()));
    }
    w[..n]
        .iter()
        .map(|t| {
            let v: f64 = t
                .parse()
                .map_err(|_| format!("line {line}: `{t}` is not a number"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!(
                    "line {line}: non-finite value `{t}` (the run went unstable)"
                ))
            }
        })
        .collect()
}

/// Parses the `XCHECK` lines of an engine output (never panics).
pub fn parse(text: &str) -> Result<Output, String> {
    let mut o = Output::default();
    for (k, l) in text.lines().enumerate() {
        let line = k + 1;
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.first() != Some(&"XCHECK") || w.len() < 2 {
            continue;
        }
        match w[1] {
            "SETTLED" => {
                let v = nums(&w[2..], 6, line)?;
                o.settled = Some(Settled {
                    time_s: v[0],
                    atoms: v[1],
                    rms_m_s: v[2],
                    coordination: v[3],
                    top_m: v[4],
                    z_cm_m: v[5],
                });
            }
            "CURVE" => {
                let v = nums(&w[2..], 4, line)?;
                o.curve.push(Sample {
                    time_s: v[0],
                    z_m: v[1],
                    force_n: v[2],
                    phase: v[3] as u8,
                });
            }
            "DONE" => o.done = Some(w.get(2).unwrap_or(&"").to_string()),
            _ => {}
        }
    }
    Ok(o)
}

/// Height where `f(sample)` crosses `level` between samples a and b (linear).
fn cross(a: &Sample, b: &Sample, level: f64) -> f64 {
    if b.force_n == a.force_n {
        return b.z_m;
    }
    let s = ((level - a.force_n) / (b.force_n - a.force_n)).clamp(0.0, 1.0);
    a.z_m + s * (b.z_m - a.z_m)
}

/// Keeps at most `n` evenly spaced points (first and last kept).
pub fn decimate(c: &[(f64, f64)], n: usize) -> Vec<(f64, f64)> {
    if c.len() <= n || n < 2 {
        return c.to_vec();
    }
    (0..n).map(|k| c[k * (c.len() - 1) / (n - 1)]).collect()
}

/// Metrics of a settle output: `XCHECK SETTLE <z_cm_m> <coordination> <atoms>`.
pub fn settle_metrics(text: &str) -> Result<BTreeMap<String, f64>, String> {
    for (k, l) in text.lines().enumerate() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.len() >= 2 && w[0] == "XCHECK" && w[1] == "SETTLE" {
            let v = nums(&w[2..], 3, k + 1)?;
            let mut m = BTreeMap::new();
            m.insert("z_cm_m".into(), v[0]);
            m.insert("coordination".into(), v[1]);
            return Ok(m);
        }
    }
    Err("no `XCHECK SETTLE` line: the run stopped early".into())
}

/// The final bed of a repose run (`final.particles`), in SI units.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FinalBed {
    /// Centres [m].
    pub position: Vec<glam::DVec3>,
    /// Radii [m].
    pub radius: Vec<f64>,
    /// Velocities [m/s].
    pub velocity: Vec<glam::DVec3>,
    /// Masses [kg].
    pub mass: Vec<f64>,
}

impl FinalBed {
    /// The bed as the native heap reading takes it.
    pub fn bed(&self) -> crate::protocol::repose::Bed<'_> {
        crate::protocol::repose::Bed {
            position: &self.position,
            radius: &self.radius,
            velocity: &self.velocity,
            mass: &self.mass,
        }
    }
}

/// Columns `final.particles` must have.
pub const FINAL_COLUMNS: [&str; 8] = ["x", "y", "z", "radius", "vx", "vy", "vz", "mass"];

/// Parses `final.particles` (never panics; errors name the line).
pub fn final_bed(text: &str) -> Result<FinalBed, String> {
    let mut lines = text.lines().enumerate();
    let header = lines
        .by_ref()
        .find(|(_, l)| l.starts_with("ITEM: ATOMS"))
        .ok_or("no `ITEM: ATOMS` line: the run stopped before the final bed was written")?;
    let names: Vec<&str> = header.1.split_whitespace().skip(2).collect();
    let col = |c: &str| {
        names.iter().position(|n| *n == c).ok_or_else(|| {
            format!(
                "line {}: column `{c}` missing (need {})",
                header.0 + 1,
                FINAL_COLUMNS.join(" ")
            )
        })
    };
    let idx: Vec<usize> = FINAL_COLUMNS
        .iter()
        .map(|c| col(c))
        .collect::<Result<_, _>>()?;
    let mut b = FinalBed::default();
    for (k, l) in lines {
        if l.starts_with("ITEM:") {
            break;
        }
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.is_empty() {
            continue;
        }
        let v = nums(&w, names.len(), k + 1)?;
        let at = |c: usize| v[idx[c]];
        b.position.push(glam::DVec3::new(at(0), at(1), at(2)));
        b.radius.push(at(3));
        b.velocity.push(glam::DVec3::new(at(4), at(5), at(6)));
        b.mass.push(at(7));
    }
    if b.radius.is_empty() {
        return Err("`final.particles` has no spheres".into());
    }
    Ok(b)
}

/// Metrics of a repose run from its heap reading: `angle_of_repose_deg` (mean over the
/// azimuths), `angle_azimuth_sd_deg` (their spread), `heap_height_m`, and for the funnel
/// `discharged_mass_kg` and `discharged_fraction` (by count). An error when no azimuth
/// had a flank to fit, except for a jammed funnel, whose metrics are then the discharge
/// and the heap height only.
pub fn repose_metrics(
    h: &crate::protocol::repose::HeapReading,
    funnel: bool,
) -> Result<BTreeMap<String, f64>, String> {
    let mut m = BTreeMap::new();
    if funnel {
        // A jammed funnel (a stable arch: a few spheres below the outlet) has no heap
        // to read; what it has is its discharged mass and fraction.
        m.insert("discharged_mass_kg".into(), h.discharged_mass_kg);
        m.insert("discharged_fraction".into(), h.discharged_fraction);
        if !h.angle_deg.is_finite() {
            if h.height_m.is_finite() {
                m.insert("heap_height_m".into(), h.height_m);
            }
            return Ok(m);
        }
    } else if !h.angle_deg.is_finite() {
        return Err(format!(
            "no azimuth has a heap flank of 2 or more radial bins (heap height {:.4} m): the heap is too small to read",
            h.height_m
        ));
    }
    m.insert("angle_of_repose_deg".into(), h.angle_deg);
    m.insert("angle_azimuth_sd_deg".into(), h.angle_sd_deg);
    m.insert("heap_height_m".into(), h.height_m);
    Ok(m)
}

/// The last sample at which the force rises through `seating` before it first
/// reaches `target` (the sustained seating of `CompressionConfig::seating`).
fn last_rise(c: &[Sample], seating: f64, target: f64) -> Option<usize> {
    let end = c
        .iter()
        .position(|p| p.force_n >= target)
        .unwrap_or(c.len());
    (1..=end.min(c.len().saturating_sub(1)))
        .rev()
        .find(|&k| c[k - 1].force_n < seating && c[k].force_n >= seating)
}

/// Metrics of a compression output.
pub fn compression_metrics(
    text: &str,
    g: &super::CompressionGeometry,
    particle_volume_m3: f64,
) -> Result<Parsed, String> {
    let o = parse(text)?;
    let s = o
        .settled
        .ok_or("no `XCHECK SETTLED` line: the run stopped before the bed settled")?;
    if o.done.is_none() {
        return Err(format!(
            "no `XCHECK DONE` line: the output stops early after {} curve samples",
            o.curve.len()
        ));
    }
    let c = &o.curve;
    let k0 = c
        .iter()
        .position(|p| p.force_n >= g.seating_n)
        .ok_or_else(|| {
            format!(
                "the platen never reached the seating force {:.4} N ({} samples)",
                g.seating_n,
                c.len()
            )
        })?;
    let k0 = match g.seating {
        Seating::First => k0,
        Seating::Sustained => last_rise(c, g.seating_n, g.target_n).unwrap_or(k0),
    };
    let h0 = if k0 == 0 {
        c[0].z_m
    } else {
        cross(&c[k0 - 1], &c[k0], g.seating_n)
    };
    let k1 = c
        .iter()
        .enumerate()
        .position(|(i, p)| i > k0 && p.phase == 2 && p.force_n <= 0.0)
        .ok_or_else(|| {
            format!(
                "the platen never left the sample (DONE {:?}, last force {:.4} N)",
                o.done,
                c.last().map(|p| p.force_n).unwrap_or(f64::NAN)
            )
        })?;
    let h1 = cross(&c[k1 - 1], &c[k1], 0.0);
    let peak = c
        .iter()
        .map(|p| p.force_n)
        .fold(f64::NEG_INFINITY, f64::max);
    if peak < g.target_n {
        return Err(format!(
            "peak force {peak:.4} N is below the target {:.4} N",
            g.target_n
        ));
    }
    let mut metrics = BTreeMap::new();
    metrics.insert("axial_strain".into(), (h0 - h1) / h0);
    metrics.insert("peak_stress_pa".into(), peak / g.area_m2);
    metrics.insert(
        "solid_fraction".into(),
        particle_volume_m3 / (g.area_m2 * h0),
    );
    metrics.insert("coordination".into(), s.coordination);
    let loading: Vec<(f64, f64)> = c[k0..]
        .iter()
        .take_while(|p| p.phase == 1)
        .map(|p| ((h0 - p.z_m) / h0, p.force_n / g.area_m2))
        .collect();
    Ok(Parsed {
        metrics,
        curve: decimate(&loading, 60),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom() -> super::super::CompressionGeometry {
        super::super::CompressionGeometry {
            radius_m: 0.01,
            height_m: 0.05,
            area_m2: 1e-4,
            seating_n: 0.05,
            target_n: 1.0,
            seating: Seating::First,
        }
    }

    const GOOD: &str = "\
print \"XCHECK SETTLED ${t}\"
XCHECK SETTLED 0.3 100 0.004 4.5 0.021 0.01
XCHECK CURVE 0.0 0.022 0.0 1
XCHECK CURVE 0.1 0.020 0.0 1
XCHECK CURVE 0.2 0.019 0.1 1
XCHECK CURVE 0.3 0.018 1.2 1
XCHECK CURVE 0.4 0.0185 0.4 2
XCHECK CURVE 0.5 0.0190 -0.2 2
XCHECK DONE left
";

    #[test]
    fn metrics_by_hand() {
        let p = compression_metrics(GOOD, &geom(), 1e-6).unwrap();
        // h0: seating 0.05 N between (0.020, 0.0) and (0.019, 0.1): z = 0.0195.
        // h1: zero between (0.0185, 0.4) and (0.0190, −0.2): z = 0.0185 + 2/3·0.0005.
        let h0 = 0.0195;
        let h1 = 0.0185 + 0.0005 * 0.4 / 0.6;
        assert!((p.metrics["axial_strain"] - (h0 - h1) / h0).abs() < 1e-12);
        assert!((p.metrics["peak_stress_pa"] - 1.2e4).abs() < 1e-9);
        assert!((p.metrics["solid_fraction"] - 1e-6 / (1e-4 * h0)).abs() < 1e-12);
        assert_eq!(p.metrics["coordination"], 4.5);
        assert_eq!(p.curve.len(), 2);
    }

    /// A spike at the platen's first touch (0.08 N at z = 0.021, back to 0.01 N):
    /// the first crossing sits on the spike, the sustained one on the final rise.
    #[test]
    fn sustained_seating_skips_the_impact_spike() {
        let spiked = GOOD.replace(
            "XCHECK CURVE 0.1 0.020 0.0 1",
            "XCHECK CURVE 0.05 0.021 0.08 1\nXCHECK CURVE 0.1 0.020 0.01 1",
        );
        let (h1, strain) = (0.0185 + 0.0005 * 0.4 / 0.6, |h0: f64, h1: f64| {
            (h0 - h1) / h0
        });
        let first = compression_metrics(&spiked, &geom(), 1e-6).unwrap();
        // First: 0.05 N between (0.022, 0.0) and (0.021, 0.08): z = 0.022 − 0.05/0.08 mm.
        let h0 = 0.022 - 0.001 * 0.05 / 0.08;
        assert!((first.metrics["axial_strain"] - strain(h0, h1)).abs() < 1e-12);
        let g = super::super::CompressionGeometry {
            seating: Seating::Sustained,
            ..geom()
        };
        let sustained = compression_metrics(&spiked, &g, 1e-6).unwrap();
        // Sustained: between (0.020, 0.01) and (0.019, 0.1): z = 0.020 − 0.04/0.09 mm.
        let h0 = 0.020 - 0.001 * 0.04 / 0.09;
        assert!((sustained.metrics["axial_strain"] - strain(h0, h1)).abs() < 1e-12);
        // Without a spike both rules read the same h0.
        let plain = compression_metrics(GOOD, &g, 1e-6).unwrap();
        assert_eq!(
            plain.metrics,
            compression_metrics(GOOD, &geom(), 1e-6).unwrap().metrics
        );
    }

    #[test]
    fn final_bed_reads_columns_by_name() {
        let text = "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n2\nITEM: ATOMS y x z radius vx vy vz mass\n\
                    2e-3 1e-3 3e-3 1.5e-3 0 0 -1e-2 1.8e-5\n0 0 1e-3 2.5e-3 0 0 0 8.2e-5\n";
        let b = final_bed(text).unwrap();
        assert_eq!(b.position[0], glam::DVec3::new(1e-3, 2e-3, 3e-3));
        assert_eq!(b.radius, vec![1.5e-3, 2.5e-3]);
        assert_eq!(b.velocity[0].z, -1e-2);
        assert_eq!(b.mass[1], 8.2e-5);
        let no_mass = text.replace(" mass", "");
        assert!(final_bed(&no_mass).unwrap_err().contains("column `mass`"));
        assert!(
            final_bed("XCHECK DONE rested 0.4\n")
                .unwrap_err()
                .contains("ITEM: ATOMS")
        );
        let nan = text.replace("8.2e-5", "nan");
        assert!(final_bed(&nan).unwrap_err().contains("line 7"));
        let short = text.replace(" 8.2e-5", "");
        assert!(final_bed(&short).unwrap_err().contains("line 7"));
    }

    #[test]
    fn bad_outputs_are_errors_naming_the_problem() {
        let nan = GOOD.replace("0.019 0.1 1", "0.019 nan 1");
        assert!(
            compression_metrics(&nan, &geom(), 1e-6)
                .unwrap_err()
                .contains("line 5")
        );
        let early = GOOD.replace("XCHECK DONE left\n", "");
        assert!(
            compression_metrics(&early, &geom(), 1e-6)
                .unwrap_err()
                .contains("stops early")
        );
        let unsettled: String = GOOD
            .lines()
            .filter(|l| !l.contains("SETTLED 0"))
            .collect::<Vec<_>>()
            .join("\n");
        assert!(
            compression_metrics(&unsettled, &geom(), 1e-6)
                .unwrap_err()
                .contains("SETTLED")
        );
        let stuck = GOOD.replace("-0.2 2", "0.1 2");
        assert!(
            compression_metrics(&stuck, &geom(), 1e-6)
                .unwrap_err()
                .contains("never left")
        );
        assert!(compression_metrics("garbage\n\0\u{fffd}", &geom(), 1e-6).is_err());
    }
}
