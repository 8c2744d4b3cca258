//! Finding and running the engines. Every failure is an [`Error::Engine`] that
//! names the deck and shows the tail of the engine's log: a missing engine, a
//! non-zero exit, a crash (signal), a timeout, NaN in the output, or an output
//! that stops early. Never a silent pass.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::engine::{Deck, EngineKind, EngineOutput, parse_output};
use crate::error::{Error, Result};

/// Lines of log shown in an error.
const TAIL_LINES: usize = 25;

/// Finds the engine executable: `$XCHECK_LIGGGHTS` / `$XCHECK_YADE`, else PATH.
pub fn find_engine(kind: EngineKind) -> Result<PathBuf> {
    locate(
        kind,
        std::env::var_os(kind.env_override()),
        std::env::var_os("PATH"),
    )
}

/// [`find_engine`] with the override variable and PATH given explicitly.
pub fn locate(
    kind: EngineKind,
    override_path: Option<std::ffi::OsString>,
    path: Option<std::ffi::OsString>,
) -> Result<PathBuf> {
    if let Some(p) = override_path.filter(|p| !p.is_empty()) {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(Error::Engine(format!(
                "not run: {kind} not found (${} = {} is not a file)",
                kind.env_override(),
                p.display()
            )))
        };
    }
    let path = path.unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        let c = dir.join(kind.executable());
        if c.is_file() {
            return Ok(c);
        }
    }
    Err(Error::Engine(format!(
        "not run: {kind} not found (not on PATH; set ${} or run scripts/install-engines.sh)",
        kind.env_override()
    )))
}

/// The engine's version string as it prints it (`LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, …)`,
/// `Yade version: 2023.02a`).
pub fn version(kind: EngineKind, exe: &Path) -> Result<String> {
    let arg = match kind {
        EngineKind::Liggghts => "-h",
        EngineKind::Yade => "--version",
    };
    // `liggghts -h` writes log.liggghts into its working directory: run it in the temp dir.
    let out = Command::new(exe)
        .arg(arg)
        .current_dir(std::env::temp_dir())
        .stdin(Stdio::null())
        .output()
        .map_err(|e| Error::Engine(format!("{}: {e}", exe.display())))?;
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    let key = match kind {
        EngineKind::Liggghts => "LIGGGHTS (Version",
        EngineKind::Yade => "Yade version",
    };
    text.lines()
        .find(|l| l.contains(key))
        .map(|l| l.trim().to_string())
        .ok_or_else(|| {
            Error::Engine(format!(
                "{}: no version line in `{} {arg}`",
                exe.display(),
                exe.display()
            ))
        })
}

/// Last `n` lines of a text.
pub fn tail(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

fn read_lossy(p: &Path) -> String {
    std::fs::read(p)
        .map(|b| String::from_utf8_lossy(&b).into_owned())
        .unwrap_or_default()
}

/// Runs a deck written in `dir` and parses its output, checking it is complete.
pub fn run_deck(exe: &Path, deck: &Deck, dir: &Path) -> Result<EngineOutput> {
    let text = run_to_text(exe, deck, dir, &[])?;
    check_output(deck, dir, &text)
}

/// Runs a written deck (optionally under a launcher such as `mpirun -np N`) with
/// the deck's timeout, and returns the text of its output file. A launch failure,
/// a timeout, a non-zero exit, a signal or a missing output is an error with the
/// tail of the engine's logs and the deck's path.
pub fn run_to_text(exe: &Path, deck: &Deck, dir: &Path, launcher: &[String]) -> Result<String> {
    let stdout_path = dir.join("engine.stdout");
    let stderr_path = dir.join("engine.stderr");
    let _ = std::fs::remove_file(dir.join(&deck.output));
    let so = std::fs::File::create(&stdout_path)
        .map_err(|e| Error::Engine(format!("{}: {e}", stdout_path.display())))?;
    let se = std::fs::File::create(&stderr_path)
        .map_err(|e| Error::Engine(format!("{}: {e}", stderr_path.display())))?;
    let deck_path = dir.join(deck.main_file());
    let mut cmd = match launcher.split_first() {
        Some((l, rest)) => {
            let mut c = Command::new(l);
            c.args(rest).arg(exe);
            c
        }
        None => Command::new(exe),
    };
    cmd.args(&deck.args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(so)
        .stderr(se)
        .env("OMP_NUM_THREADS", "1");
    let mut child = cmd.spawn().map_err(|e| {
        Error::Engine(format!(
            "{}: cannot start {}: {e} (deck {})",
            deck.engine,
            launcher
                .first()
                .map(PathBuf::from)
                .unwrap_or_else(|| exe.to_path_buf())
                .display(),
            deck_path.display()
        ))
    })?;
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if start.elapsed() > Duration::from_secs(deck.timeout_s) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(fail(
                    deck,
                    dir,
                    &format!("timed out after {} s", deck.timeout_s),
                ));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => return Err(fail(deck, dir, &format!("wait failed: {e}"))),
        }
    };
    if !status.success() {
        #[cfg(unix)]
        {
            use std::os::unix::process::ExitStatusExt;
            if let Some(sig) = status.signal() {
                return Err(fail(deck, dir, &format!("crashed with signal {sig}")));
            }
        }
        return Err(fail(deck, dir, &format!("exited with {status}")));
    }
    let out_path = dir.join(&deck.output);
    let text = std::fs::read(&out_path)
        .map_err(|e| fail(deck, dir, &format!("no output {}: {e}", out_path.display())))?;
    Ok(String::from_utf8_lossy(&text).into_owned())
}

