//! One sample of the stroke sequencer and the controller allocates nothing, in every
//! phase: a counting global allocator around each sample of a recorded crank stroke.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use closed_loop::stroke::{Setup, Value, crank, plant, run};
use fmu_controller::control::stroke::{Source, draw_speed_min};
use fmu_controller::control::{Controller, Measurements, PA_PER_BAR, Sequencer};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: every call is forwarded unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_stroke_sample_allocates_nothing() {
    let controller = vec![("stroke_mode", Value::Integer(1)), ("use_slide_position", Value::Boolean(true))];
    let setup = Setup { plant: plant(&crank(120.0), 0.02, 0.01), controller: controller.clone(), end: 9.0 };
    let (samples, _) = run(&setup, &[]);
    // The controller and the sequencer the FMU builds for these parameters.
    let fmu = closed_loop::stroke::new_controller(&controller);
    let params = fmu.model().params();
    let stroke = fmu.model().stroke().clone();
    let speeds = (draw_speed_min(0.0, &params.model).max(params.mpc.speed_min), params.mpc.speed_min);
    let mut ctl = Controller::new(params.clone()).unwrap();
    let mut seq = Sequencer::new(stroke, params.model.clone(), params.sample_time, params.mpc.prediction_horizon, speeds);
    let measurements = |s: &closed_loop::stroke::StrokeSample| Measurements {
        pressure_ref: 10.0 * PA_PER_BAR,
        pressure: s.controller_inputs[0] * PA_PER_BAR,
        position: s.controller_inputs[1],
        pump_speed: s.controller_inputs[2],
    };
    ctl.reset(&measurements(&samples[0]), samples[0].controller_inputs[2]);
    let mut phases = [0usize; 6];
    let mut allocating = Vec::new();
    for s in &samples {
        let m = measurements(s);
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let command = seq.sample(&mut ctl, &m, s.controller_inputs[3], Source { value: m.pressure_ref, preview: None });
        let after = ALLOCATIONS.load(Ordering::Relaxed);
        std::hint::black_box(command);
        phases[seq.phase().code() as usize] += 1;
        if after != before {
            allocating.push((s.time, seq.phase(), after - before));
        }
    }
    assert!(phases[1..].iter().all(|&n| n > 0), "every phase ran: {phases:?}");
    assert!(allocating.is_empty(), "samples that allocated (time, phase, count): {:?}", &allocating[..allocating.len().min(10)]);
}
