//! The packaged FMU's life cycle: debug logging, reset, many instances on threads, load/unload
//! cycles without leaks, no panic across the C boundary.

mod fmu_support;

use agrivib_tests::fmi::{self, Instance, Library, ERROR, OK};
use fmu_support::*;
use std::sync::{RwLock, RwLockReadGuard};

/// The leak test measures the resident set of this process: it runs alone (write lock) while
/// every other test holds a read lock.
static EXCLUSIVE: RwLock<()> = RwLock::new(());

fn shared() -> RwLockReadGuard<'static, ()> {
    EXCLUSIVE.read().unwrap_or_else(|e| e.into_inner())
}

// ---- logging ---------------------------------------------------------------------------

#[test]
fn debug_logging_follows_the_categories() {
    let _shared = shared();
    let i = Instance::with_logging(lib(), md(), "log", false);
    i.initialize(0.0, None, &[]);
    i.step_ok(0.0, 0.1);
    assert!(!i
        .callbacks
        .messages()
        .iter()
        .any(|m| m.category == "logCalls"));
    assert_eq!(i.set_debug_logging(true, &["logCalls"]), OK);
    i.step_ok(0.1, 0.1);
    let msgs = i.callbacks.messages();
    let call = msgs
        .iter()
        .find(|m| m.message.starts_with("fmi2DoStep("))
        .expect("logCalls");
    assert_eq!(call.category, "logCalls");
    assert_eq!(call.instance, "log");
    assert_eq!(call.status, OK);
    assert!(!msgs.iter().any(|m| m.category == "logEvents"));
    // everything on, then everything off: even errors are then silent
    assert_eq!(i.set_debug_logging(true, &[]), OK);
    assert_eq!(i.terminate(), OK);
    assert!(i
        .callbacks
        .messages()
        .iter()
        .any(|m| m.category == "logEvents"));
    assert_eq!(i.set_debug_logging(false, &["logAll"]), OK);
    i.callbacks.clear();
    assert_eq!(i.step(0.2, 0.1), ERROR);
    assert!(i.callbacks.messages().is_empty());
    // an unknown category is an error
    let j = running(&[]);
    assert_eq!(j.set_debug_logging(true, &["logNoSuchThing"]), ERROR);
    assert!(j.callbacks.logged(&["logNoSuchThing"]));
    let error = &j.callbacks.messages()[0];
    assert_eq!(
        (error.status, error.category.as_str()),
        (ERROR, "logStatusError")
    );
    // declared categories are the modelDescription's
    let xml = &fmi::unpacked().model_description;
    for c in [
        "logEvents",
        "logCalls",
        "logStatusWarning",
        "logStatusDiscard",
        "logStatusError",
        "logStatusFatal",
        "logAll",
    ] {
        assert!(xml.contains(&format!("<Category name=\"{c}\"")), "{c}");
        assert_eq!(j.set_debug_logging(true, &[c]), OK, "{c}");
    }
}

#[test]
fn reset_returns_to_the_start_values() {
    let _shared = shared();
    let i = instance("reset");
    let fresh = instance("fresh");
    i.initialize(0.0, Some(5.0), &[("engine_excitation", 1.0), ("K1", 5e5)]);
    assert_eq!(i.set_reals(&[i.vr("F_engine")], &[10.0]), OK);
    assert_eq!(i.set_derivatives(&[i.vr("F_engine")], &[1], &[10.0]), OK);
    i.step_ok(0.0, 1.0);
    assert_eq!(i.reset(), OK);
    assert_eq!(i.enter_initialization(), OK);
    assert_eq!(i.get("K1"), 400e3);
    assert_eq!(i.get("F_engine"), 0.0);
    assert_eq!(i.get_boolean("engine_excitation"), Ok(0));
    assert_eq!(i.exit_initialization(), OK);
    fresh.initialize(0.0, None, &[]);
    assert_eq!(i.set_reals(&[i.vr("F_motor_2")], &[3.0]), OK);
    assert_eq!(fresh.set_reals(&[i.vr("F_motor_2")], &[3.0]), OK);
    // no stop time any more, no derivative any more
    i.step_ok(0.0, 7.0);
    fresh.step_ok(0.0, 7.0);
    assert_eq!(outputs_of(&i), outputs_of(&fresh));
}

// ---- instances, threads, leaks ---------------------------------------------------------

