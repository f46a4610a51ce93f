//! The FMU never aborts (issue 10): hostile counts, values, parameters, states and steps end
//! as `fmi2Error` with a message, through the packaged binary.
//!
//! Every case runs in its own process: each `#[test]` re-runs this test executable with
//! `--exact <its name>` and `AGRIVIB_FMU_LIMITS_CHILD=<its name>`, the child runs the body, and
//! the parent asserts that the child exited normally with its test passed. An abort (SIGABRT of
//! a failed allocation), a segfault or a hang (killed after [`CHILD_TIMEOUT`]) is a failure that
//! names the signal, not a crash of the whole suite.
//!
//! Arrays whose end matters are placed right before an inaccessible guard page
//! ([`Guarded`]), so that reading one entry past them faults at once instead of reading
//! whatever follows on the heap.

use agrivib_model::parameters::parameter_index;
use agrivib_tests::fmi::{self, Instance, Library, ModelDescription, ERROR, OK};
use std::ffi::{c_char, c_int, c_void, CString};
use std::process::Command;
use std::time::{Duration, Instant};

const CHILD: &str = "AGRIVIB_FMU_LIMITS_CHILD";
/// A child that runs longer than this is stuck (each body takes well under a second).
const CHILD_TIMEOUT: Duration = Duration::from_secs(120);
/// 2^40 entries: as large as the count, and far larger than any real array.
const HUGE: usize = 1 << 40;

/// Runs `body` in a child process (see the module doc), or runs it when this is that child.
fn isolated(name: &str, body: fn()) {
    if std::env::var(CHILD).as_deref() == Ok(name) {
        body();
        return;
    }
    let exe = std::env::current_exe().expect("the test executable");
    let mut child = Command::new(exe)
        .args([name, "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, name)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start the child test process");
    let started = Instant::now();
    loop {
        if child.try_wait().expect("poll the child").is_some() {
            break;
        }
        if started.elapsed() > CHILD_TIMEOUT {
            let _ = child.kill();
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("the child's output");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    use std::os::unix::process::ExitStatusExt;
    assert!(
        out.status.success(),
        "child `{name}` ended with {:?} (signal {:?}){}\n--- stdout\n{stdout}\n--- stderr\n{stderr}",
        out.status.code(),
        out.status.signal(),
        if started.elapsed() > CHILD_TIMEOUT {
            " after the timeout"
        } else {
            ""
        }
    );
    assert!(
        stdout.contains("test result: ok. 1 passed"),
        "child `{name}` did not run its test:\n{stdout}"
    );
}

fn lib() -> &'static Library {
    fmi::library()
}

fn md() -> &'static ModelDescription {
    fmi::model_description()
}

fn running(parameters: &[(&str, f64)]) -> Instance<'static> {
    let i = Instance::new(lib(), md(), "limits");
    i.initialize(0.0, None, parameters);
    i
}

fn assert_logged(i: &Instance, parts: &[&str]) {
    assert!(
        i.callbacks.logged(parts),
        "no message with {parts:?}: {:?}",
        i.callbacks.messages()
    );
}

extern "C" {
    fn mmap(
        addr: *mut c_void,
        len: usize,
        prot: c_int,
        flags: c_int,
        fd: c_int,
        off: i64,
    ) -> *mut c_void;
    fn mprotect(addr: *mut c_void, len: usize, prot: c_int) -> c_int;
    fn munmap(addr: *mut c_void, len: usize) -> c_int;
}

/// An array that ends where an inaccessible page begins: reading past its end faults.
struct Guarded<T: Copy> {
    base: *mut c_void,
    data: *mut T,
    len: usize,
}

/// 64 KiB: a whole number of pages for 4 KiB and 64 KiB page sizes.
const REGION: usize = 1 << 16;

