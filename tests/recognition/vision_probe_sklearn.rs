//! The probe's logistic regression agrees with scikit-learn's `LogisticRegression`
//! (lbfgs, same C, same class weighting) on the same features.

use crate::vision_peers;

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use souschef::vision::probe::LogisticRegression;

const SCRIPT: &str = r#"
import sys, numpy as np
from sklearn.linear_model import LogisticRegression
data = np.loadtxt(sys.argv[1], delimiter=",")
y, x = data[:, 0].astype(int), data[:, 1:]
for arg in sys.argv[2:]:
    c, balanced = arg.split(":")
    m = LogisticRegression(C=float(c), class_weight="balanced" if balanced == "1" else None,
                           max_iter=10000, tol=1e-8)
    m.fit(x, y)
    print(" ".join(str(v) for v in m.predict(x)))
"#;

/// Overlapping classes in 12 dimensions with correlated, differently scaled features.
fn features(n: usize, seed: u64) -> (DMatrix<f64>, Vec<bool>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let y: Vec<bool> = (0..n).map(|_| rng.random_bool(0.35)).collect();
    let mut x = DMatrix::zeros(n, 12);
    for i in 0..n {
        let base: f64 = rng.random_range(-1.0..1.0);
        for j in 0..12 {
            let noise: f64 = rng.random_range(-1.0..1.0) + rng.random_range(-1.0..1.0);
            let signal = if y[i] { 0.6 / (1.0 + j as f64) } else { 0.0 };
            x[(i, j)] = (noise + signal + 0.5 * base) * (1.0 + j as f64 * 0.3);
        }
    }
    (x, y)
}

#[test]
fn probe_agrees_with_scikit_learn() {
    if !vision_peers::python_has(&["numpy", "sklearn"], "scikit-learn") {
        return;
    }
    let (x, y) = features(800, 7);
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("features.csv");
    let mut text = String::new();
    for i in 0..x.nrows() {
        text.push_str(if y[i] { "1" } else { "0" });
        for j in 0..x.ncols() {
            text.push_str(&format!(",{:.17e}", x[(i, j)]));
        }
        text.push('\n');
    }
    std::fs::write(&csv, text).unwrap();
    let script = dir.path().join("fit.py");
    std::fs::write(&script, SCRIPT).unwrap();
    let cases = [
        (0.001, false),
        (0.05, false),
        (1.0, false),
        (100.0, false),
        (0.05, true),
        (1.0, true),
    ];
    let args: Vec<String> = cases
        .iter()
        .map(|(c, b)| format!("{c}:{}", *b as u8))
        .collect();
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(&csv)
        .args(&args)
        .env("OMP_NUM_THREADS", "1")
        .env("OPENBLAS_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(lines.len(), cases.len());
    for ((c, balanced), line) in cases.iter().zip(&lines) {
        let theirs: Vec<bool> = line.split(' ').map(|v| v == "1").collect();
        let model = LogisticRegression {
            balanced: *balanced,
            ..LogisticRegression::new(*c)
        }
        .fit(&x, &y, None);
        let ours: Vec<bool> = model.decision(&x).iter().map(|z| *z > 0.0).collect();
        let agree =
            ours.iter().zip(&theirs).filter(|(a, b)| a == b).count() as f64 / y.len() as f64;
        let acc =
            |p: &[bool]| p.iter().zip(&y).filter(|(a, b)| a == b).count() as f64 / y.len() as f64;
        let (ours_acc, theirs_acc) = (acc(&ours), acc(&theirs));
        assert!(
            agree >= 0.99,
            "C={c} balanced={balanced}: agreement {agree}"
        );
        assert!(
            (ours_acc - theirs_acc).abs() <= 0.01,
            "C={c} balanced={balanced}: accuracy {ours_acc} vs {theirs_acc}"
        );
        // The classes overlap, so this is a real comparison, not a separable toy.
        assert!(ours_acc < 0.95, "C={c}: features are too easy ({ours_acc})");
    }
}
