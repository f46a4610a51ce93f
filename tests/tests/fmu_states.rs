//! FMU states through the packaged binary: get/set roll back bit-exactly, serialized states
//! continue in a fresh instance, bad buffers are refused.

mod fmu_support;

use agrivib_tests::fmi::{Instance, ERROR, OK};
use fmu_support::*;
use std::ffi::c_char;

// ---- FMU states ------------------------------------------------------------------------

fn run_and_record(i: &Instance, from: usize, steps: usize, h: f64) -> Vec<Vec<f64>> {
    let vrs = input_vrs();
    (from..from + steps)
        .map(|k| {
            assert_eq!(i.set_reals(&vrs, &wavy_input(k)), OK);
            assert_eq!(i.set_derivatives(&vrs[..1], &[1], &[0.01 * k as f64]), OK);
            i.step_ok(k as f64 * h, h);
            outputs_of(i)
        })
        .collect()
}

const STATE_PARAMETERS: [(&str, f64); 5] = [
    ("engine_excitation", 1.0),
    ("motor_excitation", 1.0),
    ("road_grade", 3.0),
    ("road_seed", 7.0),
    ("speed", 4.0),
];

#[test]
fn get_and_set_state_roll_back_bit_exactly() {
    let i = running(&STATE_PARAMETERS);
    let h = 1.0 / 2560.0;
    run_and_record(&i, 0, 100, h);
    let mut saved = i.get_state();
    let first = run_and_record(&i, 100, 200, h);
    assert_eq!(i.set_state(saved), OK);
    let again = run_and_record(&i, 100, 200, h);
    assert_eq!(first, again, "rollback is not bit-exact");
    // the same state once more, and a state overwritten in place
    assert_eq!(i.set_state(saved), OK);
    run_and_record(&i, 100, 50, h);
    let before = saved;
    assert_eq!(unsafe { (lib().f.get_fmu_state)(i.c, &mut saved) }, OK);
    assert_eq!(saved, before, "a given state is updated in place");
    let tail = run_and_record(&i, 150, 150, h);
    assert_eq!(i.set_state(saved), OK);
    assert_eq!(run_and_record(&i, 150, 150, h), tail);
    assert_eq!(&first[50..], &tail[..]);
    // rolling back across terminate
    assert_eq!(i.terminate(), OK);
    assert_eq!(i.set_state(saved), OK);
    i.step_ok(150.0 * h, h);
    assert_eq!(i.free_state(&mut saved), OK);
    assert!(saved.is_null());
}

#[test]
fn a_serialized_state_continues_in_a_fresh_instance() {
    let h = 1.0 / 2560.0;
    let i = running(&STATE_PARAMETERS);
    run_and_record(&i, 0, 100, h);
    let mut state = i.get_state();
    let bytes = i.serialize(state);
    let expected = run_and_record(&i, 100, 200, h);

    // a fresh instance, never initialised, other parameters set
    let fresh = instance("fresh");
    assert_eq!(fresh.enter_initialization(), OK);
    assert_eq!(fresh.set_parameter("K1", 1e6), OK);
    let mut restored = fresh.deserialize(&bytes).expect("deserialize");
    assert_eq!(fresh.set_state(restored), OK);
    assert_eq!(fresh.get_integer("road_grade"), Ok(3));
    assert_eq!(fresh.get("K1"), 400e3);
    assert_eq!(run_and_record(&fresh, 100, 200, h), expected);
    // deserializing into an existing state overwrites it
    let s = unsafe {
        (lib().f.deserialize_fmu_state)(
            fresh.c,
            bytes.as_ptr() as *const c_char,
            bytes.len(),
            &mut restored,
        )
    };
    assert_eq!(s, OK);
    assert_eq!(fresh.set_state(restored), OK);
    assert_eq!(run_and_record(&fresh, 100, 200, h), expected);
    // serialization is deterministic
    assert_eq!(fresh.serialize(restored), bytes);
    fresh.free_state(&mut restored);
    i.free_state(&mut state);
    // a state serialized before initialisation
    let early = instance("early");
    assert_eq!(early.enter_initialization(), OK);
    assert_eq!(early.set_parameter("Me", 900.0), OK);
    let mut s0 = early.get_state();
    let b0 = early.serialize(s0);
    let other = instance("other");
    let mut r0 = other.deserialize(&b0).unwrap();
    assert_eq!(other.set_state(r0), OK);
    assert_eq!(other.get("Me"), 900.0);
    assert_eq!(other.exit_initialization(), OK);
    early.free_state(&mut s0);
    other.free_state(&mut r0);
}

#[test]
fn truncated_altered_or_foreign_buffers_are_refused() {
    let i = running(&STATE_PARAMETERS);
    i.step_ok(0.0, 0.01);
    let state = i.get_state();
    let bytes = i.serialize(state);
    let refused = |buffer: &[u8], what: &str| {
        let j = instance("refuse");
        assert_eq!(j.deserialize(buffer), Err(ERROR), "{what} accepted");
        assert!(
            j.callbacks.logged(&["fmi2DeSerializeFMUstate"]),
            "{what}: no message {:?}",
            j.callbacks.messages()
        );
    };
    for n in [
        0,
        1,
        8,
        27,
        40,
        bytes.len() / 2,
        bytes.len() - 9,
        bytes.len() - 1,
    ] {
        refused(&bytes[..n], &format!("truncated to {n}"));
    }
    let mut padded = bytes.clone();
    padded.push(0);
    refused(&padded, "padded");
    for k in [0, 9, 13, 30, 100, bytes.len() / 2, bytes.len() - 1] {
        let mut altered = bytes.clone();
        altered[k] ^= 0x04;
        refused(&altered, &format!("byte {k} altered"));
    }
    let foreign: Vec<u8> = (0..bytes.len()).map(|k| (k * 31 + 7) as u8).collect();
    refused(&foreign, "foreign bytes");
    // a state of another build: same layout, other GUID hash, valid checksum
    let mut other_build = bytes.clone();
    other_build[12] ^= 0xff;
    let body = other_build.len() - 8;
    let checksum = fnv1a64(&other_build[..body]);
    other_build[body..].copy_from_slice(&checksum.to_le_bytes());
    refused(&other_build, "another build's state");
    let j = instance("refuse");
    assert!(j.deserialize(&other_build).is_err());
    assert!(j.callbacks.logged(&["GUID"]));
    // serializing into a buffer of the wrong size
    let mut small = vec![0u8; bytes.len() - 1];
    let s = unsafe {
        (lib().f.serialize_fmu_state)(i.c, state, small.as_mut_ptr() as *mut c_char, small.len())
    };
    assert_eq!(s, ERROR);
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
