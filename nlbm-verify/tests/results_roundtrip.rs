//! `nlbm verify --update` reads results.json, keeps the cases it does not
//! run and writes the file again: every number of a kept case must come
//! back with the same value. serde_json's default float parser is off by
//! an ulp on some inputs (it read `8.37054820813856e-9` as its neighbour),
//! so the workspace enables its `float_roundtrip` feature; this test reads
//! the committed standard results and checks the round trip number by
//! number against Rust's exact `str::parse::<f64>`.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use nlbm_verify::results::Results;

/// The numeric tokens of a JSON text, in order, parsed exactly.
fn numbers(text: &str) -> Vec<f64> {
    let mut out = Vec::new();
    let mut in_string = false;
    let mut escaped = false;
    let mut token = String::new();
    for ch in text.chars() {
        if in_string {
            match (escaped, ch) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => {}
            }
            continue;
        }
        // a number starts with a digit or '-' (not the 'e' of `true`)
        let starts = ch.is_ascii_digit() || ch == '-';
        let goes_on = starts || matches!(ch, '+' | '.' | 'e' | 'E');
        if (token.is_empty() && starts) || (!token.is_empty() && goes_on) {
            token.push(ch);
            continue;
        }
        if !token.is_empty() {
            out.push(token.parse::<f64>().unwrap());
            token.clear();
        }
        if ch == '"' {
            in_string = true;
        }
    }
    out
}

#[test]
fn kept_cases_keep_every_number_through_a_read_and_write() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../reports/standard/results.json"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let r: Results = serde_json::from_str(&text).unwrap();
    let again = serde_json::to_string_pretty(&r).unwrap();
    let (a, b) = (numbers(&text), numbers(&again));
    assert!(a.len() > 500, "{} numbers: not the results file?", a.len());
    assert_eq!(a.len(), b.len(), "number count");
    // exact: the values are copied, not computed
    let changed: Vec<(f64, f64)> = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.to_bits() != y.to_bits())
        .map(|(x, y)| (*x, *y))
        .take(5)
        .collect();
    assert!(changed.is_empty(), "values changed: {changed:?}");
}
