//! Co-simulation: fmi3DoStep with intermediate update and early return, fmi3EnterStepMode and
//! the output derivatives.
//!
//! Without an intermediate-update callback a step is the FMI 2.0 step (`Instance::do_step`).
//! With one, the step is taken sub-step by sub-step on the grid the FMI 2.0 step uses
//! internally (`Model::substeps`: `n` equal sub-steps of `h / n`; one without the built-in
//! road), and the callback is called at the end of each with `intermediateStepFinished`. Each
//! sub-step is exact (the integration is exact for any step length), so the sub-stepped result
//! equals the single step to rounding. When the callback asks for early return (and the
//! importer allowed it at instantiation), the step ends at the requested time: at once when
//! that time is not after the sub-step just finished, else after one more exact step of the
//! remaining length (never past the requested time). `lastSuccessfulTime` reports where the
//! instance is, and the next step starts there.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::*;
use crate::instance::{time_tolerance, MAX_SUBSTEPS_PER_STEP};

/// Where a step ended.
struct Ended {
    time: f64,
    early: bool,
}

/// What the importer's callback answered at a sub-step's end: `Some(t)` when it asked to
/// return early at `t`.
type Update<'a> = &'a mut dyn FnMut(f64, bool) -> Option<f64>;

/// Pins the simulated time to `t` (importer's time), keeping the state: the sum of sub-steps
/// differs from `point + k h / n` in the last bits.
fn pin_time(inst: &mut Instance, t: f64) {
    let start = inst.data.start_time;
    if let Some(run) = inst.data.run.as_mut() {
        let state = *run.simulator.state();
        run.simulator.restore(state, t - start);
    }
}

/// The step from `point` over `h`, sub-step by sub-step with `update` called after each.
fn step_with_updates(
    inst: &mut Instance,
    point: f64,
    h: f64,
    early_return_allowed: bool,
    update: Update,
) -> Result<Ended, String> {
    let now = inst.data.time();
    let end = point + h;
    let substeps = inst
        .data
        .run
        .as_ref()
        .map(|r| r.simulator.model().substeps(h));
    let acceptable = point.is_finite()
        && (point - now).abs() <= time_tolerance(now)
        && h > 0.0
        && h.is_finite()
        && inst
            .data
            .stop_time
            .is_none_or(|stop| end <= stop + time_tolerance(stop))
        && substeps.is_some_and(|n| n <= MAX_SUBSTEPS_PER_STEP);
    let Some(n) = substeps.filter(|_| acceptable) else {
        // The whole step's refusal, with the core's message (it refuses before stepping).
        inst.do_step(point, h)?;
        return Ok(Ended {
            time: inst.data.time(),
            early: false,
        });
    };
    let dt = h / n as f64;
    let saved = inst.data.clone();
    let mut t = point;
    let mut target: Option<f64> = None;
    for k in 0..n {
        let mut next = if k + 1 == n {
            end
        } else {
            point + (k + 1) as f64 * dt
        };
        let mut length = dt;
        let partial = target.is_some_and(|tau| tau < next - time_tolerance(next));
        if partial {
            next = target.expect("checked");
            length = next - t;
        }
        if let Err(e) = inst.do_step(t, length) {
            inst.restore(saved);
            return Err(e);
        }
        pin_time(inst, next);
        t = next;
        let last = k + 1 == n;
        let reached = partial || target.is_some_and(|tau| tau <= t + time_tolerance(t));
        let can_return_early = early_return_allowed && !last && !reached;
        let requested = update(t, can_return_early);
        if reached {
            return Ok(Ended {
                time: inst.data.time(),
                early: true,
            });
        }
        if last {
            break;
        }
        if let (true, Some(tau)) = (can_return_early, requested) {
            if !tau.is_finite() || tau <= t + time_tolerance(t) {
                // now (an undefined time: as soon as possible, which is now)
                return Ok(Ended {
                    time: inst.data.time(),
                    early: true,
                });
            }
            if tau < end - time_tolerance(end) {
                target = Some(tau);
            }
            // else: at or after the end of the step, which is where it ends anyway
        }
    }
    Ok(Ended {
        time: inst.data.time(),
        early: false,
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    c: Fmi3Instance,
    current_communication_point: Fmi3Float64,
    communication_step_size: Fmi3Float64,
    no_set_fmu_state_prior_to_current_point: Fmi3Boolean,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut Fmi3Float64,
) -> Status {
    call(
        c,
        "fmi3DoStep",
        allowed::STEP_COMPLETE,
        |_| {
            format!(
                "currentCommunicationPoint={current_communication_point}, \
                 communicationStepSize={communication_step_size}, \
                 noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior_to_current_point}"
            )
        },
        |inst, session, guard| {
            let event_handling_needed = output(event_handling_needed, "eventHandlingNeeded")?;
            let terminate_simulation = output(terminate_simulation, "terminateSimulation")?;
            let early_return = output(early_return, "earlyReturn")?;
            let last_successful_time = output(last_successful_time, "lastSuccessfulTime")?;
            let (point, h) = (current_communication_point, communication_step_size);
            let ended = match session.intermediate_update {
                None => {
                    inst.do_step(point, h)?;
                    Ended {
                        time: inst.data.time(),
                        early: false,
                    }
                }
                Some(callback) => {
                    let environment = session.environment;
                    let mut update = |t: f64, can_return_early: bool| {
                        let mut requested = false;
                        let mut at = t;
                        // SAFETY: the importer's callback and environment, given to
                        // fmi3InstantiateCoSimulation; calls back into this instance are
                        // refused while it runs (the guard).
                        while_busy(guard, || unsafe {
                            callback(
                                environment,
                                t,
                                false,
                                false,
                                true,
                                can_return_early,
                                &mut requested,
                                &mut at,
                            )
                        });
                        requested.then_some(at)
                    };
                    step_with_updates(inst, point, h, session.early_return_allowed, &mut update)?
                }
            };
            *event_handling_needed = false;
            *terminate_simulation = false;
            *early_return = ended.early;
            *last_successful_time = ended.time;
            if ended.early {
                inst.event(&format!(
                    "early return at {} s (step from {point} s over {h} s)",
                    ended.time
                ));
            }
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(c: Fmi3Instance) -> Status {
    call(
        c,
        "fmi3EnterStepMode",
        allowed::ANY,
        |_| String::new(),
        |_, _, _| {
            Err(
                "illegal call sequence: this FMU has no Event Mode; fmi3ExitInitializationMode \
                 enters Step Mode (eventModeUsed = false)"
                    .into(),
            )
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    orders: *const i32,
    values: *mut Fmi3Float64,
    n_values: usize,
) -> Status {
    call(
        c,
        "fmi3GetOutputDerivatives",
        allowed::STEP_COMPLETE | Mode::Terminated as u8 | Mode::Error as u8,
        |inst| {
            let (refs, valid) = logged_references(inst, vr, nvr);
            format!("vr={refs}, orders={}", logged_values(orders, valid))
        },
        |inst, _, _| {
            if n_values != nvr {
                return Err(format!(
                    "nValues = {n_values}, but the {nvr} outputs are scalars: nValues must be {nvr}"
                ));
            }
            let vrs = CArray::new(vr, nvr, "valueReferences")?;
            let orders = CArray::new(orders, nvr, "orders")?;
            let out = CArrayMut::new(values, nvr, "values")?;
            inst.output_derivatives_with(
                nvr,
                |k| vrs.get(k),
                |k| orders.get(k),
                |k, v| out.set(k, v),
            )?;
            Ok(Status::Ok)
        },
    )
}
