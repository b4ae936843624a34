//! Support: the JSON reader and writer every format of this crate goes through.
//!
//! The rig document, skeleton, pose and clip JSON, the option objects of the JS API and the
//! Spine and glTF exports are all read and written here. It replaced `serde` and
//! `serde_json` to keep the wasm small (issue 9, `docs/SIZE.md`): their generic
//! visitors and derive output were about 100 KB of the gzipped wasm, this module and its
//! per-type code a fraction of that.
//!
//! - [`Reader`] is a pull parser over a `&str`: a type reads itself with
//!   [`Reader::f32`], [`Reader::string`], [`Reader::object`] and so on, and every error
//!   carries the 1-based line and column where it was found, with the messages `serde_json`
//!   gave (`missing field`, `unknown field`, `invalid type: string "x", expected f32`).
//! - [`Writer`] writes compact JSON. Floats are the shortest text that reads back to the
//!   same `f32` or `f64` (the `zmij` crate, as `serde_json` printed them), so a document
//!   saved, loaded and saved again is byte-identical.
//! - [`FromJson`] and [`ToJson`] are implemented for numbers, strings, `bool`, `Vec`,
//!   arrays, `Option`, `BTreeMap<String, _>` (a key given twice is refused: `duplicate
//!   key`, where `serde_json` let the last one win) and [`Value`], the tree of any JSON value.
//!
//! ```
//! use sprite_rig::json::{self, Value};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let v: Vec<[f32; 2]> = json::from_str("[[1, 2.5], [0.1, -3]]")?;
//! assert_eq!(v, vec![[1.0, 2.5], [0.1, -3.0]]);
//! assert_eq!(json::to_string(&v), "[[1.0,2.5],[0.1,-3.0]]");
//! let any: Value = json::from_str(r#"{"b": [true, null], "a": 1}"#)?;
//! assert_eq!(json::to_string(&any), r#"{"a":1,"b":[true,null]}"#);
//! let err = json::from_str::<Vec<f32>>("[1, \"x\"]").unwrap_err();
//! assert_eq!(err.to_string(), "invalid type: string \"x\", expected f32 at line 1 column 7");
//! # Ok(())
//! # }
//! ```

use std::collections::BTreeMap;
use std::fmt;

/// Deepest nesting of arrays and objects a reader accepts (as `serde_json`).
pub const MAX_DEPTH: usize = 128;

/// Why JSON could not be read: a message and where (1-based line and column; 0 and 0
/// when the error has no position, such as one from validating a value).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JsonError {
    message: String,
    line: usize,
    column: usize,
    /// Set when the value read was well-formed but over one of [`crate::limits`] (a
    /// skeleton of 1025 bones), so callers can report `LIMIT` rather than bad JSON.
    /// Boxed: a `JsonError` is in every reader's `Result`, and a larger one made all of
    /// them larger (2.8 KB of the gzipped wasm).
    limit: Option<Box<crate::limits::LimitError>>,
}

impl JsonError {
    /// An error with no position.
    #[must_use]
    pub fn custom(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            line: 0,
            column: 0,
            limit: None,
        }
    }

    /// The limit the value read is over, if that is why it was refused.
    #[must_use]
    pub fn limit(&self) -> Option<&crate::limits::LimitError> {
        self.limit.as_deref()
    }

    /// The message without its position.
    #[must_use]
    pub fn message(&self) -> &str {
        &self.message
    }

    /// 1-based line of the error, 0 if it has none.
    #[must_use]
    pub fn line(&self) -> usize {
        self.line
    }

    /// 1-based column (characters) of the error, 0 if it has none.
    #[must_use]
    pub fn column(&self) -> usize {
        self.column
    }
}

impl fmt::Display for JsonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            f.write_str(&self.message)
        } else {
            write!(
                f,
                "{} at line {} column {}",
                self.message, self.line, self.column
            )
        }
    }
}

impl std::error::Error for JsonError {}

/// A number as it was read: integers stay exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Number {
    /// A non-negative integer.
    PosInt(u64),
    /// A negative integer.
    NegInt(i64),
    /// Any other number (with a fraction or exponent, or out of the integer ranges).
    Float(f64),
}

impl Number {
    /// The number as `f64` (large integers rounded).
    #[must_use]
    pub fn as_f64(&self) -> f64 {
        match *self {
            Number::PosInt(u) => u as f64,
            Number::NegInt(i) => i as f64,
            Number::Float(f) => f,
        }
    }
}

/// Any JSON value. Objects are ordered by key, so writing one is deterministic.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Value {
    /// `null`.
    #[default]
    Null,
    /// `true` or `false`.
    Bool(bool),
    /// A number.
    Number(Number),
    /// A string.
    String(String),
    /// An array.
    Array(Vec<Value>),
    /// An object, by key.
    Object(BTreeMap<String, Value>),
}

