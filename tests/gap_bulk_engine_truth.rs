//! The engine truth of the bulk gap bench (`reference/liggghts-3.8.0/gap/bulk/`):
//! recorded LIGGGHTS 3.8.0 compression runs of the bench cell (control, the
//! correction control, `rolling_friction epsd2` at μr 0.2 and 0.4; scale 0.2,
//! 20 and 50 mm/s). Always run: the record is complete, matches the decks the code
//! writes today, and shows the physics expected of rolling resistance (a looser
//! bed: Wensrich & Katterfeld 2012; the native CDT does the same, docs/gap.md).
//! Release only (ignored): the engine-truth cases diagnosed against the bench
//! model, minutes of native DEM runs.

use std::path::Path;

use dem_xcheck::compare_bulk::{summarize, welch_samples};
use dem_xcheck::gap::bench_bulk::RATES_M_S;
use dem_xcheck::gap::bench_bulk_engine::{self as truth, sets};
use dem_xcheck::gap::measured::MeasuredSet;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The replicates of `quantity` at platen rate `v` [m/s] of a recorded set.
fn values(set: &MeasuredSet, v: f64, quantity: &str) -> Vec<f64> {
    let o = set
        .observations
        .iter()
        .find(|o| {
            o.quantity == quantity
                && o.condition
                    .as_ref()
                    .is_some_and(|c| (c.value - v).abs() < 1e-12)
        })
        .unwrap_or_else(|| panic!("no {quantity} at {v} m/s"));
    o.scalars()
}

#[test]
fn the_record_is_complete_and_matches_the_decks_written_today() {
    let (m, data) = truth::load(root()).unwrap();
    assert!(m.engine_version.contains("3.8.0"), "{}", m.engine_version);
    assert_eq!(m.scale, dem_xcheck::gap::bench_bulk::SCALE);
    // 4 sets × 2 rates × 3 seeds.
    assert_eq!(m.runs.len(), 24);
    assert_eq!(data.len(), 4);
    for r in &m.runs {
        let set = sets().into_iter().find(|s| s.name == r.set).unwrap();
        let deck = truth::deck(root(), &set, r.rate_m_s, r.seed).unwrap();
        assert_eq!(
            deck.sha256(),
            r.deck_sha256,
            "{} {} m/s seed {}: the deck the code writes today differs from the recorded one (re-record)",
            r.set,
            r.rate_m_s,
            r.seed
        );
        assert_eq!(deck.command(), r.command);
        // The rolling sets carry `epsd2`, the controls no rolling friction.
        let text = &deck.files[0].1;
        assert_eq!(
            text.contains("rolling_friction epsd2"),
            r.mu_r.is_some(),
            "{}",
            r.set
        );
        // The native insertion of the bench cell at scale 0.2: 50–90 particles.
        assert!((50..=90).contains(&r.particles), "{}", r.particles);
        // The LIGGGHTS step is cut to 0.01·T_R for the damped `edinburgh` law (B2):
        // smaller than the native step of this soil (5.957 µs, docs/gap.md).
        assert!(r.time_step_s < 5.9e-6, "{}", r.time_step_s);
    }
}

#[test]
fn recorded_epsd2_beds_are_looser_than_the_control_beyond_the_seed_spread() {
    let (_, data) = truth::load(root()).unwrap();
    for &v in &RATES_M_S {
        let control = values(&data["control"], v, "solid_fraction");
        let rolled = values(&data["epsd2_mu_r_0.4"], v, "solid_fraction");
        let (c, r) = (summarize(&control), summarize(&rolled));
        println!(
            "{} mm/s: solid fraction control {:.4} ± {:.4}, epsd2 μr 0.4 {:.4} ± {:.4}",
            v * 1e3,
            c.mean,
            c.sd,
            r.mean,
            r.sd
        );
        // Rolling resistance holds open structures: a lower solid fraction at h0,
        // by more than the seed spread of either set, and significant (Welch).
        assert!(
            c.mean - r.mean > c.sd.max(r.sd),
            "{} mm/s: {c:?} vs {r:?}",
            v * 1e3
        );
        let w = welch_samples(&control, &rolled).unwrap();
        assert!(w.p < 0.05, "{} mm/s: p = {}", v * 1e3, w.p);
        // The smaller coefficient lies between (monotone in μr), within the spread.
        let mid = summarize(&values(&data["epsd2_mu_r_0.2"], v, "solid_fraction"));
        assert!(
            mid.mean < c.mean + c.sd && mid.mean > r.mean - r.sd,
            "{} mm/s: μr 0.2 {mid:?}",
            v * 1e3
        );
    }
    // Every value is a physical one: strain in (0, 100) %, solid fraction in (0.2, 0.74).
    for (name, set) in &data {
        for o in &set.observations {
            for x in o.scalars() {
                let ok = match o.quantity.as_str() {
                    "axial_strain" => x > 0.0 && x < 100.0,
                    _ => x > 0.2 && x < 0.74,
                };
                assert!(ok, "{name} {}: {x}", o.label());
            }
        }
    }
}

