//! Comparing outputs with expected ones by structure and value, not as
//! text: numbers agree to a relative tolerance, `[..]` in the expected
//! text matches anything, a line `...` skips any number of lines, and
//! every line that differs is shown.
#![allow(dead_code)]

use serde_json::Value;

/// Numbers in a line agree when within this fraction of the larger
/// (printed values carry five significant digits; a change in the fifth is
/// a change).
pub const RELATIVE: f64 = 1e-6;

/// The pieces of a line: text between numbers, and the numbers.
#[derive(Debug, PartialEq)]
enum Piece {
    Text(String),
    Number(f64),
}

/// Splits a line into text and numbers (`-1.5e-3`, `42`, `0.25`).
fn pieces(line: &str) -> Vec<Piece> {
    let mut out = Vec::new();
    let b = line.as_bytes();
    let mut text = String::new();
    let mut i = 0;
    while i < b.len() {
        let start = i;
        let digit_at = |k: usize| k < b.len() && b[k].is_ascii_digit();
        // A number starts with a digit, or '-' or '.' before one, and not
        // inside a word (`f̂_1`, `x2`).
        let prev_word = start > 0 && (b[start - 1].is_ascii_alphanumeric() || b[start - 1] == b'_');
        let begins = !prev_word
            && (digit_at(i)
                || (b[i] == b'-'
                    && (digit_at(i + 1)
                        || (i + 2 < b.len() && b[i + 1] == b'.' && digit_at(i + 2))))
                || (b[i] == b'.' && digit_at(i + 1)));
        if begins {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
                j += 1;
            }
            if j < b.len() && (b[j] == b'e' || b[j] == b'E') {
                let mut k = j + 1;
                if k < b.len() && (b[k] == b'-' || b[k] == b'+') {
                    k += 1;
                }
                if digit_at(k) {
                    j = k;
                    while digit_at(j) {
                        j += 1;
                    }
                }
            }
            if let Ok(x) = line[i..j].parse::<f64>() {
                if !text.is_empty() {
                    out.push(Piece::Text(std::mem::take(&mut text)));
                }
                out.push(Piece::Number(x));
                i = j;
                continue;
            }
        }
        let ch = line[i..].chars().next().unwrap_or(' ');
        text.push(ch);
        i += ch.len_utf8();
    }
    if !text.is_empty() {
        out.push(Piece::Text(text));
    }
    out
}

/// Whether two numbers agree: to [`RELATIVE`] of the larger, or both below
/// `floor` in magnitude.
pub fn numbers_agree(a: f64, b: f64, floor: f64) -> bool {
    a == b
        || (a - b).abs() <= RELATIVE * a.abs().max(b.abs())
        || (a.abs() <= floor && b.abs() <= floor)
}

/// Whether an actual line matches an expected one (with `[..]` wildcards).
pub fn line_matches(expected: &str, actual: &str) -> bool {
    if expected.contains("[..]") {
        // Split on the wildcard; each part must match in order.
        let parts: Vec<&str> = expected.split("[..]").collect();
        return wildcard_match(&parts, actual);
    }
    let (e, a) = (pieces(expected), pieces(actual));
    e.len() == a.len()
        && e.iter().zip(&a).all(|(x, y)| match (x, y) {
            (Piece::Text(s), Piece::Text(t)) => s.trim_end() == t.trim_end(),
            (Piece::Number(p), Piece::Number(q)) => numbers_agree(*p, *q, 0.0),
            _ => false,
        })
}

/// `parts` (the expected line split at its wildcards) against `actual`:
/// the first part is a prefix, the last a suffix, the others appear in
/// order; each part compared by [`line_matches`] rules where it is found.
fn wildcard_match(parts: &[&str], actual: &str) -> bool {
    let (first, rest) = match parts.split_first() {
        Some(x) => x,
        None => return true,
    };
    if rest.is_empty() {
        return line_matches(first, actual);
    }
    // Try every split point for the first part.
    for (cut, _) in actual
        .char_indices()
        .chain(std::iter::once((actual.len(), ' ')))
    {
        if line_matches(first, &actual[..cut]) || (first.is_empty() && cut == 0) {
            let tail = &actual[cut..];
            for (k, _) in tail
                .char_indices()
                .chain(std::iter::once((tail.len(), ' ')))
            {
                if wildcard_match(rest, &tail[k..]) {
                    return true;
                }
            }
        }
    }
    false
}

