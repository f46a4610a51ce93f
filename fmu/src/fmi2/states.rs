//! FMU states: get, set, free, and their serialization.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::*;

// ---- FMU states ------------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Status {
    call(
        c,
        "fmi2GetFMUstate",
        allowed::GET_STATE,
        |_| String::new(),
        |inst| {
            store_state(state, inst.data.clone())?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Status {
    call(
        c,
        "fmi2SetFMUstate",
        allowed::ANY,
        |_| String::new(),
        |inst| {
            let data = snapshot(state)?.data.clone();
            inst.restore(data);
            inst.event(&format!(
                "FMU state restored: state {:?} at time {} s",
                inst.data.mode,
                inst.data.time()
            ));
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Status {
    call(
        c,
        "fmi2FreeFMUstate",
        allowed::ANY,
        |_| String::new(),
        |_| {
            if state.is_null() {
                return Err("FMUstate pointer is NULL".into());
            }
            if (*state).is_null() {
                return Ok(Status::Ok);
            }
            let s = snapshot(*state)?;
            s.magic = FREED;
            drop(Box::from_raw(s as *mut Snapshot));
            *state = ptr::null_mut();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Status {
    call(
        c,
        "fmi2SerializedFMUstateSize",
        allowed::ANY,
        |_| String::new(),
        |inst| {
            let s = snapshot(state)?;
            if size.is_null() {
                return Err("size is NULL".into());
            }
            *size = serialization::encode(&s.data, &inst.guid).len();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    serialized_state: *mut Fmi2Byte,
    size: usize,
) -> Status {
    call(
        c,
        "fmi2SerializeFMUstate",
        allowed::ANY,
        |_| format!("size={size}"),
        |inst| {
            let s = snapshot(state)?;
            let bytes = serialization::encode(&s.data, &inst.guid);
            if size != bytes.len() {
                return Err(format!(
                    "size = {size}, but the state serializes to {} bytes \
                     (fmi2SerializedFMUstateSize)",
                    bytes.len()
                ));
            }
            let out = array_mut(serialized_state as *mut u8, size, "serializedState")?;
            out.copy_from_slice(&bytes);
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    serialized_state: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Status {
    call(
        c,
        "fmi2DeSerializeFMUstate",
        allowed::ANY,
        |_| format!("size={size}"),
        |inst| {
            // The header first: a size that disagrees with the length it declares is refused
            // before the whole buffer is read.
            if size >= serialization::HEADER_BYTES && !serialized_state.is_null() {
                let header = std::slice::from_raw_parts(
                    serialized_state as *const u8,
                    serialization::HEADER_BYTES,
                );
                if let Some(declared) = serialization::declared_length(header) {
                    if declared != size as u64 {
                        return Err(format!(
                            "serialized state is {size} bytes, its header says {declared} \
                             (truncated or padded)"
                        ));
                    }
                }
            }
            let bytes = array(serialized_state as *const u8, size, "serializedState")?;
            let decoded = serialization::decode(bytes, &inst.guid)?;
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
