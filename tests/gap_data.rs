//! The gap data format: valid input round-trips, bad input names file, line and column.

use std::path::Path;

use dem_xcheck::gap::measured::{self, Replicate};

const HEADER: &str = "test,condition_name,condition_value,quantity,value,unit,seed";

fn err(text: &str) -> String {
    measured::parse(text, Path::new("m.csv"))
        .unwrap_err()
        .to_string()
}

#[test]
fn valid_file_converts_to_si_once() {
    let s = measured::parse(
        &format!("# comment\n{HEADER},uncertainty\ntillage,speed_kmh,12,ditch_width,164,mm,1,2\ntillage,speed_kmh,12,ditch_width,166,mm,2,2\nrepose,,,aor,37.74,deg,1,\n"),
        Path::new("m.csv"),
    )
    .unwrap();
    assert_eq!(s.observations.len(), 2);
    let o = &s.observations[0];
    let c = o.condition.as_ref().unwrap();
    assert_eq!(c.name, "speed_m_s");
    assert!((c.value - 12.0 / 3.6).abs() < 1e-15);
    assert_eq!(o.unit, "m");
    assert_eq!(o.scalars(), vec![0.164, 0.166]);
    assert_eq!(o.uncertainty, Some(2e-3));
    assert_eq!(o.line, 3);
    assert!(s.observations[1].condition.is_none());
    assert_eq!(s.observations[1].uncertainty, None);
}

#[test]
fn bad_inputs_name_file_line_and_column() {
    let cases: [(&str, &str); 12] = [
        ("", "m.csv:1:0: empty file"),
        (
            "test,quantity\n",
            "m.csv:1:3: missing column `condition_name`",
        ),
        (
            &format!("{HEADER},colour\n"),
            "m.csv:1:8: unknown column `colour`",
        ),
        (
            &format!("{HEADER},seed\n"),
            "m.csv:1:8: duplicate column `seed`",
        ),
        (&format!("{HEADER}\n"), "m.csv:1:0: no data rows"),
        (
            &format!("{HEADER}\nt,,,q,1,N\n"),
            "m.csv:2:7: expected 7 columns, found 6",
        ),
        (
            &format!("{HEADER}\nt,,,q,abc,N,1\n"),
            "m.csv:2:5: column `value`: `abc` is not a finite number",
        ),
        (
            &format!("{HEADER}\nt,,,q,1,furlong,1\n"),
            "m.csv:2:6: column `unit`: unknown unit `furlong`",
        ),
        (
            &format!("{HEADER}\nt,speed_kmh,,q,1,N,1\n"),
            "m.csv:2:3: column `condition_value`: empty for condition `speed_kmh`",
        ),
        (
            &format!("{HEADER}\nt,,,q,1,N,-1\n"),
            "m.csv:2:7: column `seed`: `-1` is not a non-negative integer",
        ),
        (
            &format!("{HEADER}\nt,,,q,1,N,1\nt,,,q,2,N,1\n"),
            "m.csv:3:0: duplicate seed 1 for t/q (first on line 2)",
        ),
        (
            &format!("{HEADER},uncertainty\nt,,,q,1,N,1,-3\n"),
            "m.csv:2:8: column `uncertainty`: -3 is negative",
        ),
    ];
    for (text, want) in cases {
        let e = err(text);
        assert!(
            e.starts_with(want),
            "input {text:?}\n got: {e}\nwant: {want}"
        );
    }
}

#[test]
fn curve_rows_are_checked() {
    let d = tempfile::tempdir().unwrap();
    let data = d.path().join("m.csv");
    std::fs::write(
        d.path().join("c.csv"),
        "step,time_s,overlap_m,force_n,branch\n0,0,1e-6,1e-3,\n1,1e-6,2e-6,2e-3,\n",
    )
    .unwrap();
    let ok = measured::parse(
        &format!("{HEADER},curve\npp,,,normal_force,,N,1,c.csv\n"),
        &data,
    )
    .unwrap();
    assert!(
        matches!(&ok.observations[0].replicates[0].1, Replicate::Curve(c) if c.points.len() == 2)
    );
    let missing = measured::parse(
        &format!("{HEADER},curve\npp,,,normal_force,,N,1,nope.csv\n"),
        &data,
    )
    .unwrap_err()
    .to_string();
    assert!(
        missing.contains("m.csv:2:8: column `curve`") && missing.contains("nope.csv"),
        "{missing}"
    );
    let valued = measured::parse(
        &format!("{HEADER},curve\npp,,,normal_force,3,N,1,c.csv\n"),
        &data,
    )
    .unwrap_err()
    .to_string();
    assert!(
        valued.contains("m.csv:2:5: column `value`: must be empty on a curve row"),
        "{valued}"
    );
    let unit = measured::parse(
        &format!("{HEADER},curve\npp,,,normal_force,,mm,1,c.csv\n"),
        &data,
    )
    .unwrap_err()
    .to_string();
    assert!(unit.contains("m.csv:2:6: column `unit`"), "{unit}");
}

#[test]
fn liggghts_reference_falls_back_to_our_liggghts_variant() {
    // No reference/liggghts-3.8.0/ yet: the curve is our liggghts variant on the twin case.
    let c =
        measured::liggghts_curve(Path::new(env!("CARGO_MANIFEST_DIR")), "gap_pp_liggghts").unwrap();
    let recorded =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/liggghts-3.8.0/gap_pp_liggghts.csv");
    assert_eq!(
        c.producer,
        if recorded.is_file() {
            "liggghts-3.8.0"
        } else {
            "rust-liggghts-variant"
        }
    );
    assert!(
        c.points.iter().any(|p| p.force_n < 0.0),
        "the curve has a tensile part"
    );
}

#[test]
fn write_then_load_round_trips() {
    let d = tempfile::tempdir().unwrap();
    let src = measured::parse(&format!("{HEADER}\ntillage,speed_kmh,12,ditch_width,164,mm,1\ntillage,speed_kmh,12,ditch_width,165,mm,2\n"), Path::new("m.csv")).unwrap();
    let out = d.path().join("x/measured.csv");
    measured::write(&src, &out).unwrap();
    let back = measured::load(&out).unwrap();
    assert_eq!(
        back.observations[0].scalars(),
        src.observations[0].scalars()
    );
    let (a, b) = (
        back.observations[0].condition.as_ref().unwrap(),
        src.observations[0].condition.as_ref().unwrap(),
    );
    assert!((a.value - b.value).abs() < 1e-15 && a.name == b.name);
}
