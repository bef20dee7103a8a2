//! Planning time of the five bundled recipes under both scenes, step by step and as a
//! whole recipe, from parsed inputs (domain parsed once, as the console does).

use std::collections::BTreeSet;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};

use souschef::recipe::plan::{Kitchen, PlanConfig};
use souschef::recipe::{Atom, Scene, bundled, compile_goals, parse_sequence};

#[path = "../tests/recipe_files/mod.rs"]
mod recipe_files;
use recipe_files::functions_file;

fn planning(c: &mut Criterion) {
    let kitchen = Kitchen::bundled().expect("the bundled domain parses");
    let config = PlanConfig::default();
    let mut group = c.benchmark_group("recipe_planning");
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(2));
    for recipe in bundled::RECIPES {
        let text = std::fs::read_to_string(functions_file(recipe)).expect("recipe file");
        for scene_name in bundled::SCENE_NAMES {
            let scene = Scene::parse(bundled::scene_text(recipe, scene_name).expect("scene"), "s")
                .expect("scene parses");
            let seq = parse_sequence(&text, "f", Some(&scene)).expect("sequence parses");
            let scene = seq.extend_scene(&scene);
            let steps = compile_goals(&seq);
            let state: BTreeSet<Atom> = scene.init.iter().cloned().collect();
            group.bench_function(format!("{recipe}/{scene_name}/stepwise"), |b| {
                b.iter(|| {
                    kitchen
                        .plan_stepwise(&scene, &steps, 0, &state, &config)
                        .expect("plan")
                })
            });
            group.bench_function(format!("{recipe}/{scene_name}/whole"), |b| {
                b.iter(|| {
                    kitchen
                        .plan_whole(&scene, &steps, 0, &state, &config)
                        .expect("plan")
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, planning);
criterion_main!(benches);
