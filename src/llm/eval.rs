//! Scoring conversions against annotated sequences (`souschef eval convert`): exact
//! match, the edit distance over calls, and which calls are missing, extra, or differ
//! only in their arguments, as the paper compares models and recipe partitions.

use serde::Serialize;

/// How a converted sequence differs from its annotation.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Comparison {
    /// Whether the two sequences are the same, call for call.
    pub exact: bool,
    /// The edit distance over whole calls (insertions, deletions, substitutions).
    pub distance: usize,
    /// Annotated calls the conversion lacks.
    pub missing: Vec<String>,
    /// Converted calls the annotation lacks.
    pub extra: Vec<String>,
    /// Calls of the same function with other arguments: (annotated, converted).
    pub argument_differences: Vec<(String, String)>,
}

/// Compares the converted calls `got` with the annotated ones `expected`.
pub fn compare(expected: &[String], got: &[String]) -> Comparison {
    let (n, m) = (expected.len(), got.len());
    let name = |c: &str| c.split('(').next().unwrap_or("").to_string();
    let same_function = |i: usize, j: usize| name(&expected[i]) == name(&got[j]);
    // The plain edit distance over calls, every substitution costing one.
    let distance = edit_table(n, m, |i, j| Some(usize::from(expected[i] != got[j])))[n][m];
    // The breakdown: a substitution is only an argument difference (same function);
    // calls of different functions are one missing and one extra call.
    let w = edit_table(n, m, |i, j| {
        if expected[i] == got[j] {
            Some(0)
        } else if same_function(i, j) {
            Some(1)
        } else {
            None
        }
    });
    let (mut i, mut j) = (n, m);
    let (mut missing, mut extra, mut args) = (Vec::new(), Vec::new(), Vec::new());
    while i > 0 || j > 0 {
        let diagonal = i > 0 && j > 0;
        if diagonal && expected[i - 1] == got[j - 1] && w[i][j] == w[i - 1][j - 1] {
            i -= 1;
            j -= 1;
        } else if diagonal && same_function(i - 1, j - 1) && w[i][j] == w[i - 1][j - 1] + 1 {
            args.push((expected[i - 1].clone(), got[j - 1].clone()));
            i -= 1;
            j -= 1;
        } else if i > 0 && w[i][j] == w[i - 1][j] + 1 {
            missing.push(expected[i - 1].clone());
            i -= 1;
        } else {
            extra.push(got[j - 1].clone());
            j -= 1;
        }
    }
    missing.reverse();
    extra.reverse();
    args.reverse();
    Comparison {
        exact: expected == got,
        distance,
        missing,
        extra,
        argument_differences: args,
    }
}

/// One line of a diff between an annotated and a converted sequence.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", content = "call", rename_all = "lowercase")]
pub enum DiffLine {
    /// In both, at this place.
    Same(String),
    /// Annotated, not converted.
    Missing(String),
    /// Converted, not annotated.
    Extra(String),
}

/// The line diff of `expected` and `got` (a longest common subsequence), in order:
/// calls both have, calls only the annotation has, calls only the conversion has.
pub fn diff(expected: &[String], got: &[String]) -> Vec<DiffLine> {
    let (n, m) = (expected.len(), got.len());
    // lcs[i][j]: the longest common subsequence of expected[i..] and got[j..].
    let mut lcs = vec![vec![0usize; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            lcs[i][j] = if expected[i] == got[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::new();
    while i < n || j < m {
        if i < n && j < m && expected[i] == got[j] {
            out.push(DiffLine::Same(expected[i].clone()));
            i += 1;
            j += 1;
        } else if i < n && (j == m || lcs[i + 1][j] >= lcs[i][j + 1]) {
            out.push(DiffLine::Missing(expected[i].clone()));
            i += 1;
        } else {
            out.push(DiffLine::Extra(got[j].clone()));
            j += 1;
        }
    }
    out
}

/// The edit table of two sequences of lengths `n` and `m`: insertions and deletions cost
/// one, pairing item `i` with item `j` costs `pair(i, j)` (`None`: not allowed).
fn edit_table(n: usize, m: usize, pair: impl Fn(usize, usize) -> Option<usize>) -> Vec<Vec<usize>> {
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let gap = (d[i - 1][j] + 1).min(d[i][j - 1] + 1);
            d[i][j] = match pair(i - 1, j - 1) {
                Some(cost) => gap.min(d[i - 1][j - 1] + cost),
                None => gap,
            };
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calls(text: &[&str]) -> Vec<String> {
        text.iter().map(|c| c.to_string()).collect()
    }

    #[test]
    fn the_diff_keeps_the_order_of_both_sequences() {
        let expected = calls(&[
            "pour(egg, pot)",
            "boil(egg, three-minutes)",
            "turn-off-stove(pot)",
        ]);
        let got = calls(&[
            "pour(egg, pot)",
            "cook(egg, three-minutes)",
            "turn-off-stove(pot)",
        ]);
        assert_eq!(
            diff(&expected, &got),
            [
                DiffLine::Same("pour(egg, pot)".into()),
                DiffLine::Missing("boil(egg, three-minutes)".into()),
                DiffLine::Extra("cook(egg, three-minutes)".into()),
                DiffLine::Same("turn-off-stove(pot)".into()),
            ]
        );
        assert!(
            diff(&expected, &expected)
                .iter()
                .all(|d| matches!(d, DiffLine::Same(_)))
        );
        assert_eq!(diff(&[], &got).len(), 3);
    }

    #[test]
    fn identical_sequences_match_exactly() {
        let a = calls(&["pour(egg, pot)", "boil(egg, three-minutes)"]);
        let c = compare(&a, &a);
        assert!(c.exact);
        assert_eq!(c.distance, 0);
        assert!(c.missing.is_empty() && c.extra.is_empty() && c.argument_differences.is_empty());
    }

    #[test]
    fn the_papers_faults_are_told_apart() {
        // The model dropped pour(broccoli, pot), used cook for boiling, and added a call.
        let expected = calls(&[
            "boil(water, boiled-water)",
            "pour(broccoli, pot)",
            "boil(broccoli, three-minutes)",
            "turn-off-stove(pot)",
        ]);
        let got = calls(&[
            "boil(water, boiled-water)",
            "cook(broccoli, three-minutes)",
            "turn-off-stove(pot)",
            "turn-off-stove(frying-pan)",
        ]);
        let c = compare(&expected, &got);
        assert!(!c.exact);
        assert_eq!(c.distance, 3);
        assert_eq!(
            c.extra,
            [
                "cook(broccoli, three-minutes)",
                "turn-off-stove(frying-pan)"
            ]
        );
        assert_eq!(
            c.missing,
            ["pour(broccoli, pot)", "boil(broccoli, three-minutes)"]
        );
        let args = compare(
            &calls(&["stir-fry(broccoli, twenty-seconds, spatula)"]),
            &calls(&["stir-fry(broccoli, twenty-seconds, pan)"]),
        );
        assert_eq!(args.distance, 1);
        assert_eq!(args.argument_differences.len(), 1);
        assert!(args.missing.is_empty() && args.extra.is_empty());
    }
}