#[test]
fn a_missing_or_stale_bulk_record_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(d.path().join("fixtures/bulk")).unwrap();
    std::fs::copy(
        root().join(truth::CONFIG_FILE),
        d.path().join(truth::CONFIG_FILE),
    )
    .unwrap();
    let e = truth::load(d.path()).unwrap_err().to_string();
    assert!(
        e.contains("manifest.json") && e.contains("record-engine-truth --bulk"),
        "{e}"
    );
    // A changed configuration file since recording is refused.
    let dir = truth::reference_dir(d.path());
    std::fs::create_dir_all(&dir).unwrap();
    for f in std::fs::read_dir(truth::reference_dir(root())).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, dir.join(f.file_name().unwrap())).unwrap();
    }
    assert!(truth::load(d.path()).is_ok());
    let cfg = d.path().join(truth::CONFIG_FILE);
    let text = std::fs::read_to_string(&cfg).unwrap() + "\n# changed\n";
    std::fs::write(&cfg, text).unwrap();
    let e = truth::load(d.path()).unwrap_err().to_string();
    assert!(
        e.contains("another version") && e.contains("compression.toml"),
        "{e}"
    );
    // A data file with a seed missing is refused, naming the file.
    std::fs::copy(root().join(truth::CONFIG_FILE), &cfg).unwrap();
    let f = dir.join("control.csv");
    let t = std::fs::read_to_string(&f).unwrap();
    let kept: Vec<&str> = t.lines().filter(|l| !l.ends_with(",103,,")).collect();
    std::fs::write(&f, kept.join("\n") + "\n").unwrap();
    let e = truth::load(d.path()).unwrap_err().to_string();
    assert!(e.contains("control.csv"), "{e}");
}

/// The correction control measures LIGGGHTS's systematic difference from the
/// native bench model on the same insertions (seeds 201–203): the LIGGGHTS bed is
/// looser, as finding B12 (docs/engines.md: total-displacement tangential spring,
/// solid fraction −0.02 on `ci/compression_eepa` at scale 0.25) has it.
#[test]
#[ignore = "release-only: 6 native bulk DEM runs; .ci/run: cargo test --release --test gap_bulk_engine_truth -- --ignored"]
fn the_correction_control_shows_the_looser_liggghts_bed_of_b12() {
    let (_, data) = truth::load(root()).unwrap();
    let (offsets, runs) = truth::offsets(root(), &data["correction"]).unwrap();
    assert_eq!(runs, 6);
    assert_eq!(offsets.len(), 4);
    for (k, dx) in &offsets {
        println!("offset {k}: {dx:+.4}");
        if k.ends_with("solid_fraction") {
            assert!(*dx < -0.01 && *dx > -0.08, "{k}: {dx}");
        }
    }
}

/// The engine-truth cases of the bulk bench, diagnosed against the bench model
/// (native, seeds 1–3, no rolling) shifted by the correction control's offsets.
/// LIGGGHTS `epsd2` at μr 0.4 must be answered `rolling_resistance` (the native
/// CDT: a different rolling law, the same physics) with no gap left on the
/// held-out rate; the LIGGGHTS control at other seeds than the correction's must
/// read "no gap". At μr 0.2 the recorded LIGGGHTS beds themselves do not differ
/// from the LIGGGHTS control by more than their seed spread (Welch p > 0.05 on
/// every observation, checked here from the record), so with the Student-t gap
/// test (docs/gap.md, "Gap test") "no gap" is as right an answer as
/// `rolling_resistance`; a wrong effect is not. The data sets are in the data format.
#[test]
#[ignore = "release-only: ≈ 70 native bulk DEM runs, 5–8 min on 2 shared cores; .ci/run: cargo test --release --test gap_bulk_engine_truth -- --ignored"]
fn engine_truth_bulk_cases_are_diagnosed() {
    use dem_xcheck::gap::bench::Truth;
    let d = tempfile::tempdir().unwrap();
    let r = truth::run(root(), 20261212, Some(d.path())).unwrap();
    println!("{}", r.text());
    assert_eq!(r.results.len(), 3);
    let (_, data) = truth::load(root()).unwrap();
    let weak_signal = RATES_M_S.iter().all(|&v| {
        ["axial_strain", "solid_fraction"].iter().all(|q| {
            let w = welch_samples(
                &values(&data["epsd2_mu_r_0.2"], v, q),
                &values(&data["control"], v, q),
            )
            .unwrap();
            w.p > 0.05
        })
    });
    for x in &r.results {
        let no_gap_allowed = x.id == "rolling_resistance@liggghts#1" && weak_signal;
        assert!(
            x.correct || (no_gap_allowed && x.answer == "no gap"),
            "{}: {}\n{}",
            x.id,
            x.answer,
            r.text()
        );
        if let Truth::Effect(_) = x.truth
            && x.correct
        {
            // Explained: the held-out split is left without a gap, and its RMS z drops.
            assert!(x.heldout_rms[1] < x.heldout_rms[0], "{}", r.text());
            assert!(x.discrepancy_shrink_pct > 0.0, "{}", r.text());
        }
        let f = d
            .path()
            .join(format!("bulk_{}", x.id.replace(['@', '#'], "_")))
            .join("measured.csv");
        let set = dem_xcheck::gap::measured::load(&f).unwrap();
        // Two quantities (axial strain, solid fraction) at two rates, three seeds.
        assert_eq!(set.observations.len(), 4);
        assert!(set.observations.iter().all(|o| o.replicates.len() == 3));
    }
    assert!(r.controls_ok, "{}", r.text());
}
