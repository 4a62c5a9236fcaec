//! The table of scene keys (`nlbm_cases::scene::KEYS`) against the key
//! tables of `docs/scenes.md`: the same keys per table, with the same unit
//! and default, both ways.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use nlbm_cases::scene::KEYS;
use std::collections::BTreeMap;

/// (table, key) -> (unit, default) of every row of the documentation's
/// tables headed `| key | unit | allowed |` (and `| default |`), under
/// the section headings `` ### `[table]` `` and `` ### `[[table]]`... ``.
fn documented() -> BTreeMap<(String, String), (String, String)> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/scenes.md");
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = BTreeMap::new();
    let (mut table, mut in_keys) = (None::<String>, false);
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("### `[") {
            table = Some(
                h.trim_start_matches('[')
                    .split(']')
                    .next()
                    .unwrap()
                    .to_string(),
            );
            in_keys = false;
            continue;
        }
        if line.starts_with("## ") {
            table = None;
        }
        let Some(t) = &table else { continue };
        if !line.starts_with('|') {
            in_keys = false;
            continue;
        }
        // cells, splitting at `|` but not at the escaped `\|`
        let cells: Vec<String> = line
            .replace("\\|", "\u{1}")
            .trim()
            .trim_matches('|')
            .split('|')
            .map(|c| c.trim().replace('\u{1}', "\\|"))
            .collect();
        if cells.len() >= 3 && cells[0] == "key" && cells[1] == "unit" {
            in_keys = true;
            continue;
        }
        if !in_keys || cells[0].starts_with("---") {
            continue;
        }
        let key = cells[0].trim_matches('`').to_string();
        let default = cells.get(3).cloned().unwrap_or_default();
        let old = out.insert((t.clone(), key.clone()), (cells[1].clone(), default));
        assert!(old.is_none(), "[{t}] {key} documented twice");
    }
    out
}

#[test]
fn the_key_table_and_the_documentation_agree() {
    let docs = documented();
    let table: BTreeMap<(String, String), (String, String)> = KEYS
        .iter()
        .map(|k| {
            (
                (k.table.to_string(), k.key.to_string()),
                (k.unit.to_string(), k.default.to_string()),
            )
        })
        .collect();
    assert_eq!(table.len(), KEYS.len(), "a key listed twice in KEYS");
    for (k, v) in &table {
        assert_eq!(docs.get(k), Some(v), "[{}] {} in KEYS", k.0, k.1);
    }
    for (k, v) in &docs {
        assert_eq!(table.get(k), Some(v), "[{}] {} in docs/scenes.md", k.0, k.1);
    }
    // every table of the reader is covered
    for t in [
        "lattice", "material", "boundary", "solver", "loading", "output",
    ] {
        assert!(docs.keys().any(|(d, _)| d == t), "no key table for [{t}]");
    }
}
