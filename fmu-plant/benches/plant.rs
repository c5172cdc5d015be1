//! Plant throughput: one simulated second at a 1 ms communication step with ripple
//! on, through the FMI layer's safe API (the same code path as fmi2DoStep minus the
//! pointer checks). Report simulated seconds per wall second = 1 / median.

use criterion::{Criterion, criterion_group, criterion_main};
use fmi2::{Context, Instance, Model, Status};
use fmu_plant::DieCushionPlant;

fn vr(name: &str) -> u32 {
    DieCushionPlant::variables().iter().position(|v| v.name == name).unwrap() as u32
}

fn one_simulated_second(ripple: bool) {
    let sink: fmi2::instance::LogSink = Box::new(|_: Status, _: &str, _: &str| {});
    let mut p: Instance<DieCushionPlant> = Instance::new("bench", false, sink, Context::default()).unwrap();
    p.set_boolean(&[vr("ripple")], &[ripple]).unwrap();
    p.set_real(&[vr("pump_speed_cmd")], &[649.714]).unwrap();
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    let h = 1e-3;
    let outputs = [vr("pressure_sensor"), vr("position_sensor")];
    let mut y = [0.0; 2];
    for k in 0..1000 {
        p.do_step(k as f64 * h, h).unwrap();
        p.get_real(&outputs, &mut y).unwrap();
    }
    std::hint::black_box(y);
}

fn plant(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_1s_at_1ms");
    g.sample_size(30);
    g.bench_function("ripple_on", |b| b.iter(|| one_simulated_second(true)));
    g.bench_function("ripple_off", |b| b.iter(|| one_simulated_second(false)));
    g.finish();
}

criterion_group!(benches, plant);
criterion_main!(benches);
