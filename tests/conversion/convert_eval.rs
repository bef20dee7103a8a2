//! The offline converter on the conversion evaluation set (`tests/convert_eval/`): the
//! training part converts exactly, the held-out part (not used to write rules) stays at
//! its measured score, and `souschef eval convert` reports matches and a diff.

use std::path::{Path, PathBuf};
use std::process::Command;

use souschef::recipe::offline;

fn set(part: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/convert_eval")
        .join(part)
}

/// (name, converted calls, expected calls) of every recipe of a part.
fn converted(part: &str) -> Vec<(String, Vec<String>, Vec<String>)> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(set(part))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    names.sort();
    names
        .iter()
        .map(|recipe| {
            let text = std::fs::read_to_string(recipe).unwrap();
            let expected = std::fs::read_to_string(recipe.with_extension("functions")).unwrap();
            let got = offline::convert(&text, None)
                .calls
                .iter()
                .map(|c| c.to_string())
                .collect();
            let expected = expected
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .map(str::to_string)
                .collect();
            let name = recipe.file_stem().unwrap().to_string_lossy().into_owned();
            (name, got, expected)
        })
        .collect()
}

#[test]
fn the_set_has_forty_recipes_in_two_parts() {
    let train = converted("train").len();
    let held_out = converted("held-out").len();
    assert!(train + held_out >= 40, "{train} + {held_out}");
    assert!(held_out >= 10);
}

#[test]
fn every_training_recipe_converts_exactly() {
    let wrong: Vec<String> = converted("train")
        .into_iter()
        .filter(|(_, got, expected)| got != expected)
        .map(|(name, got, expected)| format!("{name}:\n  got {got:?}\n  want {expected:?}"))
        .collect();
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn the_held_out_recipes_keep_their_score() {
    let results = converted("held-out");
    let exact = results.iter().filter(|(_, got, want)| got == want).count();
    assert!(
        exact >= 15,
        "{exact}/{} held-out recipes exact",
        results.len()
    );
}

#[test]
fn eval_convert_reports_exact_matches_and_a_diff() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("good.md"), "Melt the butter in the pan.\n").unwrap();
    std::fs::write(
        dir.path().join("good.functions"),
        "pour(butter, frying-pan)\nheat(butter, melt)\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("off.md"),
        "Fry the egg in the pan until done.\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("off.functions"),
        "pour(egg, frying-pan)\ncook(egg, golden)\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_souschef"))
        .args(["eval", "convert", "--recipes"])
        .arg(dir.path())
        .current_dir(dir.path())
        .env("NO_COLOR", "1")
        .env_remove("SOUSCHEF_CONFIG")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("exact: 1/2"), "{stdout}");
    assert!(stdout.contains("      pour(egg, frying-pan)"), "{stdout}");
    assert!(stdout.contains("    - cook(egg, golden)"), "{stdout}");
    assert!(stdout.contains("    + cook(egg, cooked-egg)"), "{stdout}");
}
