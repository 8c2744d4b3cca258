//! `xcheck verify` and `xcheck cases`.

use std::path::PathBuf;

use clap::Args;

use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::report::table::checks_text;
use crate::verify;

/// Arguments of `xcheck verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// Case catalogue directory (default: fixtures/cases).
    #[arg(long)]
    pub cases: Option<PathBuf>,
    /// Also write every curve (CSV, SVG), checks.json and report.md here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the checks as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `xcheck cases`.
#[derive(Debug, Args)]
pub struct CasesArgs {
    /// Case catalogue directory (default: fixtures/cases).
    #[arg(long)]
    pub cases: Option<PathBuf>,
}

/// Runs the suite; exit 1 when a check fails.
pub fn run(a: &VerifyArgs) -> Result<i32> {
    let dir = a.cases.clone().unwrap_or_else(super::default_cases_dir);
    let cases = verify::catalogue(&dir)?;
    let runs = verify::Runs::new(&cases);
    let checks: Vec<_> = cases
        .iter()
        .flat_map(|c| verify::check_case(c, &runs))
        .collect();
    let json = serde_json::to_string_pretty(&checks).map_err(|e| Error::Invalid(e.to_string()))?;
    if let Some(out) = &a.out {
        for c in &cases {
            super::pair::write_case_outputs(c, runs.get(&c.name).expect("run exists"), out)?;
        }
        write_atomic(&out.join("checks.json"), json.as_bytes())?;
        let mut md = String::from("# dem-xcheck verification report\n\n```\n");
        md.push_str(&checks_text(&checks));
        md.push_str("```\n\n");
        for c in &cases {
            md.push_str(&format!(
                "## {}\n\n{}\n\n![{0}]({0}.svg)\n\n",
                c.name, c.description
            ));
        }
        write_atomic(&out.join("report.md"), md.as_bytes())?;
    }
    if a.json {
        println!("{json}");
    } else {
        print!("{}", checks_text(&checks));
    }
    Ok(if checks.iter().all(|c| c.pass) { 0 } else { 1 })
}

/// Lists the catalogue.
pub fn cases(a: &CasesArgs) -> Result<i32> {
    let dir = a.cases.clone().unwrap_or_else(super::default_cases_dir);
    for c in verify::catalogue(&dir)? {
        let law = match c.law.normal {
            crate::contact::NormalLaw::Eepa(e) => format!("eepa/{:?}", e.variant).to_lowercase(),
            crate::contact::NormalLaw::Hertz(_) => "hertz".into(),
            crate::contact::NormalLaw::Luding(_) => "luding".into(),
            crate::contact::NormalLaw::Linear(_) => "linear".into(),
        };
        let driver = match c.driver {
            crate::case::Driver::Path(_) => "path",
            crate::case::Driver::Impact(_) => "impact",
        };
        let contact = if c.pair().is_wall() { "wall" } else { "pair" };
        println!(
            "{:<34} {:<14} {:<6} {:<4} {:>2} checks  {}",
            c.name,
            law,
            driver,
            contact,
            c.expect.len(),
            c.description
        );
    }
    Ok(0)
}
