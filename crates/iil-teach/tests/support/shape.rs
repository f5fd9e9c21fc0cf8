//! How a documented example and a real record of the same kind compare: the same fields at
//! every level, JSON types, array lengths and enum strings; free values may differ.

use serde_json::Value;

/// Where `example` differs in shape from `real`: field names, JSON types (integer and
/// fractional numbers told apart), array lengths and enum strings (but the fields named in
/// `free`, and strings that both hold numbers); `at` is the path so far.
pub fn differences(example: &Value, real: &Value, free: &[&str], at: &str, out: &mut Vec<String>) {
    match (example, real) {
        (Value::Object(e), Value::Object(r)) => {
            let (ek, rk): (Vec<_>, Vec<_>) = (e.keys().collect(), r.keys().collect());
            if ek != rk {
                out.push(format!("{at}: fields {ek:?}, the log has {rk:?}"));
            }
            for (key, value) in e {
                if let Some(other) = r.get(key) {
                    differences(value, other, free, &format!("{at}/{key}"), out);
                }
            }
        }
        (Value::Array(e), Value::Array(r)) => {
            if e.len() != r.len() {
                out.push(format!(
                    "{at}: {} elements, the log has {}",
                    e.len(),
                    r.len()
                ));
            }
            for (i, (e, r)) in e.iter().zip(r).enumerate() {
                differences(e, r, free, &format!("{at}/{i}"), out);
            }
        }
        (Value::String(e), Value::String(r)) => {
            let free = free.iter().any(|f| at.ends_with(&format!("/{f}")));
            let numbers = e.parse::<f64>().is_ok() && r.parse::<f64>().is_ok();
            if !free && !numbers && e != r {
                out.push(format!("{at}: {e:?}, the log has {r:?}"));
            }
        }
        _ if json_type(example) != json_type(real) => out.push(format!(
            "{at}: {} {example}, the log has {} {real}",
            json_type(example),
            json_type(real)
        )),
        _ => {}
    }
}

/// The JSON type of `v`, an integer told apart from a fractional number (as serde writes an
/// integer and a float field).
pub fn json_type(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "boolean",
        Value::Number(n) if n.is_f64() => "fractional number",
        Value::Number(_) => "integer",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    }
}
