//! Finds the line of a dotted field path in TOML text, for error messages.

/// 1-based line of `path` (e.g. `law.normal.lambda_p`), or of its table, or 0.
pub fn line_of(text: &str, path: &str) -> usize {
    let (table, key) = match path.rsplit_once('.') {
        Some((t, k)) => (t, k),
        None => ("", path),
    };
    let mut current = String::new();
    let mut table_line = 0;
    for (no, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if let Some(h) = line.strip_prefix("[[").and_then(|l| l.split("]]").next()) {
            current = h.trim().to_string();
        } else if let Some(h) = line.strip_prefix('[').and_then(|l| l.split(']').next()) {
            current = h.trim().to_string();
            if current == table {
                table_line = no + 1;
            }
            continue;
        }
        let Some((k, _)) = line.split_once('=') else {
            continue;
        };
        let k = k.trim();
        let full = if current.is_empty() {
            k.to_string()
        } else {
            format!("{current}.{k}")
        };
        if full == path || (current == table && k == key) {
            return no + 1;
        }
        // Inline tables: `i = { radius_m = ... }` holds `bodies.i.radius_m`.
        if line.contains('{')
            && format!("{full}.") == format!("{table}.")
            && line.contains(&format!("{key} "))
        {
            return no + 1;
        }
    }
    table_line
}

/// 1-based line of a byte offset.
pub fn line_of_offset(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_keys_in_tables_and_inline_tables() {
        let t = "[case]\nname = \"x\"\n\n[law.normal]\nmodel = \"eepa\"\nlambda_p = 1.2\n[bodies]\ni = { radius_m = -1, material = \"a\" }\n";
        assert_eq!(line_of(t, "law.normal.lambda_p"), 6);
        assert_eq!(line_of(t, "law.normal.n"), 4);
        assert_eq!(line_of(t, "bodies.i.radius_m"), 8);
        assert_eq!(line_of(t, "case.name"), 2);
    }
}