impl<T: Copy> Guarded<T> {
    fn new(values: &[T]) -> Guarded<T> {
        const PROT_NONE: c_int = 0;
        const PROT_READ_WRITE: c_int = 3;
        const MAP_PRIVATE_ANONYMOUS: c_int = 0x02 | 0x20;
        let bytes = std::mem::size_of_val(values);
        assert!(bytes <= REGION);
        // SAFETY: a fresh anonymous mapping of two regions; the second is made inaccessible.
        unsafe {
            let base = mmap(
                std::ptr::null_mut(),
                2 * REGION,
                PROT_READ_WRITE,
                MAP_PRIVATE_ANONYMOUS,
                -1,
                0,
            );
            assert!(base as isize != -1, "mmap failed");
            let guard = (base as *mut u8).add(REGION);
            assert_eq!(mprotect(guard as *mut c_void, REGION, PROT_NONE), 0);
            let data = guard.sub(bytes) as *mut T;
            std::ptr::copy_nonoverlapping(values.as_ptr(), data, values.len());
            Guarded {
                base,
                data,
                len: values.len(),
            }
        }
    }

    fn ptr(&self) -> *const T {
        self.data
    }

    fn mut_ptr(&self) -> *mut T {
        self.data
    }

    fn values(&self) -> Vec<T> {
        // SAFETY: len entries were written at data.
        unsafe { std::slice::from_raw_parts(self.data, self.len).to_vec() }
    }
}

impl<T: Copy> Drop for Guarded<T> {
    fn drop(&mut self) {
        // SAFETY: the mapping made in new.
        unsafe {
            munmap(self.base, 2 * REGION);
        }
    }
}

/// A reference no variable has.
const NO_VARIABLE: u32 = 0;

// ---- value references: checked first, nothing allocated for the count ----------------------

/// A getter with a huge count: refused at the first bad reference, nothing written past it.
fn huge_count_get<T: Copy + Default + PartialEq + std::fmt::Debug>(
    function: unsafe extern "C" fn(fmi::Component, *const u32, usize, *mut T) -> c_int,
    valid: u32,
) {
    let i = running(&[]);
    // the bad reference first
    let vr = Guarded::new(&[NO_VARIABLE]);
    let out = Guarded::new(&[T::default()]);
    assert_eq!(
        unsafe { function(i.c, vr.ptr(), HUGE, out.mut_ptr()) },
        ERROR
    );
    assert_logged(&i, &["no variable has value reference 0"]);
    assert_eq!(out.values(), vec![T::default()], "a value was written");
    // a good reference, then a bad one: the call fails before anything past it is read
    let i = running(&[]);
    let vr = Guarded::new(&[valid, NO_VARIABLE]);
    let out = Guarded::new(&[T::default(), T::default()]);
    assert_eq!(
        unsafe { function(i.c, vr.ptr(), HUGE, out.mut_ptr()) },
        ERROR
    );
    assert_logged(&i, &["no variable has value reference 0"]);
}

#[test]
fn get_real_with_a_huge_count_is_refused_at_the_first_bad_reference() {
    isolated(
        "get_real_with_a_huge_count_is_refused_at_the_first_bad_reference",
        || huge_count_get(lib().f.get_real, md().vr("a_cab")),
    );
}

#[test]
fn get_integer_with_a_huge_count_is_refused_at_the_first_bad_reference() {
    isolated(
        "get_integer_with_a_huge_count_is_refused_at_the_first_bad_reference",
        || huge_count_get(lib().f.get_integer, md().vr("road_seed")),
    );
}

#[test]
fn get_boolean_with_a_huge_count_is_refused_at_the_first_bad_reference() {
    isolated(
        "get_boolean_with_a_huge_count_is_refused_at_the_first_bad_reference",
        || huge_count_get(lib().f.get_boolean, md().vr("engine_excitation")),
    );
}

#[test]
fn get_string_with_a_huge_count_is_refused_at_the_first_reference() {
    isolated(
        "get_string_with_a_huge_count_is_refused_at_the_first_reference",
        || {
            let i = running(&[]);
            let vr = Guarded::new(&[md().vr("a_cab")]);
            let out = Guarded::new(&[std::ptr::null::<c_char>()]);
            let s = unsafe { (lib().f.get_string)(i.c, vr.ptr(), HUGE, out.mut_ptr()) };
            assert_eq!(s, ERROR);
            assert_logged(&i, &["not of type String"]);
        },
    );
}

