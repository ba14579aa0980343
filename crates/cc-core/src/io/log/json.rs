//! A small JSON emitter for the log's messages. It writes into a buffer the caller reuses, leaves
//! number formatting to serde_json (shortest round-trip form), and refuses non-finite numbers:
//! serde_json would write NaN and ±∞ as `null`, and a log must never hide a NaN.
//!
//! Keys are the log's own field names (ASCII, no escaping needed); strings that come from a
//! model (frame and joint names) are encoded once, when the log is created, by [`encode_str`].

use nalgebra::{UnitQuaternion, Vector3};

/// A number that cannot be written, and the field it belongs to (`position[3]`,
/// `transforms[arm1/base_link].translation.x`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FieldError {
    /// Path of the field inside its message.
    pub field: String,
    /// The offending value (NaN or ±∞).
    pub value: f64,
}

impl FieldError {
    fn new(field: String, value: f64) -> Self {
        Self { field, value }
    }

    /// The same error inside `outer` (`outer.field`).
    pub fn within(mut self, outer: &str) -> Self {
        self.field = format!("{outer}.{}", self.field);
        self
    }
}

/// A JSON string literal (quotes and escapes included), e.g. a frame name.
pub(crate) fn encode_str(out: &mut Vec<u8>, s: &str) -> Result<(), String> {
    serde_json::to_writer(out, s).map_err(|e| format!("cannot encode '{s}' as JSON: {e}"))
}

/// Writes one JSON document into a reused buffer. Commas are inserted automatically: every
/// value (and every key) written after another one at the same level is preceded by one.
pub(crate) struct Json<'a> {
    out: &'a mut Vec<u8>,
    comma: bool,
}

impl<'a> Json<'a> {
    /// Clears `out` and starts a document in it.
    pub fn new(out: &'a mut Vec<u8>) -> Self {
        out.clear();
        Self { out, comma: false }
    }

    fn sep(&mut self) {
        if self.comma {
            self.out.push(b',');
        }
    }

    /// `{`
    pub fn begin_object(&mut self) {
        self.sep();
        self.out.push(b'{');
        self.comma = false;
    }

    /// `}`
    pub fn end_object(&mut self) {
        self.out.push(b'}');
        self.comma = true;
    }

    /// `[`
    pub fn begin_array(&mut self) {
        self.sep();
        self.out.push(b'[');
        self.comma = false;
    }

    /// `]`
    pub fn end_array(&mut self) {
        self.out.push(b']');
        self.comma = true;
    }

