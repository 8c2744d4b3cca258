//! `diagnosis.json`, a readable `diagnosis.md` and its SVG plots (formatting
//! only; the numbers come from [`Diagnosis`]).

use std::fmt::Write;
use std::path::Path;

use super::diagnose::{Diagnosis, Verdict, selected_effects};
use super::measured::{MeasuredSet, Replicate};
use super::model::{Query, Simulator};
use crate::curve::Curve;
use crate::error::Result;
use crate::report::plot::{Chart, Series, Style};
use crate::report::table::sig;

const MEASURED: &str = "black";
const BEFORE: &str = "#d62728";
const AFTER: &str = "#1f77b4";

fn series(name: &str, points: Vec<(f64, f64)>, color: &str, style: Style) -> Series {
    Series {
        name: name.into(),
        points,
        color: color.into(),
        style,
    }
}

fn mean_curve(reps: &[&Curve]) -> Vec<(f64, f64)> {
    let n = reps[0].points.len();
    (0..n)
        .filter(|&k| reps[0].points[k].overlap_m > 0.0)
        .map(|k| {
            let f = reps.iter().map(|c| c.points[k].force_n).sum::<f64>() / reps.len() as f64;
            (reps[0].points[k].overlap_m * 1e6, f * 1e3)
        })
        .collect()
}

fn contact_points(c: &Curve) -> Vec<(f64, f64)> {
    c.points
        .iter()
        .filter(|p| p.overlap_m > 0.0)
        .map(|p| (p.overlap_m * 1e6, p.force_n * 1e3))
        .collect()
}

/// The plots of a diagnosis: measured vs simulated before/after (scalars), one
/// force–overlap chart per held-out curve (at most 6), one chart per trend.
pub fn charts(
    d: &Diagnosis,
    set: &MeasuredSet,
    sim: &dyn Simulator,
) -> Result<Vec<(String, Chart)>> {
    let mut out = Vec::new();
    let after = selected_effects(d);
    let held: Vec<usize> = d.per_observation.iter().map(|x| x.0).collect();
    let simulate = |i: usize, eff: &[super::effects::Active]| {
        let o = &set.observations[i];
        sim.simulate(
            &Query {
                test: &o.test,
                condition: o.condition.as_ref(),
                quantity: &o.quantity,
            },
            eff,
        )
    };
    let scalar: Vec<usize> = (0..set.observations.len())
        .filter(|&i| !set.observations[i].is_curve())
        .collect();
    if !scalar.is_empty() {
        // y = simulated / measured per observation, so that quantities of different units share the axes.
        let mut before_pts = Vec::new();
        let mut after_pts = Vec::new();
        for (k, &i) in scalar.iter().enumerate() {
            let r = d
                .residuals
                .iter()
                .find(|r| r.index == i)
                .expect("every observation has a residual");
            if r.measured == 0.0 {
                continue;
            }
            let x = (k + 1) as f64;
            before_pts.push((x, r.simulated / r.measured));
            if !after.is_empty() && sim.supports_effects() {
                let v: Vec<f64> = simulate(i, &after)?
                    .replicates
                    .iter()
                    .filter_map(|r| {
                        if let Replicate::Scalar(v) = r {
                            Some(*v)
                        } else {
                            None
                        }
                    })
                    .collect();
                after_pts.push((x, v.iter().sum::<f64>() / v.len() as f64 / r.measured));
            }
        }
        let mut chart = Chart {
            title: "simulated / measured per scalar observation (1 = agreement)".into(),
            x_label: "observation (order of the data file)".into(),
            y_label: "simulated / measured".into(),
            series: vec![
                series(
                    "agreement",
                    vec![(1.0, 1.0), (scalar.len().max(2) as f64, 1.0)],
                    MEASURED,
                    Style::Dashed,
                ),
                series("before", before_pts, BEFORE, Style::Markers),
            ],
        };
        if !after_pts.is_empty() {
            chart
                .series
                .push(series("after", after_pts, AFTER, Style::Markers));
        }
        out.push(("measured_vs_simulated.svg".to_string(), chart));
    }
    let curves: Vec<usize> = held
        .iter()
        .copied()
        .filter(|&i| set.observations[i].is_curve())
        .take(6)
        .collect();
    for (k, &i) in curves.iter().enumerate() {
        let o = &set.observations[i];
        let mut chart = Chart {
            title: format!("{} (held out)", o.label()),
            x_label: "overlap [µm]".into(),
            y_label: "normal force [mN]".into(),
            series: vec![series(
                "measured",
                mean_curve(&o.curves()),
                MEASURED,
                Style::Line,
            )],
        };
        if let Some(Replicate::Curve(c)) = simulate(i, &[])?.replicates.first() {
            chart
                .series
                .push(series("before", contact_points(c), BEFORE, Style::Dashed));
        }
        if !after.is_empty()
            && let Some(Replicate::Curve(c)) = simulate(i, &after)?.replicates.first()
        {
            chart
                .series
                .push(series("after", contact_points(c), AFTER, Style::Line));
        }
        out.push((format!("curve_{k}.svg"), chart));
    }
    for (k, t) in d.trends.iter().enumerate() {
        let pts = |sim: bool| -> Vec<(f64, f64)> {
            d.residuals
                .iter()
                .filter(|r| {
                    r.test == t.test
                        && r.quantity == t.quantity
                        && r.condition.as_ref().is_some_and(|c| c.name == t.condition)
                })
                .map(|r| {
                    let c = r.condition.as_ref().expect("filtered");
                    let o = &set.observations[r.index];
                    (
                        c.value / c.factor,
                        if sim { r.simulated } else { r.measured } / o.unit_factor,
                    )
                })
                .collect()
        };
        let mut m = pts(false);
        let mut s = pts(true);
        m.sort_by(|a, b| a.0.total_cmp(&b.0));
        s.sort_by(|a, b| a.0.total_cmp(&b.0));
        let o = &set.observations[d
            .residuals
            .iter()
            .find(|r| r.test == t.test && r.quantity == t.quantity)
            .expect("trend has residuals")
            .index];
        out.push((
            format!("trend_{k}.svg"),
            Chart {
                title: format!("{}/{} vs {}", t.test, t.quantity, t.condition_file_name),
                x_label: t.condition_file_name.clone(),
                y_label: format!("{} [{}]", t.quantity, o.file_unit),
                series: vec![
                    series("measured", m, MEASURED, Style::Line),
                    series("simulated", s, BEFORE, Style::Dashed),
                ],
            },
        ));
    }
    Ok(out)
}