/// A setter with a huge count: refused at the first bad reference before any value is read
/// (the values array has one entry, ending at a guard page), and nothing changed.
fn huge_count_set<T: Copy>(
    function: unsafe extern "C" fn(fmi::Component, *const u32, usize, *const T) -> c_int,
    valid: u32,
    value: T,
) {
    for initialising in [true, false] {
        let i = Instance::new(lib(), md(), "limits");
        if initialising {
            assert_eq!(i.enter_initialization(), OK);
        } else {
            i.initialize(0.0, None, &[]);
        }
        let vr = Guarded::new(&[NO_VARIABLE]);
        let values = Guarded::new(&[value]);
        assert_eq!(
            unsafe { function(i.c, vr.ptr(), HUGE, values.ptr()) },
            ERROR
        );
        assert_logged(&i, &["no variable has value reference 0"]);
        // a good reference, then a bad one, with a single value: reading values[1] would fault
        let i = Instance::new(lib(), md(), "limits");
        assert_eq!(i.enter_initialization(), OK);
        let vr = Guarded::new(&[valid, NO_VARIABLE]);
        assert_eq!(unsafe { function(i.c, vr.ptr(), 2, values.ptr()) }, ERROR);
        assert_logged(&i, &["no variable has value reference 0"]);
    }
}

#[test]
fn set_real_with_a_huge_count_reads_no_value_before_every_reference_is_checked() {
    isolated(
        "set_real_with_a_huge_count_reads_no_value_before_every_reference_is_checked",
        || huge_count_set(lib().f.set_real, md().vr("F_engine"), 1.0),
    );
}

#[test]
fn set_integer_with_a_huge_count_reads_no_value_before_every_reference_is_checked() {
    isolated(
        "set_integer_with_a_huge_count_reads_no_value_before_every_reference_is_checked",
        || {
            huge_count_set(lib().f.set_integer, md().vr("road_seed"), 3);
            // the parameter kept its value
            let i = Instance::new(lib(), md(), "limits");
            assert_eq!(i.enter_initialization(), OK);
            let vr = Guarded::new(&[md().vr("road_seed"), NO_VARIABLE]);
            let values = Guarded::new(&[3, 4]);
            let s = unsafe { (lib().f.set_integer)(i.c, vr.ptr(), 2, values.ptr()) };
            assert_eq!(s, ERROR);
            assert_eq!(i.get_integer("road_seed"), Ok(1));
        },
    );
}

#[test]
fn set_boolean_with_a_huge_count_reads_no_value_before_every_reference_is_checked() {
    isolated(
        "set_boolean_with_a_huge_count_reads_no_value_before_every_reference_is_checked",
        || huge_count_set(lib().f.set_boolean, md().vr("motor_excitation"), 1),
    );
}

#[test]
fn set_string_with_a_huge_count_is_refused_at_the_first_reference() {
    isolated(
        "set_string_with_a_huge_count_is_refused_at_the_first_reference",
        || {
            let i = running(&[]);
            let text = CString::new("x").unwrap();
            let vr = Guarded::new(&[md().vr("F_engine")]);
            let values = Guarded::new(&[text.as_ptr()]);
            let s = unsafe { (lib().f.set_string)(i.c, vr.ptr(), HUGE, values.ptr()) };
            assert_eq!(s, ERROR);
            assert_logged(&i, &["not of type String"]);
        },
    );
}

#[test]
fn input_derivatives_and_log_categories_with_a_huge_count_are_refused_at_the_first_bad_entry() {
    isolated(
        "input_derivatives_and_log_categories_with_a_huge_count_are_refused_at_the_first_bad_entry",
        || {
            let i = running(&[]);
            let vr = Guarded::new(&[md().vr("F_engine"), NO_VARIABLE]);
            let order = Guarded::new(&[1]);
            let value = Guarded::new(&[1.0]);
            let s = unsafe {
                (lib().f.set_real_input_derivatives)(i.c, vr.ptr(), HUGE, order.ptr(), value.ptr())
            };
            assert_eq!(s, ERROR);
            assert_logged(&i, &["no variable has value reference 0"]);
            let i = running(&[]);
            let unknown = CString::new("logNothingSuch").unwrap();
            let names = Guarded::new(&[unknown.as_ptr()]);
            let s = unsafe { (lib().f.set_debug_logging)(i.c, 1, HUGE, names.ptr()) };
            assert_eq!(s, ERROR);
            assert_logged(&i, &["unknown log category `logNothingSuch`"]);
        },
    );
}

