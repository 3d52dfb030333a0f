//! Basis rendering of the built-in demo scene, at a reduced resolution and at the demo's own
//! settings, and the direct (one-image) renderer at the reduced resolution for comparison.

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use relight::{render_basis, render_direct, NoProgress, Plan, Scene};
use std::hint::black_box;
use std::time::Duration;

fn demo_scene(size: Option<(u32, u32, u32)>) -> Scene {
    let mut scene = Scene::from_toml(relight::demo::SCENE, "demo", ".").expect("demo scene");
    if let Some((width, height, spp)) = size {
        scene.render.width = width;
        scene.render.height = height;
        scene.render.spp = spp;
    }
    scene
}

fn bench_render(c: &mut Criterion) {
    let small = demo_scene(Some((160, 120, 4)));
    let small_plan = Plan::new(&small);
    let small_rig = small.rig();
    {
        let mut group = c.benchmark_group("render/demo_160x120_spp4");
        group
            .measurement_time(Duration::from_secs(5))
            .warm_up_time(Duration::from_secs(1))
            .sample_size(20);
        group.bench_function("basis", |b| {
            b.iter(|| black_box(render_basis(&small, &small_plan, &NoProgress).unwrap()))
        });
        group.bench_function("direct", |b| {
            b.iter(|| {
                black_box(render_direct(&small, &small_plan, &small_rig, &NoProgress).unwrap())
            })
        });
        group.finish();
    }

    let full = demo_scene(None);
    let full_plan = Plan::new(&full);
    let mut group = c.benchmark_group(format!(
        "render/demo_{}x{}_spp{}",
        full.render.width, full.render.height, full.render.spp
    ));
    // One render per sample: seconds each, so flat sampling keeps it to about ten renders.
    group
        .sampling_mode(SamplingMode::Flat)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(10);
    group.bench_function("basis", |b| {
        b.iter(|| black_box(render_basis(&full, &full_plan, &NoProgress).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
