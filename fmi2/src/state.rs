//! FMU state: everything that affects an instance's future, as bytes.
//!
//! A state is `header ‖ payload`. The header is the magic tag `DCFMUST\0`, the format
//! version, the GUID of the model that wrote it, the payload length and an FNV-1a
//! checksum of the payload, so a buffer from another FMU, another format version, or a
//! truncated or corrupted one is refused before anything is restored. The payload is
//! written by the layer (state machine, clock, every settable variable of the table)
//! and then by the model ([`crate::Model::save_state`]) for what the table does not hold.

/// Tag at the start of every serialized state.
pub const MAGIC: &[u8; 8] = b"DCFMUST\0";
/// Version of the byte layout; bump it when the layout changes.
pub const FORMAT_VERSION: u32 = 1;

/// Appends values to a state payload (little endian).
#[derive(Debug, Default)]
pub struct StateWriter {
    bytes: Vec<u8>,
}

impl StateWriter {
    pub fn f64(&mut self, v: f64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn i32(&mut self, v: i32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bool(&mut self, v: bool) {
        self.bytes.push(u8::from(v));
    }
    /// A length-prefixed slice of reals.
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
    fn bytes(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        self.bytes.extend_from_slice(v);
    }
}

/// Reads values back from a state payload; every read checks the remaining length.
#[derive(Debug)]
pub struct StateReader<'a> {
    bytes: &'a [u8],
}

impl<'a> StateReader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if self.bytes.len() < n {
            return Err(format!("the state ends early: {n} more bytes needed, {} left", self.bytes.len()));
        }
        let (head, rest) = self.bytes.split_at(n);
        self.bytes = rest;
        Ok(head)
    }
    pub fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    pub fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    pub fn i32(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.take(4)?.try_into().expect("4 bytes")))
    }
    pub fn bool(&mut self) -> Result<bool, String> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("a Boolean of the state is {b}, not 0 or 1")),
        }
    }
    /// A length-prefixed slice of reals of exactly `expected` elements.
    pub fn f64s(&mut self, expected: usize) -> Result<Vec<f64>, String> {
        let n = self.u64()? as usize;
        if n != expected {
            return Err(format!("the state holds {n} values where {expected} are expected"));
        }
        (0..n).map(|_| self.f64()).collect()
    }
    fn bytes(&mut self) -> Result<&'a [u8], String> {
        let n = self.u64()? as usize;
        self.take(n)
    }
    /// Whether everything was read.
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
}

fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

/// Wrap a payload with the header for the model with `guid`.
pub fn seal(guid: &str, payload: StateWriter) -> Vec<u8> {
    let mut w = StateWriter::default();
    w.bytes.extend_from_slice(MAGIC);
    w.bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    w.bytes(guid.as_bytes());
    w.u64(checksum(&payload.bytes));
    w.bytes(&payload.bytes);
    w.bytes
}

/// Check the header of `bytes` against the model with `guid`; the payload reader.
pub fn open<'a>(guid: &str, bytes: &'a [u8]) -> Result<StateReader<'a>, String> {
    let mut r = StateReader { bytes };
    if r.take(MAGIC.len()).ok() != Some(MAGIC.as_slice()) {
        return Err("not an FMU state of this layer (bad magic tag)".into());
    }
    let version = u32::from_le_bytes(r.take(4)?.try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(format!("state format version {version}, this FMU reads version {FORMAT_VERSION}"));
    }
    let written_by = String::from_utf8_lossy(r.bytes()?).into_owned();
    if written_by != guid {
        return Err(format!("the state was written by the FMU with GUID {written_by}, this one is {guid}"));
    }
    let sum = r.u64()?;
    let payload = r.bytes()?;
    if !r.is_empty() {
        return Err(format!("{} bytes follow the state", r.bytes.len()));
    }
    if checksum(payload) != sum {
        return Err("the state is corrupt (checksum mismatch)".into());
    }
    Ok(StateReader { bytes: payload })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<u8> {
        let mut w = StateWriter::default();
        w.f64(1.5);
        w.bool(true);
        w.f64s(&[1.0, 2.0]);
        seal("{guid}", w)
    }

    #[test]
    fn round_trips() {
        let bytes = sample();
        let mut r = open("{guid}", &bytes).unwrap();
        assert_eq!(r.f64(), Ok(1.5));
        assert_eq!(r.bool(), Ok(true));
        assert_eq!(r.f64s(2), Ok(vec![1.0, 2.0]));
        assert!(r.is_empty());
        assert!(r.f64().unwrap_err().contains("ends early"));
    }

    #[test]
    fn refuses_foreign_old_truncated_and_corrupt_buffers() {
        let bytes = sample();
        assert!(open("{other}", &bytes).unwrap_err().contains("GUID"));
        let mut old = bytes.clone();
        old[8] = 0;
        assert!(open("{guid}", &old).unwrap_err().contains("version"));
        assert!(open("{guid}", &bytes[..bytes.len() - 1]).is_err());
        let mut corrupt = bytes.clone();
        let last = corrupt.len() - 1;
        corrupt[last] ^= 1;
        assert!(open("{guid}", &corrupt).unwrap_err().contains("corrupt"));
        assert!(open("{guid}", b"garbage").unwrap_err().contains("magic"));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(open("{guid}", &longer).is_err());
    }
}