#[test]
fn repeated_references_beyond_the_variable_count_are_legal() {
    isolated(
        "repeated_references_beyond_the_variable_count_are_legal",
        || {
            let i = running(&[]);
            let n = 3 * md().variables.len();
            let f = md().vr("F_engine");
            // set the same input n times: the last value wins
            let vrs = vec![f; n];
            let values: Vec<f64> = (0..n).map(|k| k as f64).collect();
            assert_eq!(i.set_reals(&vrs, &values), OK);
            assert_eq!(i.get("F_engine"), (n - 1) as f64);
            let cab = vec![md().vr("a_cab"); n];
            let got = i.get_reals(&cab).expect("repeated outputs");
            assert!(got.iter().all(|v| *v == got[0]));
        },
    );
}

// ---- non-finite results ----------------------------------------------------------------

#[test]
fn an_input_that_overflows_the_outputs_is_an_error_naming_the_output() {
    isolated(
        "an_input_that_overflows_the_outputs_is_an_error_naming_the_output",
        || {
            // 1e308 m of road under wheel 1 is finite; the tyre load K7 * 1e308 is not.
            let i = running(&[]);
            assert_eq!(i.set_reals(&[i.vr("z_road_1")], &[1e308]), OK);
            assert_eq!(i.get_reals(&[i.vr("F_tyre_1")]), Err(ERROR));
            assert_logged(&i, &["is not finite"]);
            // the same input followed by a step: the step fails naming an output
            let i = running(&[]);
            assert_eq!(i.set_reals(&[i.vr("z_road_1")], &[1e308]), OK);
            assert_eq!(i.step(0.0, 0.01), ERROR);
            assert_logged(&i, &["fmi2DoStep", "output `", "is not finite"]);
            // the instance stayed where the step started (readable in the error state for
            // diagnosis: the finite outputs are)
            assert_eq!(
                i.get_reals(&[i.vr("z_a"), i.vr("z_a_dot")]),
                Ok(vec![0.0, 0.0])
            );
            assert_eq!(i.get_reals(&[i.vr("F_tyre_1")]), Err(ERROR));
        },
    );
}

#[test]
fn a_ramp_that_overflows_over_the_step_is_refused_naming_the_input() {
    isolated(
        "a_ramp_that_overflows_over_the_step_is_refused_naming_the_input",
        || {
            // the case: a slope of 1e308 over h = 1000 s
            let i = running(&[]);
            assert_eq!(i.set_derivatives(&[i.vr("F_motor_2")], &[1], &[1e308]), OK);
            assert_eq!(i.step(0.0, 1000.0), ERROR);
            assert_logged(&i, &["input `F_motor_2`", "end of a step"]);
            // a finite ramp is fine
            let i = running(&[]);
            assert_eq!(i.set_derivatives(&[i.vr("F_motor_2")], &[1], &[1e3]), OK);
            i.step_ok(0.0, 1.0);
            assert_eq!(i.get("F_motor_2"), 1e3);
        },
    );
}

// ---- parameter ranges --------------------------------------------------------------------