/// A type that reads itself from a [`Reader`].
pub trait FromJson: Sized {
    /// Reads one value of this type at the reader's position.
    ///
    /// # Errors
    /// A [`JsonError`] at the position where the text is not this type.
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError>;
}

/// A type that writes itself to a [`Writer`].
pub trait ToJson {
    /// Writes this value.
    fn to_json(&self, w: &mut Writer);
}

/// Reads a whole text as `T`; only whitespace may follow the value.
///
/// # Errors
/// A [`JsonError`] with the line and column of the first problem.
pub fn from_str<T: FromJson>(text: &str) -> Result<T, JsonError> {
    let mut r = Reader::new(text);
    let v = T::from_json(&mut r)?;
    r.end()?;
    Ok(v)
}

/// Writes `value` as compact JSON.
#[must_use]
pub fn to_string<T: ToJson + ?Sized>(value: &T) -> String {
    let mut w = Writer::new();
    value.to_json(&mut w);
    w.finish()
}

/// [`to_string`], or `None` when a number was not finite (written as `null`, which a
/// format that needs a number there would read as 0 or refuse).
#[must_use]
pub fn to_string_finite<T: ToJson + ?Sized>(value: &T) -> Option<String> {
    let mut w = Writer::new();
    value.to_json(&mut w);
    (!w.non_finite).then(|| w.finish())
}

/// What a value at the reader's position starts as, for type errors.
enum Found {
    Null,
    Bool(bool),
    Int(i128),
    Float(f64),
    Str(String),
    Seq,
    Map,
}

impl fmt::Display for Found {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Found::Null => f.write_str("null"),
            Found::Bool(b) => write!(f, "boolean `{b}`"),
            Found::Int(i) => write!(f, "integer `{i}`"),
            Found::Float(x) => {
                let mut buf = zmij::Buffer::new();
                write!(f, "floating point `{}`", buf.format(*x))
            }
            Found::Str(s) => write!(f, "string {s:?}"),
            Found::Seq => f.write_str("sequence"),
            Found::Map => f.write_str("map"),
        }
    }
}

/// A pull parser over JSON text; see the module docs.
#[derive(Debug)]
pub struct Reader<'a> {
    text: &'a str,
    bytes: &'a [u8],
    pos: usize,
    depth: usize,
    /// Just past the last object key read: where key errors are reported, as serde_json does.
    key_end: usize,
    /// Inside [`Reader::value_lenient`]: a key given twice in an object is let through.
    lenient: bool,
}

impl<'a> Reader<'a> {
    /// A reader at the start of `text`.
    #[must_use]
    pub fn new(text: &'a str) -> Self {
        Self {
            text,
            bytes: text.as_bytes(),
            pos: 0,
            depth: 0,
            key_end: 0,
            lenient: false,
        }
    }

    /// An error at the reader's position (the last character read).
    #[must_use]
    #[cold]
    #[inline(never)]
    pub fn error(&self, message: impl Into<String>) -> JsonError {
        self.error_at(self.pos, message)
    }

    /// An error here for a value over a limit ([`JsonError::limit`]); `message` says what
    /// was refused.
    #[must_use]
    pub fn limit_error(
        &self,
        message: impl Into<String>,
        limit: crate::limits::LimitError,
    ) -> JsonError {
        JsonError {
            limit: Some(Box::new(limit)),
            ..self.error(message)
        }
    }

    #[cold]
    #[inline(never)]
    fn error_at(&self, pos: usize, message: impl Into<String>) -> JsonError {
        // A position inside a multi-byte character (the reader steps bytes) counts that
        // character, as a position after an ASCII one counts it; slicing there failed and
        // counted the whole text.
        let mut end = pos.min(self.text.len());
        while !self.text.is_char_boundary(end) {
            end += 1;
        }
        let upto = self.text.get(..end).unwrap_or(self.text);
        let mut line = 1;
        let mut column = 0;
        for ch in upto.chars() {
            if ch == '\n' {
                line += 1;
                column = 0;
            } else {
                column += 1;
            }
        }
        JsonError {
            message: message.into(),
            line,
            column,
            limit: None,
        }
    }

    fn skip_ws(&mut self) {
        while let Some(b' ' | b'\n' | b'\t' | b'\r') = self.bytes.get(self.pos) {
            self.pos += 1;
        }
    }

