//! FMU states: get, set, free, and their serialization (the FMI 2.0 format, checked against
//! this FMU's instantiationToken, so that a state of the FMI 2.0 FMU is refused here).
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::*;
use crate::instance::Run;
use crate::serialization;

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Status {
    call(
        c,
        "fmi3GetFMUState",
        allowed::GET_STATE,
        |_| String::new(),
        |inst, _, _| {
            store_state(state, inst.data.clone())?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: Fmi3Instance, state: Fmi3FmuState) -> Status {
    call(
        c,
        "fmi3SetFMUState",
        allowed::ANY,
        |_| String::new(),
        |inst, _, _| {
            let data = snapshot(state)?.data.clone();
            inst.restore(data);
            inst.event(&format!(
                "FMU state restored: {} at time {} s",
                mode_name(inst.data.mode),
                inst.data.time()
            ));
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Status {
    call(
        c,
        "fmi3FreeFMUState",
        allowed::ANY,
        |_| String::new(),
        |_, _, _| {
            if state.is_null() {
                return Err("FMUState pointer is NULL".into());
            }
            if (*state).is_null() {
                return Ok(Status::Ok);
            }
            free_snapshot(snapshot(*state)?);
            *state = ptr::null_mut();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    size: *mut usize,
) -> Status {
    call(
        c,
        "fmi3SerializedFMUStateSize",
        allowed::ANY,
        |_| String::new(),
        |inst, _, _| {
            let s = snapshot(state)?;
            let out = output(size, "size")?;
            *out = serialization::encode(&s.data, &inst.guid).len();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    serialized_state: *mut Fmi3Byte,
    size: usize,
) -> Status {
    call(
        c,
        "fmi3SerializeFMUState",
        allowed::ANY,
        |_| format!("size={size}"),
        |inst, _, _| {
            let s = snapshot(state)?;
            let bytes = serialization::encode(&s.data, &inst.guid);
            if size != bytes.len() {
                return Err(format!(
                    "size = {size}, but the state serializes to {} bytes \
                     (fmi3SerializedFMUStateSize)",
                    bytes.len()
                ));
            }
            let out = array_mut(serialized_state, size, "serializedState")?;
            out.copy_from_slice(&bytes);
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: Fmi3Instance,
    serialized_state: *const Fmi3Byte,
    size: usize,
    state: *mut Fmi3FmuState,
) -> Status {
    call(
        c,
        "fmi3DeserializeFMUState",
        allowed::ANY,
        |_| format!("size={size}"),
        |inst, _, _| {
            // The header first: a size that disagrees with the length it declares is refused
            // before the whole buffer is read.
            if size >= serialization::HEADER_BYTES && !serialized_state.is_null() {
                let header =
                    std::slice::from_raw_parts(serialized_state, serialization::HEADER_BYTES);
                if let Some(declared) = serialization::declared_length(header) {
                    if declared != size as u64 {
                        return Err(format!(
                            "serialized state is {size} bytes, its header says {declared} \
                             (truncated or padded)"
                        ));
                    }
                }
            }
            let bytes = array(serialized_state, size, "serializedState")?;
            let decoded = serialization::decode(bytes, &inst.guid)
                .map_err(|e| e.replace("GUID", "instantiationToken"))?;
            let mut data = decoded.data;
            if let Some(r) = decoded.run {
                let model = inst.model_for(&data.parameters)?;
                data.run = Some(Run::resumed(model, r.state, r.time, &data.inputs));
            }
            store_state(state, data)?;
            Ok(Status::Ok)
        },
    )
}
