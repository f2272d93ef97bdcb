//! No heap allocation inside the stepping loop: a counting allocator shows that the number of
//! allocations of a run does not grow with its length. It counts the allocations of the
//! calling thread only, so the other tests of the binary, running beside it, do not count.

use crate::common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Const-initialised and without a destructor: reading it never allocates.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

/// Allocations of this thread so far.
fn allocations() -> usize {
    ALLOCS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // `try_with`: a thread being torn down has no counter left; its allocations are not
        // the stepping loop's.
        let _ = ALLOCS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations of one run of `model` (built from these `--set`s) for `cycles` recorded cycles.
fn allocations_of(
    model: &dyn Fn(&[String]) -> geardyn::model::Model,
    cycles: u32,
    integrator: &str,
    isa: geardyn::solver::Isa,
) -> usize {
    let m = model(&[
        format!("solver.record_cycles={cycles}"),
        format!("solver.integrator=\"{integrator}\""),
    ]);
    let before = allocations();
    let mut sim = geardyn::solver::Simulation::new(&m).unwrap();
    let mut rows = 0u64;
    sim.run_on(isa, &mut |_: &geardyn::sample::Sample| {
        rows += 1;
        Ok::<(), std::convert::Infallible>(())
    })
    .unwrap();
    allocations() - before
}

#[test]
fn stepping_loop_does_not_allocate() {
    // The rectangular wave with eq. (5) modification, and the per-pair potential-energy mesh
    // with tip relief (its Chebyshev table and pair sums).
    let wave = |sets: &[String]| {
        let mut sets = sets.to_vec();
        sets.push("meshes.*.modification.rho_um=6".into());
        common::model("reference", &sets)
    };
    let pairs = |sets: &[String]| common::example_model("spur_pair", sets);
    for (name, model) in [
        ("wave", &wave as &dyn Fn(&[String]) -> geardyn::model::Model),
        ("per-pair", &pairs),
    ] {
        // Both compilations of the loop (tests/isa.rs).
        for isa in [geardyn::solver::Isa::Avx2, geardyn::solver::Isa::Baseline] {
            for integrator in ["rk4", "dopri5"] {
                // 6 cycles, not fewer: every mesh then has a whole cycle in both runs, so the
                // end of the run (the per-cycle peak table, one row per such mesh) allocates
                // alike; the loop itself allocates nothing.
                let short = allocations_of(model, 6, integrator, isa);
                let long = allocations_of(model, 40, integrator, isa);
                assert_eq!(
                    short, long,
                    "{name} {integrator} {isa:?}: allocations grow with run length ({short} vs \
                     {long})"
                );
            }
        }
    }
}