    /// The next non-whitespace byte, not consumed.
    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.bytes.get(self.pos).copied()
    }

    /// Checks that only whitespace is left.
    ///
    /// # Errors
    /// `trailing characters` at the first other character.
    pub fn end(&mut self) -> Result<(), JsonError> {
        if self.peek().is_some() {
            self.pos += 1;
            return Err(self.error("trailing characters"));
        }
        Ok(())
    }

    fn eof(&self, what: &str) -> JsonError {
        self.error(format!("EOF while parsing {what}"))
    }

    /// Consumes `word` (`true`, `false`, `null`) whose first byte was peeked.
    fn literal(&mut self, word: &[u8]) -> Result<(), JsonError> {
        for &b in word {
            match self.bytes.get(self.pos) {
                None => return Err(self.eof("a value")),
                Some(&c) => {
                    self.pos += 1;
                    if c != b {
                        return Err(self.error("expected ident"));
                    }
                }
            }
        }
        Ok(())
    }

    /// Consumes `null` if it is next; for optional values.
    ///
    /// # Errors
    /// A malformed literal starting with `n`.
    pub fn null(&mut self) -> Result<bool, JsonError> {
        if self.peek() == Some(b'n') {
            self.literal(b"null")?;
            Ok(true)
        } else {
            Ok(false)
        }
    }

    /// The error for a value of the wrong type: reads the value to describe it.
    #[cold]
    #[inline(never)]
    fn invalid_type(&mut self, expected: &str) -> JsonError {
        let found = match self.peek() {
            None => return self.eof("a value"),
            Some(b'n') => match self.literal(b"null") {
                Ok(()) => Found::Null,
                Err(e) => return e,
            },
            Some(b't') => match self.literal(b"true") {
                Ok(()) => Found::Bool(true),
                Err(e) => return e,
            },
            Some(b'f') => match self.literal(b"false") {
                Ok(()) => Found::Bool(false),
                Err(e) => return e,
            },
            Some(b'"') => match self.string_raw() {
                Ok(s) => Found::Str(s),
                Err(e) => return e,
            },
            // At the bracket, not past it, as serde_json reports.
            Some(b'[') => Found::Seq,
            Some(b'{') => Found::Map,
            Some(b'-' | b'0'..=b'9') => match self.number_token() {
                Ok((text, integer)) => match self.number_found(text, integer) {
                    Ok(found) => found,
                    Err(e) => return e,
                },
                Err(e) => return e,
            },
            Some(_) => {
                self.pos += 1;
                return self.error("expected value");
            }
        };
        self.error(format!("invalid type: {found}, expected {expected}"))
    }

    /// What a number token is, for type errors; `number out of range` past `f64`.
    fn number_found(&self, text: &str, integer: bool) -> Result<Found, JsonError> {
        if integer {
            if let Ok(i) = text.parse::<i128>() {
                return Ok(Found::Int(i));
            }
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Found::Float(v)),
            _ => Err(self.error("number out of range")),
        }
    }

    /// Scans a number; returns its text and whether it is an integer (no fraction or
    /// exponent).
    fn number_token(&mut self) -> Result<(&'a str, bool), JsonError> {
        let b = self.bytes;
        let start = self.pos;
        let mut i = start;
        if b.get(i) == Some(&b'-') {
            i += 1;
        }
        let digit = |i: usize| b.get(i).is_some_and(u8::is_ascii_digit);
        match b.get(i) {
            Some(b'0') => {
                i += 1;
                if digit(i) {
                    self.pos = i + 1;
                    return Err(self.error("invalid number"));
                }
            }
            Some(b'1'..=b'9') => {
                while digit(i) {
                    i += 1;
                }
            }
            None => {
                self.pos = i;
                return Err(self.eof("a value"));
            }
            Some(_) => {
                self.pos = i + 1;
                return Err(self.error("invalid number"));
            }
        }
        let mut integer = true;
        if b.get(i) == Some(&b'.') {
            integer = false;
            i += 1;
            if !digit(i) {
                self.pos = i + usize::from(i < b.len());
                return Err(if i < b.len() {
                    self.error("invalid number")
                } else {
                    self.eof("a value")
                });
            }
            while digit(i) {
                i += 1;
            }
        }
        if let Some(b'e' | b'E') = b.get(i) {
            integer = false;
            i += 1;
            if let Some(b'+' | b'-') = b.get(i) {
                i += 1;
            }
            if !digit(i) {
                self.pos = i + usize::from(i < b.len());
                return Err(if i < b.len() {
                    self.error("invalid number")
                } else {
                    self.eof("a value")
                });
            }
            while digit(i) {
                i += 1;
            }
        }
        self.pos = i;
        Ok((self.text.get(start..i).unwrap_or(""), integer))
    }

    /// Reads a number as `f64`.
    ///
    /// # Errors
    /// `invalid type` for anything but a number, `number out of range` past `f64`.
    pub fn f64(&mut self) -> Result<f64, JsonError> {
        match self.peek() {
            Some(b'-' | b'0'..=b'9') => {}
            _ => return Err(self.invalid_type("f64")),
        }
        let (text, _) = self.number_token()?;
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.error("number out of range")),
        }
    }

    /// Reads a number as `f32`, rounded once from its decimal text.
    ///
    /// # Errors
    /// `invalid type` for anything but a number, `number out of range` past `f32`.
    pub fn f32(&mut self) -> Result<f32, JsonError> {
        match self.peek() {
            Some(b'-' | b'0'..=b'9') => {}
            _ => return Err(self.invalid_type("f32")),
        }
        let (text, _) = self.number_token()?;
        match text.parse::<f32>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.error("number out of range")),
        }
    }

    /// Reads an integer in `min..=max`; `expected` names the type for errors (`u32`).
    fn integer(&mut self, min: i128, max: i128, expected: &str) -> Result<i128, JsonError> {
        match self.peek() {
            Some(b'-' | b'0'..=b'9') => {}
            _ => return Err(self.invalid_type(expected)),
        }
        let (text, integer) = self.number_token()?;
        match self.number_found(text, integer)? {
            Found::Int(v) if (min..=max).contains(&v) => Ok(v),
            Found::Int(v) => {
                Err(self.error(format!("invalid value: integer `{v}`, expected {expected}")))
            }
            found => Err(self.error(format!("invalid type: {found}, expected {expected}"))),
        }
    }

    /// Reads a `true` or `false`.
    ///
    /// # Errors
    /// `invalid type` for anything else.
    pub fn bool(&mut self) -> Result<bool, JsonError> {
        match self.peek() {
            Some(b't') => self.literal(b"true").map(|()| true),
            Some(b'f') => self.literal(b"false").map(|()| false),
            _ => Err(self.invalid_type("a boolean")),
        }
    }

    /// Reads a string.
    ///
    /// # Errors
    /// `invalid type` for anything else; bad escapes or control characters.
    pub fn string(&mut self) -> Result<String, JsonError> {
        if self.peek() != Some(b'"') {
            return Err(self.invalid_type("a string"));
        }
        self.string_raw()
    }

    /// Reads the string whose opening quote is next.
    fn string_raw(&mut self) -> Result<String, JsonError> {
        self.pos += 1;
        let mut out = String::new();
        loop {
            let start = self.pos;
            while let Some(&c) = self.bytes.get(self.pos) {
                if c == b'"' || c == b'\\' || c < 0x20 {
                    break;
                }
                self.pos += 1;
            }
            out.push_str(self.text.get(start..self.pos).unwrap_or(""));
            match self.bytes.get(self.pos) {
                None => return Err(self.eof("a string")),
                Some(b'"') => {
                    self.pos += 1;
                    return Ok(out);
                }
                Some(b'\\') => {
                    self.pos += 1;
                    let Some(&e) = self.bytes.get(self.pos) else {
                        return Err(self.eof("a string"));
                    };
                    self.pos += 1;
                    match e {
                        b'"' => out.push('"'),
                        b'\\' => out.push('\\'),
                        b'/' => out.push('/'),
                        b'b' => out.push('\u{8}'),
                        b'f' => out.push('\u{c}'),
                        b'n' => out.push('\n'),
                        b'r' => out.push('\r'),
                        b't' => out.push('\t'),
                        b'u' => out.push(self.unicode_escape()?),
                        _ => return Err(self.error("invalid escape")),
                    }
                }
                Some(_) => {
                    self.pos += 1;
                    return Err(self.error(
                        "control character (\\u0000-\\u001F) found while parsing a string",
                    ));
                }
            }
        }
    }

    fn hex4(&mut self) -> Result<u32, JsonError> {
        let mut v = 0;
        for _ in 0..4 {
            let Some(&c) = self.bytes.get(self.pos) else {
                return Err(self.eof("a string"));
            };
            self.pos += 1;
            let d = match c {
                b'0'..=b'9' => c - b'0',
                b'a'..=b'f' => c - b'a' + 10,
                b'A'..=b'F' => c - b'A' + 10,
                _ => return Err(self.error("invalid escape")),
            };
            v = v * 16 + u32::from(d);
        }
        Ok(v)
    }

    /// The character of a `\u` escape (the `\u` consumed), pairing surrogates.
    fn unicode_escape(&mut self) -> Result<char, JsonError> {
        let first = self.hex4()?;
        let code = if (0xD800..0xDC00).contains(&first) {
            if self.bytes.get(self.pos..self.pos + 2) != Some(b"\\u") {
                self.pos = (self.pos + 1).min(self.bytes.len());
                return Err(self.error("unexpected end of hex escape"));
            }
            self.pos += 2;
            let second = self.hex4()?;
            if !(0xDC00..0xE000).contains(&second) {
                return Err(self.error("lone leading surrogate in hex escape"));
            }
            0x10000 + ((first - 0xD800) << 10) + (second - 0xDC00)
        } else {
            first
        };
        char::from_u32(code).ok_or_else(|| self.error("invalid unicode code point"))
    }

    fn enter(&mut self) -> Result<(), JsonError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.error("recursion limit exceeded"));
        }
        Ok(())
    }

    /// Reads an array, calling `item` at each element.
    ///
    /// # Errors
    /// `invalid type` if the value is not an array (`expected` names what was), syntax
    /// errors, or any error of `item`.
    pub fn array(
        &mut self,
        expected: &str,
        mut item: impl FnMut(&mut Self) -> Result<(), JsonError>,
    ) -> Result<(), JsonError> {
        self.array_dyn(expected, &mut item)
    }

    /// [`Reader::array`] compiled once: the element reader is called through `dyn`.
    fn array_dyn(
        &mut self,
        expected: &str,
        item: &mut dyn FnMut(&mut Self) -> Result<(), JsonError>,
    ) -> Result<(), JsonError> {
        if self.open(b'[', b']', expected)? {
            return Ok(());
        }
        loop {
            item(self)?;
            if self.next_or_close(b']', "a list")? {
                return Ok(());
            }
        }
    }

    /// Steps into an array or object that must start here with `open`; whether it was
    /// empty (then also closed by `close`, and left).
    #[inline]
    fn open(&mut self, open: u8, close: u8, expected: &str) -> Result<bool, JsonError> {
        if self.peek() != Some(open) {
            return Err(self.invalid_type(expected));
        }
        self.pos += 1;
        self.enter()?;
        if self.peek() == Some(close) {
            self.pos += 1;
            self.depth -= 1;
            return Ok(true);
        }
        Ok(false)
    }

    /// After an element or a field's value: a comma (then more must follow) or `close`
    /// (then the container is left); whether it closed. `what` names the container for the
    /// end-of-file message.
    #[inline]
    fn next_or_close(&mut self, close: u8, what: &str) -> Result<bool, JsonError> {
        match self.peek() {
            Some(b',') => {
                self.pos += 1;
                if self.peek() == Some(close) {
                    self.pos += 1;
                    return Err(self.error("trailing comma"));
                }
                Ok(false)
            }
            Some(c) if c == close => {
                self.pos += 1;
                self.depth -= 1;
                Ok(true)
            }
            Some(_) => {
                self.pos += 1;
                Err(self.error(if close == b']' {
                    "expected `,` or `]`"
                } else {
                    "expected `,` or `}`"
                }))
            }
            None => Err(self.eof(what)),
        }
    }

    /// Reads an object, calling `field` with each key, the reader at its value; `field`
    /// must read the value (or fail).
    ///
    /// # Errors
    /// `invalid type` if the value is not an object (`expected` names what was), syntax
    /// errors, or any error of `field`.
    pub fn object(
        &mut self,
        expected: &str,
        mut field: impl FnMut(&mut Self, &str) -> Result<(), JsonError>,
    ) -> Result<(), JsonError> {
        self.object_dyn(expected, &mut field)
    }

    /// [`Reader::object`] compiled once: the field reader is called through `dyn`.
    fn object_dyn(
        &mut self,
        expected: &str,
        field: &mut dyn FnMut(&mut Self, &str) -> Result<(), JsonError>,
    ) -> Result<(), JsonError> {
        if self.open(b'{', b'}', expected)? {
            return Ok(());
        }
        loop {
            match self.peek() {
                Some(b'"') => {}
                Some(_) => {
                    self.pos += 1;
                    return Err(self.error("key must be a string"));
                }
                None => return Err(self.eof("an object")),
            }
            let key = self.string_raw()?;
            self.key_end = self.pos;
            match self.peek() {
                Some(b':') => self.pos += 1,
                Some(_) => {
                    self.pos += 1;
                    return Err(self.error("expected `:`"));
                }
                None => return Err(self.eof("an object")),
            }
            field(self, &key)?;
            if self.next_or_close(b'}', "an object")? {
                return Ok(());
            }
        }
    }

    /// Reads a field's value into `slot`, refusing a second value for the same field.
    ///
    /// # Errors
    /// `duplicate field` or the value's error.
    #[inline(never)]
    pub fn field<T: FromJson>(
        &mut self,
        slot: &mut Option<T>,
        name: &str,
    ) -> Result<(), JsonError> {
        if slot.is_some() {
            return Err(self.duplicate(name));
        }
        *slot = Some(T::from_json(self)?);
        Ok(())
    }

    /// A required field's value, or `missing field` (at the end of its object).
    ///
    /// # Errors
    /// `missing field` if `slot` is empty.
    pub fn required<T>(&self, slot: Option<T>, name: &str) -> Result<T, JsonError> {
        slot.ok_or_else(|| self.missing(name))
    }

    #[cold]
    #[inline(never)]
    fn missing(&self, name: &str) -> JsonError {
        self.error(format!("missing field `{name}`"))
    }

    #[cold]
    #[inline(never)]
    fn duplicate(&self, name: &str) -> JsonError {
        self.error_at(self.key_end, format!("duplicate field `{name}`"))
    }

    #[cold]
    #[inline(never)]
    fn duplicate_key(&self, key: &str) -> JsonError {
        self.error_at(self.key_end, format!("duplicate key `{key}`"))
    }

    /// The error for a key no field has: `unknown field`, listing `expected`.
    #[must_use]
    #[cold]
    #[inline(never)]
    pub fn unknown_field(&self, name: &str, expected: &[&str]) -> JsonError {
        self.unknown(self.key_end, "field", name, expected)
    }

    /// The error for a string naming no variant: `unknown variant`, listing `expected`.
    #[must_use]
    pub fn unknown_variant(&self, name: &str, expected: &[&str]) -> JsonError {
        self.unknown(self.pos, "variant", name, expected)
    }

    fn unknown(&self, pos: usize, what: &str, name: &str, expected: &[&str]) -> JsonError {
        let mut message = format!("unknown {what} `{name}`, ");
        match expected {
            [] => message.push_str(&format!("there are no {what}s")),
            [one] => message.push_str(&format!("expected `{one}`")),
            [first, second] => message.push_str(&format!("expected `{first}` or `{second}`")),
            more => {
                message.push_str("expected one of ");
                for (i, e) in more.iter().enumerate() {
                    if i > 0 {
                        message.push_str(", ");
                    }
                    message.push_str(&format!("`{e}`"));
                }
            }
        }
        self.error_at(pos, message)
    }

    /// [`Reader::value`], letting a key given twice in an object through (the last one
    /// wins): for what is read leniently or skipped, such as a layer's quality report.
    ///
    /// # Errors
    /// Syntax errors.
    pub fn value_lenient(&mut self) -> Result<Value, JsonError> {
        let outer = std::mem::replace(&mut self.lenient, true);
        let v = self.value();
        self.lenient = outer;
        v
    }

    /// Reads any value (used for untyped options and to skip values). A key given twice in
    /// an object is refused.
    ///
    /// # Errors
    /// Syntax errors.
    pub fn value(&mut self) -> Result<Value, JsonError> {
        match self.peek() {
            None => Err(self.eof("a value")),
            Some(b'n') => self.literal(b"null").map(|()| Value::Null),
            Some(b't') => self.literal(b"true").map(|()| Value::Bool(true)),
            Some(b'f') => self.literal(b"false").map(|()| Value::Bool(false)),
            Some(b'"') => self.string_raw().map(Value::String),
            Some(b'-' | b'0'..=b'9') => {
                let (text, integer) = self.number_token()?;
                let n = if integer {
                    match text.parse::<i128>() {
                        Ok(i) if i >= 0 => u64::try_from(i).ok().map(Number::PosInt),
                        // `-0` is the float -0.0, as serde_json reads it.
                        Ok(i) => i64::try_from(i).ok().map(Number::NegInt),
                        Err(_) => None,
                    }
                } else {
                    None
                };
                match n {
                    Some(Number::PosInt(0)) if text.starts_with('-') => {
                        Ok(Value::Number(Number::Float(-0.0)))
                    }
                    Some(n) => Ok(Value::Number(n)),
                    None => match text.parse::<f64>() {
                        Ok(v) if v.is_finite() => Ok(Value::Number(Number::Float(v))),
                        _ => Err(self.error("number out of range")),
                    },
                }
            }
            Some(b'[') => {
                let mut items = Vec::new();
                self.array("a sequence", |r| {
                    items.push(r.value()?);
                    Ok(())
                })?;
                Ok(Value::Array(items))
            }
            Some(b'{') => {
                let mut map = BTreeMap::new();
                self.object("a map", |r, key| {
                    // As in every other map: a key given twice is refused (the last value
                    // won, in nested option objects of a document).
                    if !r.lenient && map.contains_key(key) {
                        return Err(r.duplicate_key(key));
                    }
                    let v = r.value()?;
                    map.insert(key.to_owned(), v);
                    Ok(())
                })?;
                Ok(Value::Object(map))
            }
            Some(_) => {
                self.pos += 1;
                Err(self.error("expected value"))
            }
        }
    }

    /// Reads a string that must be one of `variants`; returns its index.
    ///
    /// # Errors
    /// `invalid type` for a non-string, `unknown variant` for another string.
    pub fn variant(&mut self, expected: &str, variants: &[&str]) -> Result<usize, JsonError> {
        if self.peek() != Some(b'"') {
            return Err(self.invalid_type(expected));
        }
        let s = self.string_raw()?;
        variants
            .iter()
            .position(|v| *v == s)
            .ok_or_else(|| self.unknown_variant(&s, variants))
    }

    /// Whether the next value is a string (not consumed).
    pub fn at_string(&mut self) -> bool {
        self.peek() == Some(b'"')
    }
}

