//! Plain-text and Markdown tables of checks.

use crate::verify::Check;

/// Significant-digit formatting used in tables and snapshots.
pub fn sig(v: f64, digits: usize) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    format!("{:.*e}", digits.saturating_sub(1), v)
}

/// One row per check: case, quantity, expected, got, relative error, tolerance, pass.
pub fn checks_text(checks: &[Check]) -> String {
    let rows: Vec<[String; 7]> = checks
        .iter()
        .map(|c| {
            [
                c.case.clone(),
                c.quantity.clone(),
                sig(c.expected, 6),
                sig(c.got, 6),
                sig(c.rel_err, 2),
                if c.abs_tol > 0.0 {
                    format!("{}|{}", sig(c.tol, 1), sig(c.abs_tol, 1))
                } else {
                    sig(c.tol, 1)
                },
                if c.pass {
                    "pass".into()
                } else {
                    format!(
                        "FAIL{}",
                        c.error
                            .as_ref()
                            .map(|e| format!(" ({e})"))
                            .unwrap_or_default()
                    )
                },
            ]
        })
        .collect();
    let head = [
        "case", "quantity", "expected", "got", "rel_err", "tol", "result",
    ];
    let mut w: Vec<usize> = head.iter().map(|h| h.len()).collect();
    for r in &rows {
        for (k, c) in r.iter().enumerate() {
            w[k] = w[k].max(c.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let parts: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(k, c)| format!("{c:<width$}", width = w[k]))
            .collect();
        parts.join("  ").trim_end().to_string() + "\n"
    };
    let mut s = line(&head.map(String::from));
    for r in &rows {
        s.push_str(&line(r));
    }
    let failed = checks.iter().filter(|c| !c.pass).count();
    s.push_str(&format!(
        "{} passed, {} failed\n",
        checks.len() - failed,
        failed
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig_formats_fixed_significant_digits() {
        assert_eq!(sig(0.0146520, 5), "1.4652e-2");
        assert_eq!(sig(-3.97321e-3, 3), "-3.97e-3");
    }
}