/// Markdown report.
pub fn markdown(d: &Diagnosis, charts: &[(String, Chart)]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Gap diagnosis\n\n**Verdict:** {}\n", d.verdict_line);
    let _ = writeln!(
        s,
        "- measured: `{}`\n- model: {}\n- hold-out: `{:?}`\n- threshold τ = {} on the RMS of the normal scores z_N of the standardised residuals (Student t with the Welch–Satterthwaite ν where σ comes from replicates); largest |z_N| and the level of each quantity over its conditions (Stouffer) against one 5 % Bonferroni bound; in the table ν and z_N are those of the spreads pooled over the conditions of each test and quantity where both sides have replicates\n- simulations: {}, wall time {:.2} s\n",
        d.measured, d.model, d.holdout, d.options.threshold, d.simulations, d.wall_time_s
    );
    if let Some(cv) = d.fallback_cv {
        let _ = writeln!(
            s,
            "Observations without replicates or a stated uncertainty use the pooled relative spread of the replicated ones, CV = {} (flagged `assumed cv`).\n",
            sig(cv, 3)
        );
    }
    let _ = writeln!(
        s,
        "## 1. Where the gap lies\n\nRMS of z over all {} observations: {:.2}. Ranked by |z| (z = (simulated − measured)/σ):\n",
        d.residuals.len(),
        d.overall_rms
    );
    let _ = writeln!(
        s,
        "| observation | measured (SI) | simulated (SI) | σ | σ from | ν | z | z_N |\n|---|---|---|---|---|---|---|---|"
    );
    for r in &d.residuals {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.2} | {:.2} |",
            r.label,
            sig(r.measured, 4),
            sig(r.simulated, 4),
            sig(r.sigma, 2),
            r.sigma_source,
            r.pooled
                .as_ref()
                .map(|p| p.dof)
                .or(r.dof)
                .map_or("∞".into(), |v| format!("{v:.1}")),
            r.z,
            r.gap_score()
        );
    }
    if !d.gap_test.levels.is_empty() {
        let _ = writeln!(
            s,
            "\n### Levels (Stouffer sum of z_N over the conditions; bound {:.2})\n\n| test/quantity | conditions | level z_N |\n|---|---|---|",
            d.gap_test.bound
        );
        for l in &d.gap_test.levels {
            let _ = writeln!(s, "| {} | {} | {:.2} |", l.group, l.m, l.z);
        }
    }
    if !d.trends.is_empty() {
        let _ = writeln!(s, "\n### Trends\n");
        for t in &d.trends {
            let _ = writeln!(s, "- {}", t.summary);
        }
    }
    let segs: Vec<_> = d
        .residuals
        .iter()
        .filter(|r| !r.segments.is_empty())
        .collect();
    if !segs.is_empty() {
        let _ = writeln!(
            s,
            "\n### Curve segments (ranked by RMS z)\n\n| observation | segment | kind | points | RMS z | mean z | max |ΔF| [N] |\n|---|---|---|---|---|---|---|"
        );
        for r in segs.iter().take(12) {
            for g in &r.segments {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {:.2} | {:.2} | {} |",
                    r.label,
                    g.index,
                    g.kind,
                    g.points,
                    g.rms_z,
                    g.mean_z,
                    sig(g.max_abs_dev_n, 3)
                );
            }
        }
    }
    let _ = writeln!(s, "\n## 2. Which unmodelled effect\n");
    if let Some(n) = &d.effects_note {
        let _ = writeln!(s, "{n}.\n");
    }
    if d.stages.is_empty() && d.effects_note.is_none() {
        let _ = writeln!(s, "No gap: no effect was tried.\n");
    }
    for (k, st) in d.stages.iter().enumerate() {
        let _ = writeln!(
            s,
            "### Stage {} (on top of: {})\n\nRanked by held-out A = Σ (z² + ln(σ²/u_meas²)) + 2k (Gaussian −2 ln L, Akaike); weight = Akaike weight (\"no further effect\": {:.3}). Selected: **{}**.\n\n| effect | k | applies | held-out RMS z before → after | shrink | A | weight | fitted (first fold) |\n|---|---|---|---|---|---|---|---|",
            k + 1,
            if st.base.is_empty() {
                "nothing".into()
            } else {
                st.base.join(" + ")
            },
            st.none_weight,
            st.selected.clone().unwrap_or_else(|| "none".into())
        );
        for c in &st.ranking {
            let fitted = c
                .folds
                .first()
                .map(|f| {
                    f.params
                        .iter()
                        .map(|p| {
                            format!(
                                "{} = {}{}",
                                p.name,
                                sig(p.value, 3),
                                match (p.edge, p.at_bound) {
                                    (Some(_), _) => " (at the edge of its range)",
                                    (None, true) => " (at a physical limit)",
                                    _ => "",
                                }
                            )
                        })
                        .collect::<Vec<_>>()
                        .join(", ")
                })
                .unwrap_or_else(|| "switch".into());
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.2} → {:.2} | {:.0} % | {} | {:.3} | {} |",
                c.effect,
                c.n_params,
                if c.applicable { "yes" } else { "no" },
                c.heldout_rms[0],
                c.heldout_rms[1],
                100.0 * c.shrink,
                sig(c.aic, 4),
                c.weight,
                fitted
            );
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## 3. How far it shrinks\n");
    let _ = writeln!(
        s,
        "Held-out RMS z: {:.3} → {:.3} (absolute {:.3}, {:.1} %; discrepancy above noise √(RMS² − 1): {:.1} % shrink){}.\n",
        d.heldout_rms[0],
        d.heldout_rms[1],
        d.shrink_abs,
        d.shrink_pct,
        d.discrepancy_shrink_pct,
        match &d.verdict {
            Verdict::Explained { effects, .. } => format!(" with {}", effects.join(" + ")),
            _ => String::new(),
        }
    );
    let _ = writeln!(
        s,
        "| held-out observation | z before | z after |\n|---|---|---|"
    );
    for (_, label, b, a) in &d.per_observation {
        let _ = writeln!(s, "| {label} | {b:.2} | {a:.2} |");
    }
    if let Some(c) = &d.check {
        check_section(&mut s, c, d.options.threshold);
    }
    if !charts.is_empty() {
        let _ = writeln!(s, "\n## Plots\n");
        for (name, c) in charts {
            let _ = writeln!(s, "![{}]({name})\n", c.title);
        }
    }
    s
}