macro_rules! int_from_json {
    ($($t:ty),*) => {$(
        impl FromJson for $t {
            fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
                let v = r.integer(i128::from(<$t>::MIN), i128::from(<$t>::MAX), stringify!($t))?;
                // In range: checked by `integer`.
                <$t>::try_from(v).map_err(|_| r.error("number out of range"))
            }
        }
        impl ToJson for $t {
            fn to_json(&self, w: &mut Writer) {
                w.integer(i128::from(*self));
            }
        }
    )*};
}

int_from_json!(u8, u16, u32, u64, i32, i64);

impl FromJson for usize {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        let max = i128::try_from(usize::MAX).unwrap_or(i128::MAX);
        let v = r.integer(0, max, "usize")?;
        usize::try_from(v).map_err(|_| r.error("number out of range"))
    }
}

impl ToJson for usize {
    fn to_json(&self, w: &mut Writer) {
        // usize is at most 64 bits on every target.
        w.integer(*self as i128);
    }
}

/// `FromJson` for types the reader reads with one method of its own.
macro_rules! from_json_by {
    ($($t:ty => $method:ident),* $(,)?) => {$(
        impl FromJson for $t {
            fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
                r.$method()
            }
        }
    )*};
}

from_json_by!(f32 => f32, f64 => f64, bool => bool, String => string, Value => value);

