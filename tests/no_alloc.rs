//! The kernel's step does not allocate once its buffers have grown: a counting global
//! allocator watches 300 steps of dense scenes (both laws, friction history, contact records,
//! Verlet rebuilds and spatial reordering at every rebuild included).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use rapier_dem::app::scene::Scene;
use rapier_dem::kernel::{Model, Reorder, RotationRule, Simulation};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: defers to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn scene(name: &str) -> Scene {
    let path = format!("{}/benches/scenes/{name}.json", env!("CARGO_MANIFEST_DIR"));
    Scene::from_path(&path).unwrap()
}

#[test]
fn steps_do_not_allocate_after_warm_up() {
    // One test function: the counter is global to the test binary.
    for (name, model, history) in [
        ("pile_1000", Model::Lammps2025, false),
        ("pile_1000", Model::Fraige, true),
        ("squares_512", Model::Lammps2025, false),
        ("hopper_2000", Model::Lammps2025, false),
    ] {
        let mut sc = scene(name);
        sc.model = model;
        if history {
            sc.history = Some(rapier_dem::kernel::FrictionHistory::default());
        }
        let dt = sc.run_spec(name).unwrap().dt;
        let mut field = sc.force_field(sc.default_skin());
        field.record_contacts = true;
        field.reorder = Reorder::Always;
        let mut sim = Simulation::new(
            sc.bodies.clone(),
            &sc.states,
            field,
            dt,
            sc.gravity,
            RotationRule::Richardson,
        );
        assert!(sim.field.is_reordered() || name == "squares_512");
        // Warm-up: buffers grow to their working size.
        for _ in 0..300 {
            sim.step();
        }
        // Buffers may still grow now and then (amortised doubling, when the number of pairs
        // or contacts reaches a new high); an allocation per step would show in every step.
        let (mut steps_allocating, mut total) = (0, 0);
        let builds = sim.field.neighbors().builds();
        for _ in 0..300 {
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            sim.step();
            let allocated = ALLOCATIONS.load(Ordering::Relaxed) - before;
            total += allocated;
            steps_allocating += u64::from(allocated > 0);
        }
        let rebuilt = sim.field.neighbors().builds() - builds;
        eprintln!(
            "{name} {model:?}: {steps_allocating} of 300 steps allocated ({total} times), {rebuilt} Verlet builds"
        );
        assert!(
            steps_allocating <= 5 && total <= 12,
            "{name} {model:?}: {steps_allocating} of 300 steps allocated ({total} times)"
        );
        assert!(
            !sim.pair_forces().contacts.is_empty(),
            "{name}: no contacts"
        );
    }
}
