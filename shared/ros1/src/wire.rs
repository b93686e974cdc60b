//! ROS 1 serialisation: little-endian scalars, `u32` length before strings and arrays, time as
//! two `u32` (seconds, nanoseconds). A reader over untrusted bytes checks every length against
//! what is left before it allocates.

use crate::Ros1Error;

/// Reads fields off one message's bytes.
pub struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    /// Starts at the first byte.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], Ros1Error> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(Ros1Error::Truncated {
                what,
                at: self.at,
                len: self.bytes.len(),
            });
        };
        let out = &self.bytes[self.at..end];
        self.at = end;
        Ok(out)
    }

    fn array<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], Ros1Error> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N, what)?);
        Ok(out)
    }

    /// A `uint8`.
    pub fn u8(&mut self, what: &'static str) -> Result<u8, Ros1Error> {
        Ok(self.take(1, what)?[0])
    }

    /// A `uint32`.
    pub fn u32(&mut self, what: &'static str) -> Result<u32, Ros1Error> {
        self.array(what).map(u32::from_le_bytes)
    }

    /// A `float32`.
    pub fn f32(&mut self, what: &'static str) -> Result<f32, Ros1Error> {
        self.array(what).map(f32::from_le_bytes)
    }

    /// A `time` as nanoseconds since the Unix epoch.
    pub fn time_ns(&mut self, what: &'static str) -> Result<u64, Ros1Error> {
        let secs = self.u32(what)? as u64;
        let nsecs = self.u32(what)? as u64;
        Ok(secs * 1_000_000_000 + nsecs)
    }

    /// A `uint8[]`, borrowed.
    pub fn bytes(&mut self, what: &'static str) -> Result<&'a [u8], Ros1Error> {
        let n = self.u32(what)? as usize;
        self.take(n, what)
    }

    /// A `string`.
    pub fn string(&mut self, what: &'static str) -> Result<String, Ros1Error> {
        self.str(what).map(str::to_string)
    }

    /// A `string`, borrowed.
    pub fn str(&mut self, what: &'static str) -> Result<&'a str, Ros1Error> {
        let raw = self.bytes(what)?;
        std::str::from_utf8(raw).map_err(|_| Ros1Error::Utf8 { what })
    }

    /// Fails when bytes are left: a message of another type would otherwise decode as garbage.
    pub fn finish(self, kind: &'static str) -> Result<(), Ros1Error> {
        let extra = self.bytes.len() - self.at;
        if extra == 0 {
            Ok(())
        } else {
            Err(Ros1Error::Trailing { kind, extra })
        }
    }
}

/// Appends fields to one message's bytes.
#[derive(Default)]
pub struct Writer {
    /// The message so far.
    pub bytes: Vec<u8>,
}

impl Writer {
    /// A `uint8`.
    pub fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float32`.
    pub fn f32(&mut self, v: f32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A `time` from nanoseconds since the Unix epoch (seconds saturate in 2106).
    pub fn time_ns(&mut self, ns: u64) {
        self.u32(u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX));
        self.u32((ns % 1_000_000_000) as u32);
    }

    /// A `uint8[]` or `string`.
    pub fn bytes(&mut self, v: &[u8]) {
        self.u32(u32::try_from(v.len()).unwrap_or(u32::MAX));
        self.bytes.extend_from_slice(v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_length_past_the_end_is_an_error_not_an_allocation() {
        let mut w = Writer::default();
        w.u32(u32::MAX);
        let mut r = Reader::new(&w.bytes);
        let e = r.bytes("data").expect_err("truncated");
        assert!(
            e.to_string().contains("data: message ends at byte 4 of 4"),
            "{e}"
        );
    }

    #[test]
    fn scalars_strings_and_times_round_trip() {
        let mut w = Writer::default();
        w.u8(7);
        w.f32(-1.5);
        w.time_ns(1_649_772_191_250_000_001);
        w.bytes(b"base_link");
        let mut r = Reader::new(&w.bytes);
        assert_eq!(r.u8("a").ok(), Some(7));
        assert_eq!(r.f32("b").ok(), Some(-1.5));
        assert_eq!(r.time_ns("c").ok(), Some(1_649_772_191_250_000_001));
        assert_eq!(r.string("d").ok().as_deref(), Some("base_link"));
        assert!(r.finish("x").is_ok());
    }
}
