//! The serialized FMU state (fmi2SerializeFMUstate / fmi2DeSerializeFMUstate).
//!
//! Little-endian throughout:
//!
//! | bytes | field |
//! |---|---|
//! | 8 | magic `AGV11DOF` |
//! | 4 | format version ([`FORMAT_VERSION`]) |
//! | 8 | FNV-1a 64 of the GUID (a state of another FMU or build is refused) |
//! | 8 | payload length n |
//! | n | payload |
//! | 8 | FNV-1a 64 of everything before it |
//!
//! Payload: mode (u8), flags (u8: bit 0 stop time defined, bit 1 running), start time (f64),
//! stop time (f64), parameter count (u32) and the parameters (f64 each, in `PARAMETER_TABLE`
//! order), the 21 inputs and the 21 input slopes (f64), then, when running, the simulated
//! time (f64) and the 22 states (f64). The model is rebuilt from the parameters on the way
//! back (the assembly is deterministic, so the numbers are the same bit for bit).

use crate::instance::{InstanceData, Mode};
use crate::variables::{fnv1a64, FNV_OFFSET};
use agrivib_model::state_space::{Input, State, INPUT_COUNT, STATE_COUNT};
use agrivib_model::{Parameters, PARAMETER_TABLE};

pub const MAGIC: &[u8; 8] = b"AGV11DOF";
/// Bumped whenever the layout changes; an older or newer buffer is refused.
pub const FORMAT_VERSION: u32 = 2;
const HEADER_LEN: usize = 8 + 4 + 8 + 8;
const CHECKSUM_LEN: usize = 8;

const FLAG_STOP_TIME: u8 = 1;
const FLAG_RUNNING: u8 = 2;

/// The state part of a running simulation: simulated time and state vector.
#[derive(Debug)]
pub struct RunState {
    pub time: f64,
    pub state: State,
}

/// A decoded buffer: the instance data without the model, which the caller rebuilds.
#[derive(Debug)]
pub struct Decoded {
    pub data: InstanceData,
    pub run: Option<RunState>,
}

pub fn guid_hash(guid: &str) -> u64 {
    fnv1a64(guid.as_bytes(), FNV_OFFSET)
}

/// Encodes an FMU state.
pub fn encode(data: &InstanceData, guid: &str) -> Vec<u8> {
    let mut payload = Vec::new();
    let mut flags = 0;
    if data.stop_time.is_some() {
        flags |= FLAG_STOP_TIME;
    }
    if data.run.is_some() {
        flags |= FLAG_RUNNING;
    }
    payload.push(data.mode as u8);
    payload.push(flags);
    put_f64(&mut payload, data.start_time);
    put_f64(&mut payload, data.stop_time.unwrap_or(0.0));
    payload.extend_from_slice(&(PARAMETER_TABLE.len() as u32).to_le_bytes());
    for i in 0..PARAMETER_TABLE.len() {
        put_f64(&mut payload, data.parameters.get_index(i));
    }
    for v in data.inputs.iter().chain(data.slopes.iter()) {
        put_f64(&mut payload, *v);
    }
    if let Some(run) = &data.run {
        put_f64(&mut payload, run.simulator.time());
        for v in run.simulator.state().iter() {
            put_f64(&mut payload, *v);
        }
    }
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len() + CHECKSUM_LEN);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&guid_hash(guid).to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let checksum = fnv1a64(&out, FNV_OFFSET);
    out.extend_from_slice(&checksum.to_le_bytes());
    out
}

/// The total length a buffer's header declares (`None` when `header` is shorter than a
/// header or does not start with the magic bytes): checked against the caller's size before
/// the whole buffer is read.
pub fn declared_length(header: &[u8]) -> Option<u64> {
    if header.len() < HEADER_LEN || &header[..8] != MAGIC {
        return None;
    }
    let length = u64::from_le_bytes(header[20..28].try_into().ok()?);
    length.checked_add((HEADER_LEN + CHECKSUM_LEN) as u64)
}

/// Bytes of the header ([`declared_length`] reads them).
pub const HEADER_BYTES: usize = HEADER_LEN;

