//! The few protobuf wire-format pieces the Foxglove schemas need, written by hand.
//!
//! Why not prost: the messages are fixed and tiny, the image message must be assembled around a
//! pixel buffer without an extra copy into an owned struct, and our header rides along as an
//! unknown field that prost would drop.

/// Protobuf wire types.
const VARINT: u8 = 0;
const FIXED64: u8 = 1;
const LEN: u8 = 2;
const FIXED32: u8 = 5;

/// Appends a base-128 varint.
pub fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn key(out: &mut Vec<u8>, field: u32, wire: u8) {
    varint(out, (u64::from(field) << 3) | u64::from(wire));
}

/// A varint field (uint64, int64 of a non-negative value, enum).
pub fn uint(out: &mut Vec<u8>, field: u32, v: u64) {
    key(out, field, VARINT);
    varint(out, v);
}

/// A fixed32 field.
pub fn fixed32(out: &mut Vec<u8>, field: u32, v: u32) {
    key(out, field, FIXED32);
    out.extend_from_slice(&v.to_le_bytes());
}

/// A double field.
pub fn double(out: &mut Vec<u8>, field: u32, v: f64) {
    key(out, field, FIXED64);
    out.extend_from_slice(&v.to_le_bytes());
}

/// A bytes or string field.
pub fn bytes(out: &mut Vec<u8>, field: u32, data: &[u8]) {
    key(out, field, LEN);
    varint(out, data.len() as u64);
    out.extend_from_slice(data);
}

/// An embedded message field, built by `body`.
pub fn message(out: &mut Vec<u8>, field: u32, body: impl FnOnce(&mut Vec<u8>)) {
    let mut inner = Vec::new();
    body(&mut inner);
    bytes(out, field, &inner);
}

/// A `google.protobuf.Timestamp` field for a time in ns since the Unix epoch.
pub fn timestamp(out: &mut Vec<u8>, field: u32, ns: u64) {
    message(out, field, |m| {
        let sec = ns / 1_000_000_000;
        let nsec = ns % 1_000_000_000;
        if sec != 0 {
            uint(m, 1, sec);
        }
        if nsec != 0 {
            uint(m, 2, nsec);
        }
    });
}

/// One field's value as it appears on the wire.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    /// Wire type 0.
    Varint(u64),
    /// Wire type 1.
    Fixed64(u64),
    /// Wire type 2.
    Bytes(&'a [u8]),
    /// Wire type 5.
    Fixed32(u32),
}

/// Why bytes are not a protobuf message.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("malformed protobuf at byte {offset}: {what}")]
pub struct WireError {
    /// Where reading stopped.
    pub offset: usize,
    /// What was wrong there.
    pub what: &'static str,
}

/// Iterates the top-level fields of a message.
pub struct Fields<'a> {
    data: &'a [u8],
    pos: usize,
}

/// Reads the fields of `data` in order.
pub fn fields(data: &[u8]) -> Fields<'_> {
    Fields { data, pos: 0 }
}

impl<'a> Fields<'a> {
    fn fail(&mut self, what: &'static str) -> WireError {
        let offset = self.pos;
        self.pos = self.data.len();
        WireError { offset, what }
    }

    fn read_varint(&mut self) -> Result<u64, WireError> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let Some(&b) = self.data.get(self.pos) else {
                return Err(self.fail("varint runs past the end"));
            };
            self.pos += 1;
            v |= u64::from(b & 0x7f) << shift;
            if b < 0x80 {
                return Ok(v);
            }
        }
        Err(self.fail("varint longer than 10 bytes"))
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], WireError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len());
        match end {
            Some(end) => {
                let s = &self.data[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(self.fail("field runs past the end")),
        }
    }

    fn next_field(&mut self) -> Result<(u32, Value<'a>), WireError> {
        let k = self.read_varint()?;
        let field = u32::try_from(k >> 3).map_err(|_| self.fail("field number too large"))?;
        let value = match (k & 7) as u8 {
            VARINT => Value::Varint(self.read_varint()?),
            FIXED64 => {
                let b = self.take(8)?;
                Value::Fixed64(u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
            }
            LEN => {
                let n = self.read_varint()?;
                let n = usize::try_from(n).map_err(|_| self.fail("length too large"))?;
                Value::Bytes(self.take(n)?)
            }
            FIXED32 => {
                let b = self.take(4)?;
                Value::Fixed32(u32::from_le_bytes(b.try_into().unwrap_or([0; 4])))
            }
            _ => return Err(self.fail("unsupported wire type")),
        };
        Ok((field, value))
    }
}

impl<'a> Iterator for Fields<'a> {
    type Item = Result<(u32, Value<'a>), WireError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.pos >= self.data.len() {
            return None;
        }
        Some(self.next_field())
    }
}

/// The bytes of the last occurrence of length-delimited `field` (protobuf's rule for
/// non-repeated fields).
pub fn find_bytes(data: &[u8], field: u32) -> Result<Option<&[u8]>, WireError> {
    let mut found = None;
    for f in fields(data) {
        if let (n, Value::Bytes(b)) = f? {
            if n == field {
                found = Some(b);
            }
        }
    }
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_round_trip() {
        let mut m = Vec::new();
        uint(&mut m, 1, 300);
        fixed32(&mut m, 2, 848);
        double(&mut m, 3, 0.5);
        bytes(&mut m, 1000, b"header");
        let got: Vec<_> = fields(&m).collect::<Result<_, _>>().expect("valid");
        assert_eq!(
            got,
            vec![
                (1, Value::Varint(300)),
                (2, Value::Fixed32(848)),
                (3, Value::Fixed64(0.5f64.to_bits())),
                (1000, Value::Bytes(b"header")),
            ]
        );
        // Field 1000, wire type 2 is the two-byte key 0xC2 0x3E.
        assert_eq!(&m[m.len() - 9..m.len() - 7], &[0xC2, 0x3E]);
    }

    #[test]
    fn truncated_input_is_an_error_not_a_panic() {
        let mut m = Vec::new();
        bytes(&mut m, 6, &[7u8; 100]);
        for cut in 0..m.len() {
            let r: Result<Vec<_>, _> = fields(&m[..cut]).collect();
            assert!(cut == 0 || r.is_err(), "cut at {cut} parsed");
        }
    }
}
