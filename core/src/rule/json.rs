//! The JSON form of a [`KnowledgeBase`], without a JSON crate in qftr-core's dependencies.
//!
//! Writing follows the derives' serde shape in `serde_json::to_string_pretty`'s layout (two
//! spaces, `"key": value`), floats in their shortest exact spelling (`{:?}`). Reading parses
//! any JSON text into a small value tree and hands it to the derived `Deserialize` impls (so
//! trapezoids are validated exactly as with any serde format); `f32` fields are parsed from
//! their text directly, so the round trip is bit-exact.

use std::fmt::Write as _;

use serde::Deserialize;
use serde::de::value::{Error as DeError, MapDeserializer, SeqDeserializer};
use serde::de::{self, IntoDeserializer, Visitor};

use super::{KnowledgeBase, Rule};
use crate::fuzzy::Trapezoid;
use crate::qftp::Persistence;

/// Why a knowledge base could not be read from JSON.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KbJsonError {
    /// The text is not JSON.
    #[error("JSON syntax error at line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column (in characters).
        column: usize,
        /// What was expected.
        message: String,
    },
    /// The JSON does not describe a valid knowledge base (missing field, bad trapezoid...).
    #[error("invalid knowledge base JSON: {0}")]
    Invalid(String),
}

// ---------------------------------------------------------------------------------------
// Writing

fn indent(out: &mut String, level: usize) {
    for _ in 0..level {
        out.push_str("  ");
    }
}

fn trapezoid(out: &mut String, key: &str, t: &Trapezoid, level: usize, last: bool) {
    indent(out, level);
    let _ = writeln!(out, "\"{key}\": {{");
    for (name, v, end) in [
        ("a", t.a(), ","),
        ("b", t.b(), ","),
        ("c", t.c(), ","),
        ("d", t.d(), ""),
    ] {
        indent(out, level + 1);
        let _ = writeln!(out, "\"{name}\": {v:?}{end}");
    }
    indent(out, level);
    out.push('}');
    if !last {
        out.push(',');
    }
    out.push('\n');
}

fn persistence_name(p: Persistence) -> &'static str {
    match p {
        Persistence::NonPersistence => "non-persistence",
        Persistence::Persistence => "persistence",
        Persistence::PartialPersistence => "partial-persistence",
    }
}

fn rule(out: &mut String, r: &Rule, level: usize, last: bool) {
    indent(out, level);
    out.push_str("{\n");
    let l = level + 1;
    trapezoid(out, "big_gap", &r.big_gap, l, false);
    indent(out, l);
    let _ = writeln!(out, "\"n_neighbors\": {},", r.n_neighbors);
    indent(out, l);
    out.push_str("\"qftp\": {\n");
    trapezoid(out, "high_new", &r.qftp.high_new, l + 1, false);
    trapezoid(out, "q_s", &r.qftp.q_s, l + 1, false);
    trapezoid(out, "s_t", &r.qftp.s_t, l + 1, false);
    trapezoid(out, "q_t", &r.qftp.q_t, l + 1, false);
    indent(out, l + 1);
    let _ = writeln!(
        out,
        "\"persistence\": \"{}\"",
        persistence_name(r.qftp.persistence)
    );
    indent(out, l);
    out.push_str("},\n");
    trapezoid(out, "high_beams", &r.high_beams, l, true);
    indent(out, level);
    out.push('}');
    if !last {
        out.push(',');
    }
    out.push('\n');
}

/// The pretty JSON text of `kb`.
pub(super) fn write_kb(kb: &KnowledgeBase) -> String {
    let mut out = String::with_capacity(64 + kb.rules.len() * 900);
    out.push_str("{\n");
    if kb.rules.is_empty() {
        out.push_str("  \"rules\": [],\n");
    } else {
        out.push_str("  \"rules\": [\n");
        for (i, r) in kb.rules.iter().enumerate() {
            rule(&mut out, r, 2, i + 1 == kb.rules.len());
        }
        out.push_str("  ],\n");
    }
    let _ = write!(out, "  \"threshold\": {:?}\n}}", kb.threshold);
    out
}

// ---------------------------------------------------------------------------------------
// Reading

/// A parsed JSON value; numbers keep their text so each field parses it at its own type.
#[derive(Debug, Clone, PartialEq)]
enum Value {
    Null,
    Bool(bool),
    Number(String),
    String(String),
    Array(Vec<Value>),
    Object(Vec<(String, Value)>),
}

/// Nesting deeper than this is rejected (a knowledge base nests 5 levels).
const MAX_DEPTH: usize = 64;

struct Parser<'a> {
    text: &'a str,
    pos: usize,
}