/// Decodes and checks a buffer; the error says what is wrong with it.
pub fn decode(bytes: &[u8], guid: &str) -> Result<Decoded, String> {
    if bytes.len() < HEADER_LEN + CHECKSUM_LEN {
        return Err(format!(
            "serialized state of {} bytes is shorter than its header",
            bytes.len()
        ));
    }
    if &bytes[..8] != MAGIC {
        return Err("not a serialized state of this FMU (wrong magic bytes)".into());
    }
    let mut r = Reader {
        bytes,
        at: MAGIC.len(),
    };
    let version = r.u32()?;
    if version != FORMAT_VERSION {
        return Err(format!(
            "serialized state format version {version}, this FMU reads version {FORMAT_VERSION}"
        ));
    }
    if r.u64()? != guid_hash(guid) {
        return Err("serialized state of another FMU or build (GUID differs)".into());
    }
    let length = r.u64()?;
    let expected = (HEADER_LEN + CHECKSUM_LEN) as u64 + length;
    if bytes.len() as u64 != expected {
        return Err(format!(
            "serialized state is {} bytes, its header says {expected} (truncated or padded)",
            bytes.len()
        ));
    }
    let body = bytes.len() - CHECKSUM_LEN;
    let stored = u64::from_le_bytes(bytes[body..].try_into().expect("8 bytes"));
    if stored != fnv1a64(&bytes[..body], FNV_OFFSET) {
        return Err("serialized state is corrupt (checksum mismatch)".into());
    }

    let mode_code = r.u8()?;
    let mode = Mode::from_code(mode_code)
        .filter(|m| *m != Mode::Error)
        .ok_or_else(|| format!("serialized state has an invalid mode {mode_code}"))?;
    let flags = r.u8()?;
    let start_time = r.f64()?;
    let stop_time = r.f64()?;
    let count = r.u32()? as usize;
    if count != PARAMETER_TABLE.len() {
        return Err(format!(
            "serialized state has {count} parameters, this FMU has {}",
            PARAMETER_TABLE.len()
        ));
    }
    let mut parameters = Parameters::default();
    for i in 0..count {
        parameters.set_index(i, r.f64()?);
    }
    let mut inputs = Input::zeros();
    let mut slopes = Input::zeros();
    for i in 0..INPUT_COUNT {
        inputs[i] = r.f64()?;
    }
    for i in 0..INPUT_COUNT {
        slopes[i] = r.f64()?;
    }
    let running = flags & FLAG_RUNNING != 0;
    let run = if running {
        let time = r.f64()?;
        let mut state = State::zeros();
        for i in 0..STATE_COUNT {
            state[i] = r.f64()?;
        }
        Some(RunState { time, state })
    } else {
        None
    };
    if r.at != body {
        return Err("serialized state has trailing bytes in its payload".into());
    }
    let needs_run = matches!(mode, Mode::StepComplete | Mode::Terminated);
    if running != needs_run {
        return Err(format!(
            "serialized state is inconsistent: mode {mode:?} {} a simulation",
            if running { "with" } else { "without" }
        ));
    }
    let all_finite = [start_time, stop_time]
        .iter()
        .chain(inputs.iter())
        .chain(slopes.iter())
        .chain(
            run.iter()
                .flat_map(|r| std::iter::once(&r.time).chain(r.state.iter())),
        )
        .all(|v| v.is_finite());
    if !all_finite {
        return Err("serialized state holds a non-finite number".into());
    }
    // Each parameter's own rule and range, as a set would check it (the rules between
    // parameters are checked when the model is rebuilt, for a running state).
    parameters
        .validate_each()
        .map_err(|e| format!("serialized state holds an invalid parameter: {e}"))?;
    let data = InstanceData {
        mode,
        parameters,
        start_time,
        stop_time: (flags & FLAG_STOP_TIME != 0).then_some(stop_time),
        inputs,
        slopes,
        run: None,
    };
    Ok(Decoded { data, run })
}

fn put_f64(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(&v.to_le_bytes());
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let end = self.at + N;
        let body = self.bytes.len().saturating_sub(CHECKSUM_LEN);
        if end > body {
            return Err("serialized state is truncated".into());
        }
        let out = self.bytes[self.at..end].try_into().expect("N bytes");
        self.at = end;
        Ok(out)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take::<1>()?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_refusals() {
        let mut data = InstanceData::new();
        data.inputs[3] = 0.25;
        data.slopes[18] = -7.0;
        data.stop_time = Some(4.0);
        data.parameters.K1 = 123.0;
        let bytes = encode(&data, "g");
        let back = decode(&bytes, "g").unwrap();
        assert_eq!(back.data.inputs, data.inputs);
        assert_eq!(back.data.slopes, data.slopes);
        assert_eq!(back.data.stop_time, Some(4.0));
        assert_eq!(back.data.parameters.K1, 123.0);
        assert!(back.run.is_none());
        assert_eq!(declared_length(&bytes), Some(bytes.len() as u64));
        // a NaN or out-of-range parameter in an otherwise well-formed buffer
        for bad in [f64::NAN, 5e-324, -1.0] {
            let mut d = InstanceData::new();
            d.parameters.M0 = bad;
            let e = decode(&encode(&d, "g"), "g").unwrap_err();
            assert!(e.contains("`M0`"), "{e}");
        }
        assert!(decode(&bytes, "other").unwrap_err().contains("GUID"));
        for n in 0..bytes.len() {
            assert!(decode(&bytes[..n], "g").is_err(), "truncated to {n}");
        }
        for k in 0..bytes.len() {
            let mut altered = bytes.clone();
            altered[k] ^= 0x10;
            assert!(decode(&altered, "g").is_err(), "byte {k} altered");
        }
    }
}
