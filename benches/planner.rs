//! End-to-end planner benchmark on small problems: parse + ground + search, per search,
//! on the copies of IPC problems under `tests/pddl/ipc/` (run `cargo bench --bench
//! planner`). Fast Downward spends about 0.1 s per call on such problems, mostly in its
//! Python translator.

use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use souschef::pddl;
use souschef::pddl::search::{Algorithm, Outcome, SearchConfig, solve};

const PROBLEMS: &[(&str, &str)] = &[
    ("blocks", "probBLOCKS-4-0.pddl"),
    ("gripper", "prob01.pddl"),
    ("logistics00", "probLOGISTICS-4-0.pddl"),
    ("miconic-fulladl", "f1-0.pddl"),
];

fn end_to_end(c: &mut Criterion) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/pddl/ipc");
    for &(domain_dir, problem) in PROBLEMS {
        let domain = dir.join(domain_dir).join("domain.pddl");
        let problem = dir.join(domain_dir).join(problem);
        for algorithm in Algorithm::ALL {
            let name = format!("{domain_dir}/{algorithm}");
            c.bench_function(&name, |b| {
                b.iter(|| {
                    let (d, p) = pddl::load_files(&domain, &problem).expect("fixture loads");
                    let grounded = pddl::ground(&d, &p).expect("fixture grounds");
                    let result = solve(&grounded.task, &SearchConfig::new(algorithm));
                    assert!(matches!(result.outcome, Outcome::Plan { .. }));
                    result.stats.expanded
                })
            });
        }
    }
}

criterion_group!(benches, end_to_end);
criterion_main!(benches);
