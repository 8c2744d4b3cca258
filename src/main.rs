//! `xcheck`: maps library results to exit codes (0 ok, 1 a check failed, 2 bad input).

use clap::Parser;

fn main() {
    let cli = dem_xcheck::cli::Cli::parse();
    let code = match dem_xcheck::cli::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    };
    std::process::exit(code);
}
