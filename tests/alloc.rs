//! No heap allocation inside the stepping loop: a counting allocator shows that the number of
//! allocations of a run does not grow with its length.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(cycles: u32, integrator: &str) -> usize {
    let m = common::model(
        "reference",
        &[
            format!("solver.record_cycles={cycles}"),
            format!("solver.integrator=\"{integrator}\""),
            "meshes.*.modification.rho_um=6".into(),
        ],
    );
    let before = ALLOCS.load(Ordering::Relaxed);
    let sim = geardyn::solver::Simulation::new(&m).unwrap();
    let mut rows = 0u64;
    sim.run(&mut |_: &geardyn::sample::Sample| {
        rows += 1;
        Ok::<(), std::convert::Infallible>(())
    })
    .unwrap();
    ALLOCS.load(Ordering::Relaxed) - before
}

#[test]
fn stepping_loop_does_not_allocate() {
    for integrator in ["rk4", "dopri5"] {
        let short = allocations(2, integrator);
        let long = allocations(40, integrator);
        assert_eq!(
            short, long,
            "{integrator}: allocations grow with run length ({short} vs {long})"
        );
    }
}
