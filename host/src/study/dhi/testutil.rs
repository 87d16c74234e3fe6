//! Test helpers: DHI files built in memory.

use super::*;

pub(super) fn thesis() -> SeverityBands {
    SeverityBands::thesis()
}

pub(super) fn all(p: u8) -> [Option<u8>; N_ITEMS] {
    [Some(p); N_ITEMS]
}

/// A wide file: header `id,dhi1..dhi25`, one row per (id, answers).
pub(super) fn wide(delim: &str, rows: &[(&str, Vec<String>)]) -> String {
    let mut s = String::from("id");
    for i in 1..=N_ITEMS {
        s.push_str(&format!("{delim}dhi{i}"));
    }
    s.push('\n');
    for (id, answers) in rows {
        s.push_str(id);
        for a in answers {
            s.push_str(delim);
            s.push_str(&quote(a));
        }
        s.push('\n');
    }
    s
}

/// Quoted when it holds a delimiter.
pub(super) fn quote(a: &str) -> String {
    if a.contains([',', ';', '\t']) {
        format!("\"{a}\"")
    } else {
        a.to_string()
    }
}

/// The same answers as a long file `id,item,answer`.
pub(super) fn long(rows: &[(&str, Vec<String>)]) -> String {
    let mut s = String::from("id,item,answer\n");
    for (id, answers) in rows {
        for (i, a) in answers.iter().enumerate() {
            s.push_str(&format!("{id},{},{}\n", i + 1, quote(a)));
        }
    }
    s
}

pub(super) fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

pub(super) fn numbers(v: &[u8]) -> Vec<String> {
    v.iter().map(u8::to_string).collect()
}

pub(super) fn err_text(r: Result<ScoredFile, DhiError>) -> String {
    match r {
        Ok(f) => panic!("expected an error, got {f:?}"),
        Err(e) => e.to_string(),
    }
}

/// Original scale, item i answered by i % 3: 0 -> yes (4), 1 -> no (0),
/// 2 -> sometimes (2).
/// Physical 1,4,8,11,13,17,25 -> 0+0+2+2+0+2+0 = 6.
/// Functional 3,5,6,7,12,14,16,19,24 -> 4+2+4+0+4+2+0+0+4 = 20.
/// Emotional 2,9,10,15,18,20,21,22,23 -> 2+4+0+4+4+2+4+0+2 = 22.
/// Total 48 (8 items x 4 + 8 items x 2): moderate in both presets.
pub(super) fn original_mixed() -> Vec<String> {
    (1..=N_ITEMS)
        .map(|i| ["yes", "no", "sometimes"][i % 3].to_string())
        .collect()
}

/// Pt5 scale, item i answered (i - 1) % 5: 0,1,2,3,4,0,1,...
/// Physical 1,4,8,11,13,17,25 -> 0+3+2+0+2+1+4 = 12.
/// Functional 3,5,6,7,12,14,16,19,24 -> 2+4+0+1+1+3+0+3+3 = 17.
/// Emotional 2,9,10,15,18,20,21,22,23 -> 1+3+4+4+2+4+0+1+2 = 21.
/// Total 50 (5 x (0+1+2+3+4)): moderate in both presets.
pub(super) fn pt5_mixed() -> Vec<u8> {
    (0..N_ITEMS).map(|i| (i % 5) as u8).collect()
}