/// Parses an output text and checks it is complete and finite.
pub fn check_output(deck: &Deck, dir: &Path, text: &str) -> Result<EngineOutput> {
    let parsed = parse_output(deck.engine, text).map_err(|e| fail(deck, dir, &e.to_string()))?;
    let n = parsed.curve.points.len();
    if n < deck.expected_points {
        return Err(fail(
            deck,
            dir,
            &format!(
                "output stops early: {n} points, the deck's step count predicts {}",
                deck.expected_points
            ),
        ));
    }
    Ok(parsed)
}

/// An engine error with the tail of the engine's log and the deck path.
fn fail(deck: &Deck, dir: &Path, what: &str) -> Error {
    let mut log = String::new();
    for name in [
        "log.liggghts",
        deck.output.as_str(),
        "engine.stdout",
        "engine.stderr",
    ] {
        let t = read_lossy(&dir.join(name));
        if !t.trim().is_empty() {
            log.push_str(&format!(
                "--- {name} (tail) ---\n{}\n",
                tail(&t, TAIL_LINES)
            ));
        }
    }
    Error::Engine(format!(
        "{} failed on case `{}`: {what}\n  deck: {}\n{log}",
        deck.engine,
        deck.case,
        dir.join(deck.main_file()).display()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    fn fake_engine(dir: &Path, body: &str) -> PathBuf {
        let p = dir.join("fake-engine");
        std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
        p
    }

    fn deck(expected_points: usize, timeout_s: u64) -> Deck {
        Deck {
            engine: EngineKind::Liggghts,
            case: "fake".into(),
            case_sha256: "0".repeat(64),
            files: vec![("in.xcheck".into(), "# fake\n".into())],
            output: "force_overlap.txt".into(),
            args: vec![],
            expected_points,
            timeout_s,
        }
    }

    fn run_fake(body: &str, expected: usize, timeout_s: u64) -> Result<EngineOutput> {
        let t = tempfile::tempdir().unwrap();
        let exe = fake_engine(t.path(), body);
        let d = deck(expected, timeout_s);
        d.write(t.path()).unwrap();
        run_deck(&exe, &d, t.path())
    }

    const TWO_LINES: &str =
        "printf '# t\\n50 5e-05 1e-6 0.1\\n100 1e-4 2e-6 0.2\\n' > force_overlap.txt";

    #[test]
    fn a_complete_output_parses() {
        let o = run_fake(TWO_LINES, 2, 10).unwrap();
        assert_eq!(o.curve.points.len(), 2);
        assert_eq!(o.curve.points[1].force_n, 0.2);
    }

    #[test]
    fn a_missing_engine_says_not_found() {
        let e = locate(EngineKind::Liggghts, None, Some("/nonexistent-dir".into()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not run: liggghts not found"), "{e}");
        let e = locate(EngineKind::Yade, Some("/nonexistent/yade".into()), None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("not run: yade not found") && e.contains("XCHECK_YADE"),
            "{e}"
        );
    }

    #[test]
    fn a_nonzero_exit_names_the_deck_and_the_log_tail() {
        let e = run_fake("echo 'ERROR: Could not locate a fix/property storing value(s) for surfaceEnergy'; exit 3", 2, 10).unwrap_err().to_string();
        assert!(
            e.contains("exited with") && e.contains("in.xcheck") && e.contains("surfaceEnergy"),
            "{e}"
        );
    }

    #[test]
    fn a_crash_is_reported_with_its_signal() {
        let e = run_fake("kill -SEGV $$", 2, 10).unwrap_err().to_string();
        assert!(e.contains("crashed with signal 11"), "{e}");
    }

    #[test]
    fn nan_in_the_output_is_an_error() {
        let e = run_fake("printf '50 5e-05 1e-6 nan\\n' > force_overlap.txt", 1, 10)
            .unwrap_err()
            .to_string();
        assert!(e.contains("non-finite"), "{e}");
    }

    #[test]
    fn an_output_that_stops_early_is_an_error() {
        let e = run_fake(TWO_LINES, 10, 10).unwrap_err().to_string();
        assert!(
            e.contains("stops early: 2 points") && e.contains("predicts 10"),
            "{e}"
        );
    }

    #[test]
    fn no_output_file_is_an_error() {
        let e = run_fake("true", 1, 10).unwrap_err().to_string();
        assert!(e.contains("no output"), "{e}");
    }

    #[test]
    fn a_hanging_engine_times_out() {
        let e = run_fake("exec sleep 5", 1, 1).unwrap_err().to_string();
        assert!(e.contains("timed out after 1 s"), "{e}");
    }
}
