//! Co-simulation: input and output derivatives, stepping, cancelling, status inquiries.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::*;

// ---- co-simulation ---------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    order: *const Fmi2Integer,
    value: *const Fmi2Real,
) -> Status {
    call(
        c,
        "fmi2SetRealInputDerivatives",
        allowed::SET,
        |inst| {
            let (refs, valid) = logged_references(inst, vr, nvr);
            format!(
                "vr={refs}, order={}, value={}",
                logged_values(order, valid),
                logged_values(value, valid)
            )
        },
        |inst| {
            let vrs = CArray::new(vr, nvr, "vr")?;
            let orders = CArray::new(order, nvr, "order")?;
            let values = CArray::new(value, nvr, "value")?;
            inst.set_input_derivatives_with(
                nvr,
                |k| vrs.get(k),
                |k| orders.get(k),
                |k| values.get(k),
            )?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    order: *const Fmi2Integer,
    value: *mut Fmi2Real,
) -> Status {
    call(
        c,
        "fmi2GetRealOutputDerivatives",
        allowed::STEP_COMPLETE | Mode::Terminated as u8 | Mode::Error as u8,
        |inst| {
            let (refs, valid) = logged_references(inst, vr, nvr);
            format!("vr={refs}, order={}", logged_values(order, valid))
        },
        |inst| {
            let vrs = CArray::new(vr, nvr, "vr")?;
            let orders = CArray::new(order, nvr, "order")?;
            let out = CArrayMut::new(value, nvr, "value")?;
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

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    no_set_fmu_state_prior_to_current_point: Fmi2Boolean,
) -> Status {
    call(
        c,
        "fmi2DoStep",
        allowed::STEP_COMPLETE,
        |_| {
            format!(
                "currentCommunicationPoint={current_communication_point}, \
                 communicationStepSize={communication_step_size}, \
                 noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior_to_current_point}"
            )
        },
        |inst| {
            inst.do_step(current_communication_point, communication_step_size)?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Status {
    call(
        c,
        "fmi2CancelStep",
        allowed::ANY,
        |_| String::new(),
        |_| Err("illegal call sequence: no step is in progress (fmi2DoStep is synchronous)".into()),
    )
}

/// A status inquiry this FMU has no answer to: fmi2Discard, state unchanged.
fn not_available(inst: &Instance, function: &str, kind: c_int) -> Result<Status, String> {
    inst.log(
        Status::Discard,
        Category::Discard,
        &format!(
            "{function}: status kind {} is not available here (fmi2DoStep is synchronous and \
             never returns fmi2Pending or fmi2Discard)",
            kind_name(kind)
        ),
    );
    Ok(Status::Discard)
}

fn kind_name(kind: c_int) -> String {
    match kind {
        DO_STEP_STATUS => "fmi2DoStepStatus".into(),
        PENDING_STATUS => "fmi2PendingStatus".into(),
        LAST_SUCCESSFUL_TIME => "fmi2LastSuccessfulTime".into(),
        TERMINATED => "fmi2Terminated".into(),
        other => format!("{other} (unknown)"),
    }
}

unsafe fn output<'a, T>(p: *mut T) -> Result<&'a mut T, String> {
    if p.is_null() {
        Err("value is NULL".into())
    } else {
        Ok(&mut *p)
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Status,
) -> Status {
    call(
        c,
        "fmi2GetStatus",
        allowed::STATUS,
        |_| format!("s={kind}"),
        |inst| {
            output(value)?;
            not_available(inst, "fmi2GetStatus", kind)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Real,
) -> Status {
    call(
        c,
        "fmi2GetRealStatus",
        allowed::STATUS,
        |_| format!("s={kind}"),
        |inst| {
            let out = output(value)?;
            if kind == LAST_SUCCESSFUL_TIME {
                *out = inst.data.time();
                Ok(Status::Ok)
            } else {
                not_available(inst, "fmi2GetRealStatus", kind)
            }
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Integer,
) -> Status {
    call(
        c,
        "fmi2GetIntegerStatus",
        allowed::STATUS,
        |_| format!("s={kind}"),
        |inst| {
            output(value)?;
            not_available(inst, "fmi2GetIntegerStatus", kind)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> Status {
    call(
        c,
        "fmi2GetBooleanStatus",
        allowed::STATUS,
        |_| format!("s={kind}"),
        |inst| {
            let out = output(value)?;
            if kind == TERMINATED {
                // The slave never asks to end the simulation.
                *out = 0;
                Ok(Status::Ok)
            } else {
                not_available(inst, "fmi2GetBooleanStatus", kind)
            }
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2String,
) -> Status {
    call(
        c,
        "fmi2GetStringStatus",
        allowed::STATUS,
        |_| format!("s={kind}"),
        |inst| {
            output(value)?;
            not_available(inst, "fmi2GetStringStatus", kind)
        },
    )
}