/// The check quantities before and after the selected effects.
fn check_section(s: &mut String, c: &super::check::Check, tau: f64) {
    let verdict = |g: &super::gap_test::GapTest| {
        if g.gap(tau) {
            format!("gap ({})", g.reason(tau))
        } else {
            format!("no gap (RMS z_N {:.2})", g.rms)
        }
    };
    if c.fitted_too {
        let _ = writeln!(
            s,
            "\n### Check quantities ({}: a gap on them alone, {}; fitted with the others, nothing checked)",
            c.quantities.join(", "),
            verdict(&c.before)
        );
        return;
    }
    let _ = writeln!(
        s,
        "\n### Check quantities ({}: not fitted, not ranked)\n\nBefore: {}. After the selected effects (first fold's fit): {}.\n\n| observation | z before | z after | z_N after |\n|---|---|---|---|",
        c.quantities.join(", "),
        verdict(&c.before),
        c.after
            .as_ref()
            .map_or("no effect selected".into(), verdict)
    );
    for (label, b, a, an) in &c.observations {
        let _ = writeln!(s, "| {label} | {b:.2} | {a:.2} | {an:.2} |");
    }
    for r in &c.refuted {
        let _ = writeln!(
            s,
            "\nRefuted: {} left a gap on the check quantities at its fit ({}); the diagnosis ran again without it.",
            r.effect,
            r.after.reason(tau)
        );
    }
}

/// Writes `diagnosis.json`, `diagnosis.md` and the plots into `dir`.
pub fn write(d: &Diagnosis, charts: &[(String, Chart)], dir: &Path) -> Result<()> {
    crate::io::ensure_dir(dir)?;
    let json =
        serde_json::to_string_pretty(d).map_err(|e| crate::error::Error::Invalid(e.to_string()))?;
    crate::io::write_atomic(&dir.join("diagnosis.json"), json.as_bytes())?;
    crate::io::write_atomic(&dir.join("diagnosis.md"), markdown(d, charts).as_bytes())?;
    for (name, c) in charts {
        crate::io::write_atomic(&dir.join(name), c.to_svg().as_bytes())?;
    }
    Ok(())
}
