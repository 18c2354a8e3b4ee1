//! Values of modulation parameters and stimuli: JSON-like data plus opaque host objects.

use std::any::Any;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Arc;

/// A parameter or stimulus value.
///
/// Plain data is kept in a form the trace can print; anything else (a numpy array, a Python
/// object) travels as `Opaque` and is shown in the trace only by its type name.
#[derive(Clone, Debug)]
pub enum Value {
    Null,
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(Arc<str>),
    List(Arc<[Value]>),
    Map(Arc<BTreeMap<String, Value>>),
    /// A numeric array published by a Rust schema (sonar ranges, echo points); shared, not
    /// copied, between the schemas that read it.
    Array(Arc<FloatArray>),
    Opaque(Opaque),
}

/// A row-major array of floats: `shape` `[n]` or `[rows, columns]`.
#[derive(Clone, Debug)]
pub struct FloatArray {
    pub shape: Vec<usize>,
    pub data: Vec<f64>,
}

impl FloatArray {
    /// A one-dimensional array.
    pub fn vector(data: Vec<f64>) -> FloatArray {
        FloatArray {
            shape: vec![data.len()],
            data,
        }
    }

    /// `rows` rows of `columns` values each; `None` unless `data` has exactly that many.
    pub fn matrix(rows: usize, columns: usize, data: Vec<f64>) -> Option<FloatArray> {
        (rows * columns == data.len()).then(|| FloatArray {
            shape: vec![rows, columns],
            data,
        })
    }

    /// The rows of a matrix (a vector is one row).
    pub fn rows(&self) -> std::slice::Chunks<'_, f64> {
        let columns = self.shape.get(1).copied().unwrap_or(self.data.len());
        self.data.chunks(columns.max(1))
    }
}

/// A host object carried without interpretation; equal only to itself.
#[derive(Clone)]
pub struct Opaque {
    pub type_name: Arc<str>,
    pub object: Arc<dyn Any + Send + Sync>,
}

impl std::fmt::Debug for Opaque {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "<{}>", self.type_name)
    }
}

impl PartialEq for Value {
    fn eq(&self, other: &Value) -> bool {
        use Value::*;
        match (self, other) {
            (Null, Null) => true,
            (Bool(a), Bool(b)) => a == b,
            (Int(a), Int(b)) => a == b,
            (Float(a), Float(b)) => a.to_bits() == b.to_bits(),
            (Str(a), Str(b)) => a == b,
            (List(a), List(b)) => a == b,
            (Map(a), Map(b)) => a == b,
            (Array(a), Array(b)) => {
                a.shape == b.shape
                    && a.data.len() == b.data.len()
                    && a.data
                        .iter()
                        .zip(&b.data)
                        .all(|(x, y)| x.to_bits() == y.to_bits())
            }
            (Opaque(a), Opaque(b)) => Arc::ptr_eq(&a.object, &b.object),
            _ => false,
        }
    }
}

impl Value {
    /// The value as a number, if it is one.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(x) => Some(*x),
            _ => None,
        }
    }

    /// Whether the trace can show this value in full (no opaque part).
    pub fn is_plain(&self) -> bool {
        match self {
            Value::Opaque(_) => false,
            Value::List(items) => items.iter().all(Value::is_plain),
            Value::Map(map) => map.values().all(Value::is_plain),
            _ => true,
        }
    }

    /// The value as the trace keeps it: opaque parts become their type name, so the trace never
    /// holds (nor drops) a host object.
    pub fn for_trace(&self) -> Value {
        match self {
            Value::Opaque(o) => Value::Str(format!("<{}>", o.type_name).into()),
            Value::List(items) if !self.is_plain() => {
                Value::List(items.iter().map(Value::for_trace).collect())
            }
            Value::Map(map) if !self.is_plain() => Value::Map(Arc::new(
                map.iter()
                    .map(|(k, v)| (k.clone(), v.for_trace()))
                    .collect(),
            )),
            plain => plain.clone(),
        }
    }

    /// Appends this value as JSON. Non-finite floats become `null`, opaque values a string.
    pub fn write_json(&self, out: &mut String) {
        match self {
            Value::Null => out.push_str("null"),
            Value::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
            Value::Int(i) => {
                let _ = write!(out, "{i}");
            }
            Value::Float(x) if x.is_finite() => {
                let _ = write!(out, "{x:?}");
            }
            Value::Float(_) => out.push_str("null"),
            Value::Str(s) => write_json_str(out, s),
            Value::List(items) => {
                out.push('[');
                for (i, item) in items.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    item.write_json(out);
                }
                out.push(']');
            }
            Value::Map(map) => {
                out.push('{');
                for (i, (k, v)) in map.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    write_json_str(out, k);
                    out.push(':');
                    v.write_json(out);
                }
                out.push('}');
            }
            Value::Array(a) if a.shape.len() == 2 => {
                out.push('[');
                for (i, row) in a.rows().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    Value::write_floats(out, row);
                }
                out.push(']');
            }
            Value::Array(a) => Value::write_floats(out, &a.data),
            Value::Opaque(o) => write_json_str(out, &format!("<{}>", o.type_name)),
        }
    }

    fn write_floats(out: &mut String, values: &[f64]) {
        out.push('[');
        for (i, x) in values.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            Value::Float(*x).write_json(out);
        }
        out.push(']');
    }
}

impl From<f64> for Value {
    fn from(x: f64) -> Value {
        Value::Float(x)
    }
}

impl From<i64> for Value {
    fn from(i: i64) -> Value {
        Value::Int(i)
    }
}

impl From<bool> for Value {
    fn from(b: bool) -> Value {
        Value::Bool(b)
    }
}

impl From<&str> for Value {
    fn from(s: &str) -> Value {
        Value::Str(s.into())
    }
}

/// Appends `s` as a JSON string literal.
pub fn write_json_str(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;

    fn json(v: &Value) -> String {
        let mut s = String::new();
        v.write_json(&mut s);
        s
    }

    #[test]
    fn json_of_nested_values() {
        let mut map = BTreeMap::new();
        map.insert(
            "target".to_string(),
            Value::List(vec![1.5.into(), Value::Int(-2)].into()),
        );
        map.insert("name".to_string(), Value::from("a\"b\n"));
        map.insert("bad".to_string(), Value::Float(f64::NAN));
        assert_eq!(
            json(&Value::Map(Arc::new(map))),
            r#"{"bad":null,"name":"a\"b\n","target":[1.5,-2]}"#
        );
    }

    #[test]
    fn opaque_values_compare_by_identity() {
        let obj: Arc<dyn Any + Send + Sync> = Arc::new(5u8);
        let a = Value::Opaque(Opaque {
            type_name: "ndarray".into(),
            object: obj.clone(),
        });
        let b = Value::Opaque(Opaque {
            type_name: "ndarray".into(),
            object: obj,
        });
        let c = Value::Opaque(Opaque {
            type_name: "ndarray".into(),
            object: Arc::new(5u8),
        });
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(!a.is_plain());
        assert_eq!(json(&a), "\"<ndarray>\"");
    }
}
