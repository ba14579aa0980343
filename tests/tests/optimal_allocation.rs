//! What the optimal load distribution allocates after warm-up (issue 14): a counting global
//! allocator as in `no_allocation.rs`.
#![allow(unsafe_code)] // the GlobalAlloc impl below; it only forwards to `System`.

use cc_core::DistributionSpec;
use cc_core::chain::optimal::{Contact, GraspModel, OptimalDistribution, OptimalProblem, OptimalStatus};
use cc_core::chain::{ClosedChainData, forward_dynamics};
use cc_tests::chain::{chain_of, random_states};
use nalgebra::Vector3;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Counts only on the thread that asked, so tests running in parallel do not add up.
    static ACTIVE: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    let _ = ACTIVE.try_with(|a| {
        if a.get() {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: forwards every call to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made by this thread during 100 calls of `f` after one warm-up call.
fn allocations_during(mut f: impl FnMut()) -> usize {
    f(); // warm-up
    ALLOCATIONS.with(|n| n.set(0));
    ACTIVE.with(|a| a.set(true));
    for _ in 0..100 {
        f();
    }
    ACTIVE.with(|a| a.set(false));
    ALLOCATIONS.with(|n| n.get())
}

/// What one optimal-distribution solve allocates once the solver is built (the module docs
/// cite this test): one heap allocation per solve. Reading clarabel 0.11.1 places it in its
/// `solve()`'s timer bookkeeping (`timers.rs`: each solve resets the "solve" timer, dropping the
/// nested timer maps it then rebuilds); the assembly, the in-place data update and the result
/// are preallocated. The bound fails if a change adds any.
#[test]
fn allocations_per_solve_after_warm_up() {
    let model = chain_of(&["ur5", "panda"], DistributionSpec::example2(vec![0.5, 0.5]));
    let mut data = ClosedChainData::new(&model);
    let (q, qd) = random_states(&model, 1, 3).remove(0);
    forward_dynamics(&model, &mut data, &q, &qd, &vec![1.0; model.dof()]).unwrap();
    let qdd = data.qdd.as_slice().to_vec();
    let mut problem = OptimalProblem::new(&model);
    problem.grasps = vec![
        GraspModel::Contacts(vec![
            Contact::new(Vector3::new(0.0, 0.04, 0.01), Vector3::new(0.0, -1.0, 0.0), 0.5),
            Contact::new(Vector3::new(0.0, 0.04, -0.01), Vector3::new(0.0, -1.0, 0.0), 0.5),
            Contact::new(Vector3::new(0.0, -0.04, 0.01), Vector3::new(0.0, 1.0, 0.0), 0.5),
            Contact::new(Vector3::new(0.0, -0.04, -0.01), Vector3::new(0.0, 1.0, 0.0), 0.5),
        ]);
        2
    ];
    problem.torque_limits = Some(OptimalProblem::urdf_torque_limits(&model));
    let mut solver = OptimalDistribution::new(&model, problem).unwrap();
    let mut statuses = Vec::with_capacity(200);
    let count = allocations_during(|| {
        let r = solver.solve(&model, &q, &qd, &qdd).unwrap();
        statuses.push(r.status);
    });
    assert!(statuses.iter().all(|s| *s == OptimalStatus::Optimal));
    assert!(count <= 100, "{count} allocations in 100 solves (at most one per solve expected)");
}