impl<T: FromJson> FromJson for Option<T> {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        if r.null()? {
            Ok(None)
        } else {
            T::from_json(r).map(Some)
        }
    }
}

impl<T: FromJson> FromJson for Vec<T> {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        let mut out = Vec::new();
        r.array("a sequence", |r| {
            out.push(T::from_json(r)?);
            Ok(())
        })?;
        Ok(out)
    }
}

impl<T: FromJson + Copy + Default, const N: usize> FromJson for [T; N] {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        let expected = format!("an array of length {N}");
        let mut out = [T::default(); N];
        let mut n = 0;
        r.array(&expected, |r| {
            let v = T::from_json(r)?;
            if let Some(slot) = out.get_mut(n) {
                *slot = v;
            }
            n += 1;
            Ok(())
        })?;
        if n != N {
            return Err(r.error(format!("invalid length {n}, expected {expected}")));
        }
        Ok(out)
    }
}

impl<T: FromJson> FromJson for BTreeMap<String, T> {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        let mut map = BTreeMap::new();
        r.object("a map", |r, key| {
            if map.contains_key(key) {
                // serde_json lets the last value win; a pose naming a bone twice is a
                // mistake to report, not to resolve silently.
                return Err(r.duplicate_key(key));
            }
            let v = T::from_json(r)?;
            map.insert(key.to_owned(), v);
            Ok(())
        })?;
        Ok(map)
    }
}

