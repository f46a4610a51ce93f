//! Inquiry, creation and destruction, initialisation, termination and reset.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::*;

// ---- inquiry ---------------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n_categories: usize,
    categories: *const Fmi2String,
) -> Status {
    call(
        c,
        "fmi2SetDebugLogging",
        allowed::ANY,
        |_| format!("loggingOn={logging_on}, nCategories={n_categories}"),
        |inst| {
            let pointers = CArray::new(categories, n_categories, "categories")?;
            // Each name checked as it is read; repeated names kept once (so the list stays
            // as short as the set of categories, whatever the count).
            let mut names: Vec<String> = Vec::new();
            for k in 0..n_categories {
                let name = text(pointers.get(k)).ok_or("a category is NULL")?;
                crate::logging::check_category(&name)?;
                if !names.contains(&name) {
                    names.push(name);
                }
            }
            inst.logger.set_debug_logging(logging_on != 0, &names)?;
            Ok(Status::Ok)
        },
    )
}

// ---- creation and destruction ----------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: c_int,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    catch_unwind(AssertUnwindSafe(|| {
        instantiate(
            instance_name,
            fmu_type,
            fmu_guid,
            fmu_resource_location,
            functions,
            logging_on != 0,
        )
    }))
    .unwrap_or(ptr::null_mut())
}

unsafe fn instantiate(
    instance_name: Fmi2String,
    fmu_type: c_int,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const CallbackFunctions,
    logging_on: bool,
) -> Fmi2Component {
    if functions.is_null() {
        return ptr::null_mut();
    }
    let functions = &*functions;
    let name = text(instance_name);
    let logger = Logger::new(
        functions.logger,
        functions.component_environment,
        name.as_deref().unwrap_or(""),
        logging_on,
    );
    let refuse = |message: String| {
        logger.log(
            Status::Error,
            Category::Error,
            &format!("fmi2Instantiate: {message}"),
        );
        ptr::null_mut()
    };
    let name = match name {
        Some(n) if !n.is_empty() => n,
        Some(_) => return refuse("instanceName is empty".into()),
        None => return refuse("instanceName is NULL".into()),
    };
    if fmu_type != FMI2_CO_SIMULATION {
        return refuse(format!(
            "fmuType {fmu_type} is not supported: this FMU is for co-simulation only (fmi2CoSimulation = 1)"
        ));
    }
    let table = VariableTable::new();
    let guid = table.guid();
    match text(fmu_guid) {
        Some(g) if g == guid => {}
        Some(g) => {
            return refuse(format!(
                "fmuGUID `{g}` does not match this binary's `{guid}` (modelDescription.xml of another build?)"
            ))
        }
        None => return refuse("fmuGUID is NULL".into()),
    }
    let location = match text(fmu_resource_location) {
        None => Location::None,
        Some(l) => match parse_resource_location(&l) {
            Ok(location) => location,
            Err(e) => return refuse(e),
        },
    };
    let resource_directory = match location {
        Location::None => None,
        Location::Directory(d) => Some(d),
        Location::BarePath(d) => {
            logger.log(
                Status::Warning,
                Category::Warning,
                &format!(
                    "fmi2Instantiate: fmuResourceLocation `{}` is a path, not a file URI; accepted",
                    d.display()
                ),
            );
            Some(d)
        }
    };
    let instance = Instance::new(logger, table, resource_directory);
    instance.event(&format!(
        "instantiated `{name}` (resources: {})",
        instance
            .resource_directory
            .as_ref()
            .map(|d| d.display().to_string())
            .unwrap_or_else(|| "none".into())
    ));
    Box::into_raw(Box::new(Handle {
        magic: INSTANCE_MAGIC,
        instance,
    })) as Fmi2Component
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    let Some(h) = handle(c) else {
        return;
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        h.instance
            .log(Status::Ok, Category::Calls, "fmi2FreeInstance()");
        h.magic = FREED;
        drop(Box::from_raw(h as *mut Handle));
    }));
}

// ---- initialisation, termination, reset ------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Status {
    call(
        c,
        "fmi2SetupExperiment",
        allowed::INSTANTIATED,
        |_| {
            format!(
                "toleranceDefined={tolerance_defined}, tolerance={tolerance}, startTime={start_time}, \
                 stopTimeDefined={stop_time_defined}, stopTime={stop_time}"
            )
        },
        |inst| {
            // The integration is exact: a tolerance has nothing to control.
            inst.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Status {
    call(
        c,
        "fmi2EnterInitializationMode",
        allowed::INSTANTIATED,
        |_| String::new(),
        |inst| {
            inst.enter_initialization_mode();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Status {
    call(
        c,
        "fmi2ExitInitializationMode",
        allowed::INITIALIZATION,
        |_| String::new(),
        |inst| {
            inst.exit_initialization_mode()?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Status {
    call(
        c,
        "fmi2Terminate",
        allowed::STEP_COMPLETE,
        |_| String::new(),
        |inst| {
            inst.terminate();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Status {
    call(
        c,
        "fmi2Reset",
        allowed::ANY,
        |_| String::new(),
        |inst| {
            inst.reset();
            Ok(Status::Ok)
        },
    )
}
