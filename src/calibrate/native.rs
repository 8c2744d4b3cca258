//! The native bulk solver as a calibration simulator: each test name maps to a
//! bulk configuration file; factor paths override TOML fields of that file
//! (e.g. `law.particle.normal.lambda_p`), and the protocol runs at the plan's scale.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::simulator::{Responses, Simulator};
use crate::protocol::{compression, config, repose};

/// Responses: `repose` → `angle_of_repose_deg`, `angle_sd_deg`, `heap_height_m`,
/// `discharged_fraction`; `compression` → `axial_strain_pct` (100·(h0 − h1)/h0,
/// seed paper Eq. 1), `solid_fraction`, `peak_force_n`.
#[derive(Debug, Clone)]
pub struct NativeSimulator {
    /// Bulk configuration per test name (`repose`, `compression`).
    pub configs: BTreeMap<String, PathBuf>,
    /// Geometry / particle-count scale of the protocols.
    pub scale: f64,
}

/// Sets a dotted field path in a TOML table; the parent tables must exist.
pub fn set_path(table: &mut toml::Table, path: &str, value: f64) -> Result<(), String> {
    let mut keys: Vec<&str> = path.split('.').collect();
    let last = keys.pop().ok_or_else(|| "empty field path".to_string())?;
    let mut t = table;
    for k in keys {
        t = t
            .get_mut(k)
            .and_then(|v| v.as_table_mut())
            .ok_or_else(|| format!("no table `{k}` on the way to `{path}`"))?;
    }
    t.insert(last.to_string(), toml::Value::Float(value));
    Ok(())
}

/// The configuration text of `file` with the overrides applied.
pub fn overridden(file: &Path, params: &[(String, f64)]) -> Result<String, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut table: toml::Table = text
        .parse()
        .map_err(|e| format!("{}: {e}", file.display()))?;
    for (p, v) in params {
        set_path(&mut table, p, *v).map_err(|e| format!("{}: {e}", file.display()))?;
    }
    toml::to_string(&table).map_err(|e| e.to_string())
}

impl Simulator for NativeSimulator {
    fn name(&self) -> String {
        format!("native bulk solver (scale {})", self.scale)
    }

    fn run(&self, test: &str, params: &[(String, f64)], seed: u64) -> Result<Responses, String> {
        let file = self
            .configs
            .get(test)
            .ok_or_else(|| format!("no configuration for test \"{test}\""))?;
        let text = overridden(file, params)?;
        let label = PathBuf::from(format!(
            "{} (with the design point's overrides)",
            file.display()
        ));
        let mut r = Responses::new();
        match test {
            "repose" => {
                let cfg = config::parse_repose(&text, &label).map_err(|e| e.to_string())?;
                let m = repose::run(&cfg, seed, self.scale).map_err(|e| e.to_string())?;
                if m.jammed {
                    return Err(format!(
                        "funnel jammed: {:.1} % discharged",
                        100.0 * m.discharged_fraction
                    ));
                }
                r.insert("angle_of_repose_deg".into(), m.angle_deg);
                r.insert("angle_sd_deg".into(), m.angle_sd_deg);
                r.insert("heap_height_m".into(), m.heap_height_m);
                r.insert("discharged_fraction".into(), m.discharged_fraction);
            }
            "compression" => {
                let cfg = config::parse_compression(&text, &label).map_err(|e| e.to_string())?;
                let m = compression::run(&cfg, seed, self.scale).map_err(|e| e.to_string())?;
                r.insert("axial_strain_pct".into(), 100.0 * m.axial_strain);
                r.insert("solid_fraction".into(), m.solid_fraction_h0);
                r.insert("peak_force_n".into(), m.peak_force_n);
            }
            other => {
                return Err(format!(
                    "the native simulator has no test \"{other}\" (repose | compression)"
                ));
            }
        }
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_reach_the_field_and_unknown_tables_are_errors() {
        let mut t: toml::Table = "[law.particle.normal]\nlambda_p = 0.5\n".parse().unwrap();
        set_path(&mut t, "law.particle.normal.lambda_p", 0.543).unwrap();
        assert_eq!(
            t["law"]["particle"]["normal"]["lambda_p"].as_float(),
            Some(0.543)
        );
        assert!(
            set_path(&mut t, "law.wall.normal.lambda_p", 0.5)
                .unwrap_err()
                .contains("no table `wall`")
        );
    }
}

/// An external engine as a calibration simulator (`xcheck calibrate --engine
/// liggghts`): each design point's overridden configuration is written to the
/// campaign directory, turned into a deck by `engine::bulk` and run; responses are
/// read back from the engine output (`repose`: the final bed read by the native heap
/// reading, `engine::bulk::run_bulk`). Tests without an engine deck (today: the funnel
/// repose) fail with the engine's error, recorded per point like any failed run.
#[derive(Debug, Clone)]
pub struct EngineSimulator {
    /// Engine.
    pub kind: crate::engine::EngineKind,
    /// Bulk configuration per test.
    pub configs: BTreeMap<String, PathBuf>,
    /// Geometry scale.
    pub scale: f64,
    /// Where decks, logs and overridden configurations go.
    pub work: PathBuf,
}

impl Simulator for EngineSimulator {
    fn name(&self) -> String {
        format!(
            "{} through engine::bulk (scale {})",
            self.kind.label(),
            self.scale
        )
    }

    fn run(&self, test: &str, params: &[(String, f64)], seed: u64) -> Result<Responses, String> {
        let file = self
            .configs
            .get(test)
            .ok_or_else(|| format!("no configuration for test \"{test}\""))?;
        let text = overridden(file, params)?;
        let key = crate::case::sha256_hex(format!("{test}{seed}{params:?}").as_bytes());
        let dir = self.work.join(format!("{test}-s{seed}-{}", &key[..12]));
        let cfg = dir.join("config.toml");
        crate::io::write_atomic(&cfg, text.as_bytes()).map_err(|e| e.to_string())?;
        let m = crate::engine::bulk::run_bulk(self.kind, &cfg, seed, self.scale, &dir)
            .map_err(|e| e.to_string())?;
        let mut r = Responses::new();
        for (k, v) in &m.metrics {
            r.insert(k.clone(), *v);
        }
        if let Some(e) = m.metrics.get("axial_strain") {
            r.insert("axial_strain_pct".into(), 100.0 * e);
        }
        // The native simulator's name of the spread over the azimuths.
        if let Some(sd) = m.metrics.get("angle_azimuth_sd_deg") {
            r.insert("angle_sd_deg".into(), *sd);
        }
        Ok(r)
    }
}