/// Writes compact JSON; see the module docs.
#[derive(Debug, Default)]
pub struct Writer {
    out: String,
    /// Whether a non-finite number was written (as `null`).
    non_finite: bool,
}

/// Writes the fields of one object ([`Writer::object`]).
#[derive(Debug)]
pub struct ObjectWriter<'w> {
    w: &'w mut Writer,
    first: bool,
}

impl ObjectWriter<'_> {
    /// Writes the key of the next field; its value must be written next.
    #[inline(never)]
    pub fn key(&mut self, name: &str) -> &mut Writer {
        if !self.first {
            self.w.out.push(',');
        }
        self.first = false;
        self.w.string(name);
        self.w.out.push(':');
        self.w
    }

    /// Writes one field.
    pub fn field<T: ToJson + ?Sized>(&mut self, name: &str, value: &T) -> &mut Self {
        value.to_json(self.key(name));
        self
    }

    /// Writes a field that is `Some`; skips it when `None`.
    pub fn field_opt<T: ToJson>(&mut self, name: &str, value: &Option<T>) -> &mut Self {
        if let Some(v) = value {
            v.to_json(self.key(name));
        }
        self
    }

    /// Writes a field unless `skip`.
    pub fn field_unless<T: ToJson + ?Sized>(
        &mut self,
        skip: bool,
        name: &str,
        value: &T,
    ) -> &mut Self {
        if !skip {
            value.to_json(self.key(name));
        }
        self
    }
}