impl<'a> Parser<'a> {
    fn error(&self, message: impl Into<String>) -> KbJsonError {
        let before = &self.text[..self.pos.min(self.text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        KbJsonError::Syntax {
            line,
            column,
            message: message.into(),
        }
    }

    fn peek(&self) -> Option<u8> {
        self.text.as_bytes().get(self.pos).copied()
    }

    fn skip_ws(&mut self) {
        while let Some(b' ' | b'\t' | b'\n' | b'\r') = self.peek() {
            self.pos += 1;
        }
    }

    fn expect(&mut self, c: u8) -> Result<(), KbJsonError> {
        self.skip_ws();
        if self.peek() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.error(format!("expected `{}`", c as char)))
        }
    }

    fn literal(&mut self, word: &str, v: Value) -> Result<Value, KbJsonError> {
        if self.text[self.pos..].starts_with(word) {
            self.pos += word.len();
            Ok(v)
        } else {
            Err(self.error("expected a JSON value"))
        }
    }

    fn value(&mut self, depth: usize) -> Result<Value, KbJsonError> {
        if depth > MAX_DEPTH {
            return Err(self.error("nesting too deep"));
        }
        self.skip_ws();
        match self.peek() {
            None => Err(self.error("unexpected end of input")),
            Some(b'n') => self.literal("null", Value::Null),
            Some(b't') => self.literal("true", Value::Bool(true)),
            Some(b'f') => self.literal("false", Value::Bool(false)),
            Some(b'"') => Ok(Value::String(self.string()?)),
            Some(b'[') => {
                self.pos += 1;
                let mut items = Vec::new();
                self.skip_ws();
                if self.peek() == Some(b']') {
                    self.pos += 1;
                    return Ok(Value::Array(items));
                }
                loop {
                    items.push(self.value(depth + 1)?);
                    self.skip_ws();
                    match self.peek() {
                        Some(b',') => self.pos += 1,
                        Some(b']') => {
                            self.pos += 1;
                            return Ok(Value::Array(items));
                        }
                        _ => return Err(self.error("expected `,` or `]`")),
                    }
                }
            }
            Some(b'{') => {
                self.pos += 1;
                let mut fields = Vec::new();
                self.skip_ws();
                if self.peek() == Some(b'}') {
                    self.pos += 1;
                    return Ok(Value::Object(fields));
                }
                loop {
                    self.skip_ws();
                    if self.peek() != Some(b'"') {
                        return Err(self.error("expected a string key"));
                    }
                    let key = self.string()?;
                    self.expect(b':')?;
                    let v = self.value(depth + 1)?;
                    fields.push((key, v));
                    self.skip_ws();
                    match self.peek() {
                        Some(b',') => self.pos += 1,
                        Some(b'}') => {
                            self.pos += 1;
                            return Ok(Value::Object(fields));
                        }
                        _ => return Err(self.error("expected `,` or `}`")),
                    }
                }
            }
            Some(b'-' | b'0'..=b'9') => self.number(),
            Some(_) => Err(self.error("expected a JSON value")),
        }
    }

    fn number(&mut self) -> Result<Value, KbJsonError> {
        let start = self.pos;
        while let Some(b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9') = self.peek() {
            self.pos += 1;
        }
        let text = &self.text[start..self.pos];
        if text.parse::<f64>().is_err() {
            self.pos = start;
            return Err(self.error(format!("invalid number `{text}`")));
        }
        Ok(Value::Number(text.to_owned()))
    }

    fn hex4(&mut self) -> Result<u32, KbJsonError> {
        let digits = self
            .text
            .get(self.pos..self.pos + 4)
            .ok_or_else(|| self.error("truncated \\u escape"))?;
        let v = u32::from_str_radix(digits, 16).map_err(|_| self.error("bad \\u escape"))?;
        self.pos += 4;
        Ok(v)
    }

    fn string(&mut self) -> Result<String, KbJsonError> {
        // At the opening quote.
        self.pos += 1;
        let mut s = String::new();
        loop {
            let rest = &self.text[self.pos..];
            let Some(c) = rest.chars().next() else {
                return Err(self.error("unterminated string"));
            };
            self.pos += c.len_utf8();
            match c {
                '"' => return Ok(s),
                '\\' => {
                    let Some(e) = self.peek() else {
                        return Err(self.error("unterminated string"));
                    };
                    self.pos += 1;
                    match e {
                        b'"' => s.push('"'),
                        b'\\' => s.push('\\'),
                        b'/' => s.push('/'),
                        b'b' => s.push('\u{8}'),
                        b'f' => s.push('\u{c}'),
                        b'n' => s.push('\n'),
                        b'r' => s.push('\r'),
                        b't' => s.push('\t'),
                        b'u' => {
                            let hi = self.hex4()?;
                            let code = if (0xD800..0xDC00).contains(&hi) {
                                if !self.text[self.pos..].starts_with("\\u") {
                                    return Err(self.error("unpaired surrogate"));
                                }
                                self.pos += 2;
                                let lo = self.hex4()?;
                                if !(0xDC00..0xE000).contains(&lo) {
                                    return Err(self.error("unpaired surrogate"));
                                }
                                0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00)
                            } else {
                                hi
                            };
                            s.push(
                                char::from_u32(code)
                                    .ok_or_else(|| self.error("invalid \\u escape"))?,
                            );
                        }
                        _ => return Err(self.error("invalid escape")),
                    }
                }
                c if (c as u32) < 0x20 => return Err(self.error("control character in string")),
                c => s.push(c),
            }
        }
    }
}