/// Outputs after `steps` steps of a run whose engine speed is `rpm`.
fn solo_run(rpm: f64, steps: usize) -> Vec<f64> {
    let i = running(&[("engine_excitation", 1.0), ("engine_speed", rpm)]);
    for k in 0..steps {
        assert_eq!(i.set_reals(&input_vrs(), &wavy_input(k)), OK);
        i.step_ok(k as f64 * 1e-3, 1e-3);
    }
    outputs_of(&i)
}

#[test]
fn many_instances_are_independent_interleaved_and_on_threads() {
    let _shared = shared();
    let speeds = [900.0, 1200.0, 1500.0, 1800.0, 2100.0, 2400.0];
    let steps = 300;
    let alone: Vec<Vec<f64>> = speeds.iter().map(|&s| solo_run(s, steps)).collect();
    // interleaved in one thread
    let instances: Vec<Instance> = speeds
        .iter()
        .map(|&s| running(&[("engine_excitation", 1.0), ("engine_speed", s)]))
        .collect();
    for k in 0..steps {
        for i in &instances {
            assert_eq!(i.set_reals(&input_vrs(), &wavy_input(k)), OK);
            i.step_ok(k as f64 * 1e-3, 1e-3);
        }
    }
    for (i, expected) in instances.iter().zip(&alone) {
        assert_eq!(&outputs_of(i), expected);
    }
    // on threads at once, each with its own instances
    let handles: Vec<_> = speeds
        .iter()
        .map(|&s| {
            std::thread::spawn(move || (0..3).map(|_| solo_run(s, steps)).collect::<Vec<_>>())
        })
        .collect();
    for (h, expected) in handles.into_iter().zip(&alone) {
        for got in h.join().expect("a thread panicked") {
            assert_eq!(&got, expected);
        }
    }
}

#[test]
fn hundreds_of_instantiate_free_and_load_unload_cycles_leak_nothing() {
    let _alone = EXCLUSIVE.write().unwrap_or_else(|e| e.into_inner());
    // A private copy of the binary, so that unloading really unmaps it (the shared one stays
    // loaded by the other tests).
    let dir = fmi::TempDir::new("leak");
    let copy = dir.0.join("AgriVehicle11Dof.so");
    std::fs::copy(&fmi::unpacked().library, &copy).unwrap();
    let cycle = |lib: &Library| {
        let i = Instance::new(lib, md(), "cycle");
        i.initialize(0.0, None, &[("engine_excitation", 1.0)]);
        i.step_ok(0.0, 1e-3);
        let mut s = i.get_state();
        let bytes = i.serialize(s);
        let mut r = i.deserialize(&bytes).unwrap();
        i.free_state(&mut s);
        i.free_state(&mut r);
        assert_eq!(i.step(0.5, 1.0), ERROR); // an error message, too
    };
    let lib = Library::load(&copy).unwrap();
    for _ in 0..20 {
        cycle(&lib); // warm up the allocator
    }
    let before = fmi::resident_kb();
    for _ in 0..300 {
        cycle(&lib);
    }
    drop(lib);
    for _ in 0..200 {
        let lib = Library::load(&copy).unwrap();
        cycle(&lib);
    }
    let after = fmi::resident_kb();
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap();
    assert!(
        !maps.contains(&copy.display().to_string()),
        "the library is still mapped after its last unload"
    );
    // One cycle holds ~0.5 MB (model, discretisations, states); a leak of even a tenth of that
    // per cycle would add > 25 MB over 500 cycles. 16 MB leaves room for the allocator and
    // for the other tests running in this process at the same time.
    let growth = after.saturating_sub(before);
    assert!(
        growth < 16 * 1024,
        "resident set grew by {growth} kB over 500 cycles"
    );
}

#[test]
fn a_panic_inside_is_never_a_crash() {
    let _shared = shared();
    // Nothing in the interface panics on purpose; hostile input must end as fmi2Error.
    let i = running(&[]);
    let huge = 1e300;
    assert_eq!(i.step(0.0, huge), ERROR);
    assert!(i.callbacks.logged(&["communicationStepSize"]) || i.callbacks.logged(&["refused"]));
    let i = running(&[]);
    let garbage = [0u8; 64];
    let mut s: fmi::FmuState = garbage.as_ptr() as fmi::FmuState;
    assert_eq!(unsafe { (lib().f.free_fmu_state)(i.c, &mut s) }, ERROR);
}