impl Writer {
    /// An empty writer.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The text written.
    #[must_use]
    pub fn finish(self) -> String {
        self.out
    }

    /// Writes `null`.
    pub fn null(&mut self) {
        self.out.push_str("null");
    }

    /// Writes `true` or `false`.
    pub fn bool(&mut self, b: bool) {
        self.out.push_str(if b { "true" } else { "false" });
    }

    /// Writes an integer.
    #[inline(never)]
    pub fn integer(&mut self, v: i128) {
        let mut buf = itoa::Buffer::new();
        self.out.push_str(buf.format(v));
    }

    /// Writes the shortest text that reads back to `v` (`null` if not finite).
    #[inline(never)]
    pub fn f32(&mut self, v: f32) {
        if v.is_finite() {
            let mut buf = zmij::Buffer::new();
            self.out.push_str(buf.format_finite(v));
        } else {
            self.non_finite = true;
            self.null();
        }
    }

    /// Writes the shortest text that reads back to `v` (`null` if not finite).
    #[inline(never)]
    pub fn f64(&mut self, v: f64) {
        if v.is_finite() {
            let mut buf = zmij::Buffer::new();
            self.out.push_str(buf.format_finite(v));
        } else {
            self.non_finite = true;
            self.null();
        }
    }

    /// Writes a string, escaping quotes, backslashes and control characters.
    #[inline(never)]
    pub fn string(&mut self, s: &str) {
        self.out.push('"');
        let mut start = 0;
        for (i, b) in s.bytes().enumerate() {
            let escape: &str = match b {
                b'"' => "\\\"",
                b'\\' => "\\\\",
                b'\n' => "\\n",
                b'\r' => "\\r",
                b'\t' => "\\t",
                0x08 => "\\b",
                0x0c => "\\f",
                0..=0x1f => "",
                _ => continue,
            };
            self.out.push_str(s.get(start..i).unwrap_or(""));
            if escape.is_empty() {
                const HEX: &[u8; 16] = b"0123456789abcdef";
                self.out.push_str("\\u00");
                self.out.push(char::from(HEX[usize::from(b >> 4)]));
                self.out.push(char::from(HEX[usize::from(b & 15)]));
            } else {
                self.out.push_str(escape);
            }
            start = i + 1;
        }
        self.out.push_str(s.get(start..).unwrap_or(""));
        self.out.push('"');
    }