/// Compares a whole text, line by line, with a line `...` in the expected
/// text standing for any number of actual lines. `Err` shows every
/// difference of the best alignment: expected lines not found (`-`) and
/// actual lines not expected (`+`), with their line numbers.
pub fn compare_text(expected: &str, actual: &str) -> Result<(), String> {
    let exp: Vec<&str> = expected.lines().collect();
    let act: Vec<&str> = actual.lines().collect();
    let (n, m) = (exp.len(), act.len());
    // cost[i][j]: the fewest unmatched lines aligning exp[i..] with act[j..].
    let mut cost = vec![vec![0usize; m + 1]; n + 1];
    for i in (0..=n).rev() {
        for j in (0..=m).rev() {
            cost[i][j] = if i == n {
                m - j
            } else if exp[i].trim() == "..." {
                if j == m {
                    cost[i + 1][j]
                } else {
                    cost[i + 1][j].min(cost[i][j + 1])
                }
            } else if j == m {
                cost[i + 1][j] + 1
            } else {
                let matched = if line_matches(exp[i], act[j]) {
                    cost[i + 1][j + 1]
                } else {
                    usize::MAX
                };
                matched.min(cost[i + 1][j] + 1).min(cost[i][j + 1] + 1)
            };
        }
    }
    if cost[0][0] == 0 {
        return Ok(());
    }
    let mut diffs = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < n || j < m {
        if i < n && exp[i].trim() == "..." {
            if j < m && cost[i][j] == cost[i][j + 1] {
                j += 1;
            } else {
                i += 1;
            }
        } else if i < n && j < m && line_matches(exp[i], act[j]) && cost[i][j] == cost[i + 1][j + 1]
        {
            i += 1;
            j += 1;
        } else if i < n && cost[i][j] == cost[i + 1][j] + 1 {
            diffs.push(format!("- expected line {}: {}", i + 1, exp[i]));
            i += 1;
        } else {
            diffs.push(format!("+ actual line {}:   {}", j + 1, act[j]));
            j += 1;
        }
    }
    Err(diffs.join("\n"))
}

/// The largest magnitude of any number in a JSON value.
fn scale(v: &Value) -> f64 {
    match v {
        Value::Number(n) => n.as_f64().unwrap_or(0.0).abs(),
        Value::Array(a) => a.iter().map(scale).fold(0.0, f64::max),
        Value::Object(o) => o.values().map(scale).fold(0.0, f64::max),
        _ => 0.0,
    }
}

fn compare_value(path: &str, e: &Value, a: &Value, floor: f64, diffs: &mut Vec<String>) {
    match (e, a) {
        (Value::String(s), _) if s == "[..]" => {}
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (
                x.as_f64().unwrap_or(f64::NAN),
                y.as_f64().unwrap_or(f64::NAN),
            );
            if !numbers_agree(x, y, floor) {
                diffs.push(format!("{path}: expected {x}, actual {y}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                diffs.push(format!(
                    "{path}: expected {} entries, actual {}",
                    x.len(),
                    y.len()
                ));
            }
            for (k, (p, q)) in x.iter().zip(y).enumerate() {
                compare_value(&format!("{path}[{k}]"), p, q, floor, diffs);
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            for (k, p) in x {
                match y.get(k) {
                    Some(q) => compare_value(&format!("{path}.{k}"), p, q, floor, diffs),
                    None => diffs.push(format!("{path}.{k}: missing")),
                }
            }
            for k in y.keys().filter(|k| !x.contains_key(*k)) {
                diffs.push(format!("{path}.{k}: not expected"));
            }
        }
        (p, q) if p == q => {}
        (p, q) => diffs.push(format!("{path}: expected {p}, actual {q}")),
    }
}

/// Compares JSON by structure and value: numbers to [`RELATIVE`] (or both
/// below 1e-9 of the document's largest number: rounding noise), the
/// string `"[..]"` in the expected document matching anything.
pub fn compare_json(expected: &Value, actual: &Value) -> Result<(), String> {
    let floor = 1e-9 * scale(expected).max(scale(actual));
    let mut diffs = Vec::new();
    compare_value("$", expected, actual, floor, &mut diffs);
    if diffs.is_empty() {
        Ok(())
    } else {
        Err(diffs.join("\n"))
    }
}

/// `v` with the values at `paths` (`solver.iterations`, ...) replaced by
/// `"[..]"`, where present.
pub fn mask_json(v: &mut Value, paths: &[&str]) {
    for path in paths {
        let mut keys = path.split('.').peekable();
        let mut at = Some(&mut *v);
        while let (Some(key), Some(node)) = (keys.next(), at) {
            if keys.peek().is_none() {
                if let Some(slot) = node.get_mut(key) {
                    *slot = Value::String("[..]".into());
                }
                at = None;
            } else {
                at = node.get_mut(key);
            }
        }
    }
}

/// Replaces what a command prints that is not judged as a value with
/// `[..]`: timings, iteration counts and rounding-level residuals (the
/// footer of `solve`), the escape twist (not unique: checked as a
/// certificate where it is printed), and the timings of `batch` and
/// `bench`.
pub fn mask(s: &str) -> String {
    let mut out: Vec<String> = Vec::new();
    for l in s.lines() {
        let masked = if l.contains("solve time ") {
            let residual = if l.contains("residual") {
                "residual [..]   "
            } else {
                ""
            };
            format!("  {residual}iterations [..]   solve time [..]")
        } else if l.starts_with("    angular velocity") {
            "    angular velocity    [..] rad/s".to_string()
        } else if l.starts_with("    velocity at origin") {
            "    velocity at origin  [..] m/s".to_string()
        } else if let Some(rest) = l.strip_prefix("screwgrasp batch: ") {
            // "N problems in T s (R/s, J threads): counts"
            let (count, tail) = rest.split_once(" in ").unwrap_or((rest, ""));
            let counts = tail.split_once("): ").map_or("", |x| x.1);
            format!("screwgrasp batch: {count} in [..]: {counts}")
        } else if l.starts_with("{\"file\"") && l.contains("\"median_s\"") {
            let mut v: Value = serde_json::from_str(l).unwrap_or(Value::Null);
            mask_json(&mut v, &["median_s", "min_s", "iterations"]);
            v.to_string()
        } else {
            l.to_string()
        };
        out.push(masked);
    }
    out.join("\n") + "\n"
}