#[test]
fn parameters_outside_their_physical_range_are_refused_at_the_set() {
    isolated(
        "parameters_outside_their_physical_range_are_refused_at_the_set",
        || {
            for (name, value, shown) in [
                ("speed", 1e6, "`speed` = 1000000"),
                ("speed", 60.5, "`speed` = 60.5"),
                ("M0", 5e-324, "`M0` = 0.000"),
                ("M0", 0.5, "`M0` = 0.5"),
                ("M3", 2e5, "`M3` = 200000"),
                ("K7", 1e12, "`K7` = 1000000000000"),
                ("block_edge", 1e-6, "`block_edge` = 0.000001"),
                ("engine_cylinders", 1000.0, "`engine_cylinders` = 1000"),
            ] {
                let i = Instance::new(lib(), md(), "range");
                assert_eq!(i.enter_initialization(), OK);
                assert_eq!(i.set_parameter(name, value), ERROR, "{name} = {value}");
                assert_logged(&i, &[shown, "must be in ["]);
            }
            // the ends of the ranges are accepted
            let i = Instance::new(lib(), md(), "range");
            i.initialize(
                0.0,
                None,
                &[("speed", 60.0), ("M0", 1.0), ("road_grade", 4.0)],
            );
            // and declared in the modelDescription
            let xml = &fmi::unpacked().model_description;
            let speed = xml
                .split("<ScalarVariable")
                .find(|v| v.contains("name=\"speed\""))
                .unwrap();
            assert!(speed.contains("min=\"0\" max=\"60\""), "{speed}");
        },
    );
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Offset of parameter `index` in a serialized state: header (28 bytes), mode, flags, start
/// and stop time, parameter count (fmu/README.md, "the serialized format").
fn parameter_offset(index: usize) -> usize {
    28 + 1 + 1 + 8 + 8 + 4 + 8 * index
}

#[test]
fn a_serialized_state_with_a_nan_or_out_of_range_parameter_is_refused() {
    isolated(
        "a_serialized_state_with_a_nan_or_out_of_range_parameter_is_refused",
        || {
            for running_state in [false, true] {
                let i = Instance::new(lib(), md(), "state");
                if running_state {
                    i.initialize(0.0, None, &[]);
                    i.step_ok(0.0, 0.01);
                }
                let state = i.get_state();
                let bytes = i.serialize(state);
                for (name, bad) in [("M0", f64::NAN), ("M0", 5e-324), ("speed", 1e6)] {
                    let at = parameter_offset(parameter_index(name).unwrap());
                    let mut altered = bytes.clone();
                    altered[at..at + 8].copy_from_slice(&bad.to_le_bytes());
                    let body = altered.len() - 8;
                    let checksum = fnv1a64(&altered[..body]);
                    altered[body..].copy_from_slice(&checksum.to_le_bytes());
                    let j = Instance::new(lib(), md(), "refuse");
                    assert_eq!(j.deserialize(&altered), Err(ERROR), "{name} = {bad}");
                    assert_logged(&j, &["invalid parameter", &format!("`{name}`")]);
                }
                // the unaltered state is accepted
                let j = Instance::new(lib(), md(), "accept");
                let mut back = j.deserialize(&bytes).expect("the state as serialized");
                assert_eq!(j.free_state(&mut back), OK);
                let mut state = state;
                assert_eq!(i.free_state(&mut state), OK);
            }
        },
    );
}

#[test]
fn a_deserialized_size_that_disagrees_with_the_header_is_refused_before_reading_on() {
    isolated(
        "a_deserialized_size_that_disagrees_with_the_header_is_refused_before_reading_on",
        || {
            let i = running(&[]);
            let state = i.get_state();
            let bytes = i.serialize(state);
            let guarded = Guarded::new(&bytes);
            let j = Instance::new(lib(), md(), "refuse");
            let mut out: fmi::FmuState = std::ptr::null_mut();
            let s = unsafe {
                (lib().f.deserialize_fmu_state)(j.c, guarded.ptr() as *const c_char, HUGE, &mut out)
            };
            assert_eq!(s, ERROR);
            assert_logged(&j, &["its header says"]);
        },
    );
}

// ---- bounded steps -----------------------------------------------------------------------

#[test]
fn a_step_of_too_many_sub_steps_is_refused_at_once() {
    isolated("a_step_of_too_many_sub_steps_is_refused_at_once", || {
        // 60 m/s on a grade-D road: one sub-step per 1/32 m, so a 1000 s step would be
        // 1.92 million sub-steps; with a 1 mm block edge, one per 1/8 mm.
        for (parameters, h) in [
            (vec![("speed", 60.0), ("road_grade", 4.0)], 1000.0),
            (
                vec![
                    ("speed", 60.0),
                    ("block_1_height", 0.05),
                    ("block_edge", 1e-3),
                ],
                10.0,
            ),
        ] {
            let i = running(&parameters);
            let started = Instant::now();
            assert_eq!(i.step(0.0, h), ERROR);
            // refused before any work: far below the second a step may take
            assert!(started.elapsed() < Duration::from_millis(200));
            assert_logged(&i, &["sub-steps", "more than the limit of 1000000"]);
        }
        // below the limit it steps (0.5 s at 60 m/s: 960 sub-steps)
        let i = running(&[("speed", 60.0), ("road_grade", 4.0)]);
        i.step_ok(0.0, 0.5);
    });
}
