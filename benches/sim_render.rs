//! Simulator camera speed: one 320x240 frame of the pan and of the boiling pot (the
//! busiest view: bubbles and steam), rendered on one core, and the same with JPEG
//! encoding as `souschef sim record` does. 100 frames/s or more is the goal, i.e. at
//! most 10 ms per frame.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use image::RgbImage;
use image::codecs::jpeg::JpegEncoder;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use souschef::robot::sim::physics::{Level, Physics, VesselKind};
use souschef::robot::sim::render::{HEIGHT, Renderer, WIDTH};

fn scenes() -> Physics {
    let mut physics = Physics::new(ChaCha8Rng::seed_from_u64(1));
    physics.add(VesselKind::FryingPan, "butter");
    physics.add(VesselKind::FryingPan, "egg");
    physics.add(VesselKind::Pot, "water");
    physics.set_burner(VesselKind::FryingPan, Some(Level::Middle));
    physics.set_burner(VesselKind::Pot, Some(Level::High));
    physics.advance_to(Duration::from_secs(40));
    physics.pan.contents[0].progress = 0.5;
    physics.pot.temp_c = 100.0;
    physics
}

fn bench(c: &mut Criterion) {
    let physics = scenes();
    let mut group = c.benchmark_group("sim_render_320x240");
    group.throughput(Throughput::Elements(1));
    for (name, kind) in [
        ("pan", VesselKind::FryingPan),
        ("boiling_pot", VesselKind::Pot),
    ] {
        let mut renderer = Renderer::new(kind, WIDTH, HEIGHT, 7);
        let mut frame = RgbImage::new(WIDTH, HEIGHT);
        let mut t = 0.0;
        group.bench_function(name, |b| {
            b.iter(|| {
                t += 0.1;
                renderer.render(physics.vessel(kind), t, &mut frame);
                black_box(&frame);
            })
        });
    }
    let mut renderer = Renderer::new(VesselKind::Pot, WIDTH, HEIGHT, 7);
    let mut frame = RgbImage::new(WIDTH, HEIGHT);
    let mut jpeg = Vec::new();
    let mut t = 0.0;
    group.bench_function("boiling_pot_with_jpeg", |b| {
        b.iter(|| {
            t += 0.1;
            renderer.render(physics.vessel(VesselKind::Pot), t, &mut frame);
            jpeg.clear();
            let mut encoder = JpegEncoder::new_with_quality(&mut jpeg, 90);
            encoder.encode_image(&frame).expect("encoding to memory");
            black_box(&jpeg);
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