    /// Writes an object whose fields `fields` writes.
    pub fn object(&mut self, fields: impl FnOnce(&mut ObjectWriter<'_>)) {
        self.out.push('{');
        let mut o = ObjectWriter {
            w: self,
            first: true,
        };
        fields(&mut o);
        o.w.out.push('}');
    }

    /// Writes an array of `items`.
    pub fn array<T: ToJson>(&mut self, items: &[T]) {
        self.array_of(items.iter(), |w, item| item.to_json(w));
    }

    /// Writes an array with one element per item, each written by `each`.
    pub fn array_of<I: IntoIterator>(
        &mut self,
        items: I,
        mut each: impl FnMut(&mut Self, I::Item),
    ) {
        self.out.push('[');
        for (i, item) in items.into_iter().enumerate() {
            if i > 0 {
                self.out.push(',');
            }
            each(self, item);
        }
        self.out.push(']');
    }
}

impl ToJson for f32 {
    fn to_json(&self, w: &mut Writer) {
        w.f32(*self);
    }
}

impl ToJson for f64 {
    fn to_json(&self, w: &mut Writer) {
        w.f64(*self);
    }
}

impl ToJson for bool {
    fn to_json(&self, w: &mut Writer) {
        w.bool(*self);
    }
}

impl ToJson for str {
    fn to_json(&self, w: &mut Writer) {
        w.string(self);
    }
}

impl ToJson for String {
    fn to_json(&self, w: &mut Writer) {
        w.string(self);
    }
}

impl<T: ToJson + ?Sized> ToJson for &T {
    fn to_json(&self, w: &mut Writer) {
        (**self).to_json(w);
    }
}

impl<T: ToJson> ToJson for Option<T> {
    fn to_json(&self, w: &mut Writer) {
        match self {
            Some(v) => v.to_json(w),
            None => w.null(),
        }
    }
}

impl<T: ToJson> ToJson for [T] {
    fn to_json(&self, w: &mut Writer) {
        w.array(self);
    }
}

impl<T: ToJson> ToJson for Vec<T> {
    fn to_json(&self, w: &mut Writer) {
        w.array(self);
    }
}

impl<T: ToJson, const N: usize> ToJson for [T; N] {
    fn to_json(&self, w: &mut Writer) {
        w.array(self);
    }
}

impl<T: ToJson> ToJson for BTreeMap<String, T> {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            for (k, v) in self {
                o.field(k, v);
            }
        });
    }
}

impl ToJson for Number {
    fn to_json(&self, w: &mut Writer) {
        match *self {
            Number::PosInt(u) => u.to_json(w),
            Number::NegInt(i) => i.to_json(w),
            Number::Float(f) => w.f64(f),
        }
    }
}

impl ToJson for Value {
    fn to_json(&self, w: &mut Writer) {
        match self {
            Value::Null => w.null(),
            Value::Bool(b) => w.bool(*b),
            Value::Number(n) => n.to_json(w),
            Value::String(s) => w.string(s),
            Value::Array(items) => w.array(items),
            Value::Object(map) => map.to_json(w),
        }
    }
}

/// Reads an object's fields into `Option` locals named `$var`, one per JSON key `$key`;
/// refuses unknown and repeated keys. The struct is then built from the locals with
/// [`Reader::required`], `unwrap_or_default` or `flatten` (optional fields are
/// `Option<Option<T>>`, so an explicit `null` reads as absent).
macro_rules! read_fields {
    ($r:expr, $what:expr, { $($var:ident : $key:literal),* $(,)? }) => {
        $(let mut $var = None;)*
        $r.object($what, |r, key| match key {
            $($key => r.field(&mut $var, key),)*
            _ => Err(r.unknown_field(key, &[$($key),*])),
        })?;
    };
}
pub(crate) use read_fields;
