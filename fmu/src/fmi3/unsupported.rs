//! What a co-simulation FMU without events, clocks or structural parameters does not provide:
//! exported because `fmi3Functions.h` declares them, each logs why and returns fmi3Error.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::*;

const NO_EVENT_MODE: &str = "this FMU has no Event Mode (hasEventMode = false)";
const NO_CLOCKS: &str = "this FMU has no clocks";
const CO_SIMULATION_ONLY: &str =
    "a Model Exchange function: this FMU provides co-simulation only (fmi3InstantiateCoSimulation)";
const NO_CONFIGURATION: &str =
    "this FMU has no structural parameters: there is no Configuration Mode";

macro_rules! refused {
    ($(fn $name:ident($($arg:ident: $t:ty),*) => $why:expr;)*) => {
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name(c: Fmi3Instance $(, $arg: $t)*) -> Status {
                $(let _ = $arg;)*
                unsupported(c, stringify!($name), $why)
            }
        )*
    };
}

refused! {
    fn fmi3EnterEventMode() => NO_EVENT_MODE;
    fn fmi3EvaluateDiscreteStates() => NO_EVENT_MODE;
    fn fmi3UpdateDiscreteStates(
        discrete_states_need_update: *mut bool,
        terminate_simulation: *mut bool,
        nominals_changed: *mut bool,
        values_changed: *mut bool,
        next_event_time_defined: *mut bool,
        next_event_time: *mut f64
    ) => NO_EVENT_MODE;
    fn fmi3EnterConfigurationMode() => NO_CONFIGURATION;
    fn fmi3ExitConfigurationMode() => NO_CONFIGURATION;
    fn fmi3GetIntervalDecimal(
        vr: *const u32, nvr: usize, intervals: *mut f64, qualifiers: *mut Fmi3Enum
    ) => NO_CLOCKS;
    fn fmi3GetIntervalFraction(
        vr: *const u32, nvr: usize, counters: *mut u64, resolutions: *mut u64,
        qualifiers: *mut Fmi3Enum
    ) => NO_CLOCKS;
    fn fmi3GetShiftDecimal(vr: *const u32, nvr: usize, shifts: *mut f64) => NO_CLOCKS;
    fn fmi3GetShiftFraction(
        vr: *const u32, nvr: usize, counters: *mut u64, resolutions: *mut u64
    ) => NO_CLOCKS;
    fn fmi3SetIntervalDecimal(vr: *const u32, nvr: usize, intervals: *const f64) => NO_CLOCKS;
    fn fmi3SetIntervalFraction(
        vr: *const u32, nvr: usize, counters: *const u64, resolutions: *const u64
    ) => NO_CLOCKS;
    fn fmi3SetShiftDecimal(vr: *const u32, nvr: usize, shifts: *const f64) => NO_CLOCKS;
    fn fmi3SetShiftFraction(
        vr: *const u32, nvr: usize, counters: *const u64, resolutions: *const u64
    ) => NO_CLOCKS;
    fn fmi3ActivateModelPartition(clock_reference: u32, activation_time: f64) =>
        "a Scheduled Execution function: this FMU provides co-simulation only";
    fn fmi3EnterContinuousTimeMode() => CO_SIMULATION_ONLY;
    fn fmi3CompletedIntegratorStep(
        no_set_fmu_state_prior_to_current_point: bool,
        enter_event_mode: *mut bool,
        terminate_simulation: *mut bool
    ) => CO_SIMULATION_ONLY;
    fn fmi3SetTime(time: f64) => CO_SIMULATION_ONLY;
    fn fmi3SetContinuousStates(states: *const f64, n: usize) => CO_SIMULATION_ONLY;
    fn fmi3GetContinuousStateDerivatives(derivatives: *mut f64, n: usize) => CO_SIMULATION_ONLY;
    fn fmi3GetEventIndicators(indicators: *mut f64, n: usize) => CO_SIMULATION_ONLY;
    fn fmi3GetContinuousStates(states: *mut f64, n: usize) => CO_SIMULATION_ONLY;
    fn fmi3GetNominalsOfContinuousStates(nominals: *mut f64, n: usize) => CO_SIMULATION_ONLY;
    fn fmi3GetNumberOfEventIndicators(n: *mut usize) => CO_SIMULATION_ONLY;
    fn fmi3GetNumberOfContinuousStates(n: *mut usize) => CO_SIMULATION_ONLY;
}