fn parse(text: &str) -> Result<Value, KbJsonError> {
    let mut p = Parser { text, pos: 0 };
    let v = p.value(0)?;
    p.skip_ws();
    if p.pos != text.len() {
        return Err(p.error("trailing characters"));
    }
    Ok(v)
}

impl Value {
    fn unexpected(&self) -> de::Unexpected<'_> {
        match self {
            Value::Null => de::Unexpected::Unit,
            Value::Bool(b) => de::Unexpected::Bool(*b),
            Value::Number(s) => de::Unexpected::Other(s),
            Value::String(s) => de::Unexpected::Str(s),
            Value::Array(_) => de::Unexpected::Seq,
            Value::Object(_) => de::Unexpected::Map,
        }
    }
}

impl<'de> IntoDeserializer<'de, DeError> for Value {
    type Deserializer = Value;
    fn into_deserializer(self) -> Value {
        self
    }
}

impl<'de> de::Deserializer<'de> for Value {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self {
            Value::Null => visitor.visit_unit(),
            Value::Bool(b) => visitor.visit_bool(b),
            Value::Number(s) => {
                if let Ok(u) = s.parse::<u64>() {
                    visitor.visit_u64(u)
                } else if let Ok(i) = s.parse::<i64>() {
                    visitor.visit_i64(i)
                } else {
                    let f = s
                        .parse::<f64>()
                        .map_err(|_| de::Error::custom(format!("invalid number `{s}`")))?;
                    visitor.visit_f64(f)
                }
            }
            Value::String(s) => visitor.visit_string(s),
            Value::Array(items) => {
                let mut seq = SeqDeserializer::new(items.into_iter());
                let v = visitor.visit_seq(&mut seq)?;
                seq.end()?;
                Ok(v)
            }
            Value::Object(fields) => {
                let mut map = MapDeserializer::new(fields.into_iter());
                let v = visitor.visit_map(&mut map)?;
                map.end()?;
                Ok(v)
            }
        }
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self {
            Value::Number(s) => match s.parse::<f32>() {
                Ok(f) => visitor.visit_f32(f),
                Err(_) => Err(de::Error::invalid_type(
                    de::Unexpected::Other(&s),
                    &"an f32",
                )),
            },
            other => other.deserialize_any(visitor),
        }
    }

    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self {
            Value::Number(s) => match s.parse::<f64>() {
                Ok(f) => visitor.visit_f64(f),
                Err(_) => Err(de::Error::invalid_type(
                    de::Unexpected::Other(&s),
                    &"an f64",
                )),
            },
            other => other.deserialize_any(visitor),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self {
            Value::Null => visitor.visit_none(),
            other => visitor.visit_some(other),
        }
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        match self {
            Value::String(s) => visitor.visit_enum(s.into_deserializer()),
            other => Err(de::Error::invalid_type(
                other.unexpected(),
                &"a unit variant name",
            )),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 char str string bytes byte_buf unit
        unit_struct newtype_struct seq tuple tuple_struct map struct identifier ignored_any
    }
}

/// Parses a knowledge base from JSON text.
pub(super) fn read_kb(text: &str) -> Result<KnowledgeBase, KbJsonError> {
    let v = parse(text)?;
    KnowledgeBase::deserialize(v).map_err(|e| KbJsonError::Invalid(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_json_values() {
        assert_eq!(parse(" null ").unwrap(), Value::Null);
        assert_eq!(
            parse(r#"[true, false, -1.5e3, "a\"\u00e9\ud83d\ude00"]"#).unwrap(),
            Value::Array(vec![
                Value::Bool(true),
                Value::Bool(false),
                Value::Number("-1.5e3".into()),
                Value::String("a\"\u{e9}\u{1F600}".into()),
            ])
        );
        assert_eq!(
            parse(r#"{"k": {}, "l": []}"#).unwrap(),
            Value::Object(vec![
                ("k".into(), Value::Object(vec![])),
                ("l".into(), Value::Array(vec![])),
            ])
        );
    }

    #[test]
    fn syntax_errors_say_where() {
        let e = parse("{\n  \"rules\": [,]\n}").unwrap_err();
        assert_eq!(
            e,
            KbJsonError::Syntax {
                line: 2,
                column: 13,
                message: "expected a JSON value".into()
            }
        );
        for bad in [
            "",
            "[",
            "{\"a\" 1}",
            "\"abc",
            "[1,]",
            "1 2",
            "nul",
            "[1e]",
            "\"\\q\"",
            "\"\\ud800\"",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
        let deep = "[".repeat(1000);
        assert!(parse(&deep).is_err());
    }
}