    /// `"name":` — `name` is one of the log's field names and needs no escaping.
    pub fn key(&mut self, name: &str) {
        debug_assert!(name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_'), "key {name:?}");
        self.sep();
        self.out.push(b'"');
        self.out.extend_from_slice(name.as_bytes());
        self.out.extend_from_slice(b"\":");
        self.comma = false;
    }

    /// Pre-encoded JSON: one value, or (inside an object) one or more `"key":value` members.
    pub fn raw(&mut self, fragment: &[u8]) {
        self.sep();
        self.out.extend_from_slice(fragment);
        self.comma = true;
    }

    /// A finite number; `Err(x)` (nothing written) when it is NaN or infinite.
    pub fn number(&mut self, x: f64) -> Result<(), f64> {
        if !x.is_finite() {
            return Err(x);
        }
        self.sep();
        // Writing a finite f64 into a Vec cannot fail.
        serde_json::to_writer(&mut *self.out, &x).map_err(|_| x)?;
        self.comma = true;
        Ok(())
    }

    /// A non-negative integer (digits formed here: `core::fmt` costs more than the digits, and
    /// every transform and entity carries two).
    pub fn integer(&mut self, mut n: u64) {
        self.sep();
        let mut digits = [0u8; 20];
        let mut start = digits.len();
        loop {
            start -= 1;
            digits[start] = b'0' + (n % 10) as u8;
            n /= 10;
            if n == 0 {
                break;
            }
        }
        self.out.extend_from_slice(&digits[start..]);
        self.comma = true;
    }

    /// `"name": x`.
    pub fn field_f64(&mut self, name: &str, x: f64) -> Result<(), FieldError> {
        if !x.is_finite() {
            return Err(FieldError::new(name.to_owned(), x));
        }
        self.key(name);
        self.number(x).map_err(|v| FieldError::new(name.to_owned(), v))
    }

    /// `"name": n`.
    pub fn field_u64(&mut self, name: &str, n: u64) {
        self.key(name);
        self.integer(n);
    }

    /// `"name": [x0, x1, …]`; the error names the first bad entry (`name[i]`).
    pub fn field_f64s(&mut self, name: &str, xs: &[f64]) -> Result<(), FieldError> {
        if let Some(i) = xs.iter().position(|x| !x.is_finite()) {
            return Err(FieldError::new(format!("{name}[{i}]"), xs[i]));
        }
        self.key(name);
        self.begin_array();
        for &x in xs {
            self.number(x).map_err(|v| FieldError::new(name.to_owned(), v))?;
        }
        self.end_array();
        Ok(())
    }

    /// [`Json::field_f64s`], also appending to `spans` where each number's text is in the
    /// buffer (start, end), so another message can copy it instead of formatting it again.
    pub fn field_f64s_spans(
        &mut self,
        name: &str,
        xs: &[f64],
        spans: &mut Vec<(usize, usize)>,
    ) -> Result<(), FieldError> {
        if let Some(i) = xs.iter().position(|x| !x.is_finite()) {
            return Err(FieldError::new(format!("{name}[{i}]"), xs[i]));
        }
        self.key(name);
        self.begin_array();
        for &x in xs {
            let before = self.out.len();
            self.number(x).map_err(|v| FieldError::new(name.to_owned(), v))?;
            // A number's text never starts with the separator the emitter put before it.
            let start = if self.out[before] == b',' { before + 1 } else { before };
            spans.push((start, self.out.len()));
        }
        self.end_array();
        Ok(())
    }

    /// `"name": {"sec": …, "nsec": …}` (a Foxglove `time` or `duration`) from nanoseconds.
    pub fn field_time(&mut self, name: &str, ns: u64) {
        self.key(name);
        self.begin_object();
        self.field_u64("sec", ns / 1_000_000_000);
        self.field_u64("nsec", ns % 1_000_000_000);
        self.end_object();
    }

    /// `"name": {"x": …, "y": …, "z": …}` (a Foxglove `Vector3`).
    pub fn field_xyz(&mut self, name: &str, v: &Vector3<f64>) -> Result<(), FieldError> {
        self.key(name);
        self.begin_object();
        let r =
            self.field_f64("x", v.x).and_then(|()| self.field_f64("y", v.y)).and_then(|()| self.field_f64("z", v.z));
        self.end_object();
        r.map_err(|e| e.within(name))
    }

    /// `"name": {"x": …, "y": …, "z": …, "w": …}` (a Foxglove `Quaternion`).
    pub fn field_quaternion(&mut self, name: &str, q: &UnitQuaternion<f64>) -> Result<(), FieldError> {
        self.field_xyzw(name, &[q.i, q.j, q.k, q.w])
    }

    /// `"name": {"x": …, "y": …, "z": …, "w": …}` from `[x, y, z, w]`.
    pub fn field_xyzw(&mut self, name: &str, xyzw: &[f64]) -> Result<(), FieldError> {
        self.key(name);
        self.begin_object();
        let r = self
            .field_f64("x", xyzw[0])
            .and_then(|()| self.field_f64("y", xyzw[1]))
            .and_then(|()| self.field_f64("z", xyzw[2]))
            .and_then(|()| self.field_f64("w", xyzw[3]));
        self.end_object();
        r.map_err(|e| e.within(name))
    }

    /// `"name": {"position": {…}, "orientation": {…}}` (a Foxglove `Pose`).
    pub fn field_pose(&mut self, name: &str, p: &Vector3<f64>, q: &UnitQuaternion<f64>) -> Result<(), FieldError> {
        self.key(name);
        self.begin_object();
        let r = self.field_xyz("position", p).and_then(|()| self.field_quaternion("orientation", q));
        self.end_object();
        r.map_err(|e| e.within(name))
    }

    /// `"name": {"r": …, "g": …, "b": …, "a": …}` (a Foxglove `Color`, channels in 0…1).
    pub fn field_color(&mut self, name: &str, rgba: [f64; 4]) -> Result<(), FieldError> {
        self.key(name);
        self.begin_object();
        let r = self
            .field_f64("r", rgba[0])
            .and_then(|()| self.field_f64("g", rgba[1]))
            .and_then(|()| self.field_f64("b", rgba[2]))
            .and_then(|()| self.field_f64("a", rgba[3]));
        self.end_object();
        r.map_err(|e| e.within(name))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn commas_nesting_and_numbers() {
        let mut buf = Vec::new();
        let mut j = Json::new(&mut buf);
        j.begin_object();
        j.field_time("timestamp", 3_000_000_007);
        j.field_f64s("a", &[1.0, -0.5, 1e-7]).unwrap();
        j.field_f64("b", 2.5).unwrap();
        j.key("c");
        j.begin_array();
        j.end_array();
        j.end_object();
        let text = String::from_utf8(buf).unwrap();
        assert_eq!(text, r#"{"timestamp":{"sec":3,"nsec":7},"a":[1.0,-0.5,1e-7],"b":2.5,"c":[]}"#);
    }

    #[test]
    fn integers_are_their_decimal_digits() {
        for n in [0, 7, 10, 99, 100, 999_999_999, 1_000_000_000, 4_000_000_000, u64::MAX] {
            let mut buf = Vec::new();
            Json::new(&mut buf).integer(n);
            assert_eq!(String::from_utf8(buf).unwrap(), n.to_string());
        }
    }

    #[test]
    fn numbers_round_trip_exactly() {
        let xs = [-1.8651139468628757, 0.1 + 0.2, 1e-300, 5e-324, f64::MAX, -0.0, 123456789.0, std::f64::consts::PI];
        let mut buf = Vec::new();
        let mut j = Json::new(&mut buf);
        j.begin_array();
        for x in xs {
            j.number(x).unwrap();
        }
        j.end_array();
        let text = String::from_utf8(buf).unwrap();
        let back: Vec<f64> = text[1..text.len() - 1].split(',').map(|t| t.parse().unwrap()).collect();
        assert_eq!(back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), xs.map(f64::to_bits));
    }

    #[test]
    fn non_finite_is_refused_with_its_field() {
        let mut buf = Vec::new();
        let mut j = Json::new(&mut buf);
        j.begin_object();
        let e = j.field_f64s("position", &[0.0, f64::NAN]).unwrap_err();
        assert_eq!(e.field, "position[1]");
        let e = j.field_xyz("translation", &Vector3::new(0.0, 0.0, f64::INFINITY)).unwrap_err();
        assert_eq!(e.within("transforms[x]").field, "transforms[x].translation.z");
    }
}
