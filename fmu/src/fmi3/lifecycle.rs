//! Inquiry, creation and destruction, initialisation, termination and reset.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::*;
use crate::variables::VariableTable;
use std::path::PathBuf;

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: Fmi3Instance,
    logging_on: Fmi3Boolean,
    n_categories: usize,
    categories: *const Fmi3String,
) -> Status {
    call(
        c,
        "fmi3SetDebugLogging",
        allowed::ANY,
        |_| format!("loggingOn={logging_on}, nCategories={n_categories}"),
        |inst, _, _| {
            let pointers = CArray::new(categories, n_categories, "categories")?;
            let mut names: Vec<String> = Vec::new();
            for k in 0..n_categories {
                let name = text(pointers.get(k)).ok_or("a category is NULL")?;
                crate::logging::check_category(&name)?;
                if !names.contains(&name) {
                    names.push(name);
                }
            }
            inst.logger.set_debug_logging(logging_on, &names)?;
            Ok(Status::Ok)
        },
    )
}

/// Logs why an instantiation of another interface type is refused; returns NULL.
unsafe fn refuse_interface(
    function: &str,
    instance_name: Fmi3String,
    environment: *mut c_void,
    log_message: Option<LogMessageCallback>,
    interface: &str,
) -> Fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let name = text(instance_name).unwrap_or_default();
        creation_logger(log_message, environment, &name, false).log(
            Status::Error,
            Category::Error,
            &format!(
                "{function}: this FMU provides co-simulation only (no {interface} interface in \
                 its modelDescription.xml): use fmi3InstantiateCoSimulation"
            ),
        );
    }));
    ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instance_name: Fmi3String,
    _instantiation_token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    instance_environment: *mut c_void,
    log_message: Option<LogMessageCallback>,
) -> Fmi3Instance {
    refuse_interface(
        "fmi3InstantiateModelExchange",
        instance_name,
        instance_environment,
        log_message,
        "ModelExchange",
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    instance_name: Fmi3String,
    _instantiation_token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    instance_environment: *mut c_void,
    log_message: Option<LogMessageCallback>,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> Fmi3Instance {
    refuse_interface(
        "fmi3InstantiateScheduledExecution",
        instance_name,
        instance_environment,
        log_message,
        "ScheduledExecution",
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: Fmi3String,
    instantiation_token: Fmi3String,
    resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    early_return_allowed: Fmi3Boolean,
    _required_intermediate_variables: *const Fmi3ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Option<LogMessageCallback>,
    intermediate_update: Option<IntermediateUpdateCallback>,
) -> Fmi3Instance {
    catch_unwind(AssertUnwindSafe(|| {
        let name = text(instance_name);
        let logger = creation_logger(
            log_message,
            instance_environment,
            name.as_deref().unwrap_or(""),
            logging_on,
        );
        let refuse = |message: String| {
            logger.log(
                Status::Error,
                Category::Error,
                &format!("fmi3InstantiateCoSimulation: {message}"),
            );
            ptr::null_mut()
        };
        let name = match name {
            Some(n) if !n.is_empty() => n,
            Some(_) => return refuse("instanceName is empty".into()),
            None => return refuse("instanceName is NULL".into()),
        };
        if event_mode_used {
            return refuse(
                "eventModeUsed = true, but this FMU has no Event Mode (hasEventMode = false)"
                    .into(),
            );
        }
        if n_required_intermediate_variables != 0 {
            return refuse(format!(
                "nRequiredIntermediateVariables = {n_required_intermediate_variables}: no \
                 variable of this FMU is accessible during intermediate update"
            ));
        }
        let table = VariableTable::new();
        let token = crate::description3::instantiation_token(&table);
        match text(instantiation_token) {
            Some(t) if t == token => {}
            Some(t) => {
                return refuse(format!(
                    "instantiationToken `{t}` does not match this binary's `{token}` \
                     (modelDescription.xml of another build?)"
                ))
            }
            None => return refuse("instantiationToken is NULL".into()),
        }
        // FMI 3.0 passes a native path (to the resources folder, with a trailing separator).
        let resource_directory = text(resource_path)
            .filter(|p| !p.is_empty())
            .map(PathBuf::from);
        let guard_logger = creation_logger(log_message, instance_environment, &name, true);
        let mut instance = Instance::new(logger, table, resource_directory);
        instance.guid = token;
        instance.event(&format!(
            "instantiated `{name}` (resources: {}; early return {}; intermediate update {})",
            instance
                .resource_directory
                .as_ref()
                .map(|d| d.display().to_string())
                .unwrap_or_else(|| "none".into()),
            if early_return_allowed {
                "allowed"
            } else {
                "not allowed"
            },
            if intermediate_update.is_some() {
                "at every sub-step"
            } else {
                "off (no callback)"
            }
        ));
        new_handle(
            instance,
            Session {
                environment: instance_environment,
                intermediate_update,
                early_return_allowed,
            },
            guard_logger,
        )
    }))
    .unwrap_or(ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {
    free_handle(c)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: Fmi3Instance,
    tolerance_defined: Fmi3Boolean,
    tolerance: Fmi3Float64,
    start_time: Fmi3Float64,
    stop_time_defined: Fmi3Boolean,
    stop_time: Fmi3Float64,
) -> Status {
    call(
        c,
        "fmi3EnterInitializationMode",
        allowed::INSTANTIATED,
        |_| {
            format!(
                "toleranceDefined={tolerance_defined}, tolerance={tolerance}, \
                 startTime={start_time}, stopTimeDefined={stop_time_defined}, stopTime={stop_time}"
            )
        },
        |inst, _, _| {
            // The integration is exact: a tolerance has nothing to control.
            inst.setup_experiment(start_time, stop_time_defined.then_some(stop_time))?;
            inst.enter_initialization_mode();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Fmi3Instance) -> Status {
    call(
        c,
        "fmi3ExitInitializationMode",
        allowed::INITIALIZATION,
        |_| String::new(),
        |inst, _, _| {
            // eventModeUsed is false: straight into Step Mode.
            inst.exit_initialization_mode()?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(c: Fmi3Instance) -> Status {
    call(
        c,
        "fmi3Terminate",
        allowed::STEP_COMPLETE,
        |_| String::new(),
        |inst, _, _| {
            inst.terminate();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(c: Fmi3Instance) -> Status {
    call(
        c,
        "fmi3Reset",
        allowed::ANY,
        |_| String::new(),
        |inst, _, _| {
            inst.reset();
            Ok(Status::Ok)
        },
    )
}
