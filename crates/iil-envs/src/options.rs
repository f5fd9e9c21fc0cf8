//! Env options: a JSON object at construction (`make`, `spec`) and, per episode, at `reset`,
//! parsed into the env's typed options struct (serde, unknown keys denied, every key defaulted).
//! The struct's fields are also the option schema of the id ([`EnvOption`]).

use schemars::JsonSchema;
use serde::{Serialize, de::DeserializeOwned};

use crate::EnvError;

/// Options as a JSON object, e.g. `{"goal": [0.1, 0.1], "hide_goal": true}`.
pub type Options = serde_json::Map<String, serde_json::Value>;

/// One option an env id accepts, read from its typed options struct.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnvOption {
    /// The key.
    pub name: String,
    /// Its value when it is not given (the id's default).
    pub default: serde_json::Value,
    /// The JSON Schema of its values: type, bounds, and the field's documentation as
    /// `description`.
    pub schema: serde_json::Value,
}

/// The options of `T` with the defaults `defaults`, by name.
pub(crate) fn option_schema<T: Serialize + JsonSchema>(defaults: &T) -> Vec<EnvOption> {
    let mut defaults = match serde_json::to_string(defaults).map(|s| serde_json::from_str(&s)) {
        Ok(Ok(serde_json::Value::Object(map))) => map,
        _ => Options::new(),
    };
    properties::<T>()
        .into_iter()
        .map(|(name, mut schema)| {
            if let Some(fields) = schema.as_object_mut() {
                // The struct's `Default`, which a variant of the id may not keep.
                fields.remove("default");
            }
            EnvOption {
                default: defaults.remove(&name).unwrap_or_default(),
                name,
                schema,
            }
        })
        .collect()
}

/// The JSON Schema of each field of `T`, by name (subschemas inlined).
fn properties<T: JsonSchema>() -> Options {
    let generator = schemars::generate::SchemaSettings::draft2020_12()
        .with(|s| s.inline_subschemas = true)
        .into_generator();
    match generator.into_root_schema_for::<T>().get("properties") {
        Some(serde_json::Value::Object(map)) => map.clone(),
        _ => Options::new(),
    }
}

/// `base` with the keys of `overrides` replaced. An unknown key or a value of the wrong type is
/// an error naming the env, the key and the value, and listing the keys `T` has.
pub(crate) fn merge_options<T: Serialize + DeserializeOwned + JsonSchema>(
    env: &str,
    base: &T,
    overrides: &Options,
    also: &[&str],
) -> Result<T, EnvError> {
    let mut merged = match serde_json::to_value(base) {
        Ok(serde_json::Value::Object(map)) => map,
        _ => {
            return Err(EnvError::BadOption {
                env: env.to_string(),
                message: "options must be a JSON object".into(),
            });
        }
    };
    for (key, value) in overrides {
        merged.insert(key.clone(), value.clone());
    }
    serde_json::from_value(serde_json::Value::Object(merged))
        .map_err(|e| bad_options::<T>(env, overrides, also, e))
}

/// The error of `overrides` that do not parse as `T`: the first key `T` does not have or whose
/// value does not parse on its own, and the keys `T` has with the keys `also` taken beside them.
fn bad_options<T: DeserializeOwned + JsonSchema>(
    env: &str,
    overrides: &Options,
    also: &[&str],
    error: serde_json::Error,
) -> EnvError {
    let keys = properties::<T>();
    let alone = |key: &String, value: &serde_json::Value| {
        let one = Options::from_iter([(key.clone(), value.clone())]);
        serde_json::from_value::<T>(serde_json::Value::Object(one)).is_ok()
    };
    let culprit = overrides
        .iter()
        .find(|(k, v)| !keys.contains_key(*k) || !alone(k, v));
    let what = match culprit {
        Some((key, value)) => match keys.get(key) {
            None => format!("unknown key `{key}`"),
            Some(schema) => format!("`{key}` = {value} is not {}", describe(schema)),
        },
        None => error.to_string(),
    };
    let mut names: Vec<&str> = keys
        .keys()
        .map(String::as_str)
        .chain(also.iter().copied())
        .collect();
    names.sort_unstable();
    EnvError::BadOption {
        env: env.to_string(),
        message: format!("{what} (its options: {})", names.join(", ")),
    }
}

/// What values the JSON Schema `schema` of an option allows, in words: "a number", "one of
/// "image", "vector"", "a list of 2 numbers or null".
fn describe(schema: &serde_json::Value) -> String {
    if let Some(serde_json::Value::Array(variants)) = schema.get("oneOf") {
        let values: Vec<String> = variants
            .iter()
            .filter_map(|v| v.get("const"))
            .map(|c| c.to_string())
            .collect();
        return format!("one of {}", values.join(", "));
    }
    let types: Vec<&str> = match schema.get("type") {
        Some(serde_json::Value::String(t)) => vec![t.as_str()],
        Some(serde_json::Value::Array(ts)) => ts.iter().filter_map(|t| t.as_str()).collect(),
        _ => return format!("a value of the schema {schema}"),
    };
    let one = |t: &str| match t {
        "array" => {
            let count = match (schema.get("minItems"), schema.get("maxItems")) {
                (Some(min), Some(max)) if min == max => format!("{min} "),
                _ => String::new(),
            };
            let items = schema.get("items").map_or("values".into(), describe);
            let item = items.trim_start_matches("an ").trim_start_matches("a ");
            format!("a list of {count}{item}s")
        }
        "integer" if schema.get("minimum") == Some(&0.into()) => "an integer ≥ 0".into(),
        "integer" => "an integer".into(),
        "boolean" => "true or false".into(),
        "null" => "null".into(),
        other => format!("a {other}"),
    };
    types.into_iter().map(one).collect::<Vec<_>>().join(" or ")
}

/// The options in force for one episode: `base`, or `base` overridden by the reset options.
pub(crate) fn episode_options<T: Serialize + DeserializeOwned + JsonSchema + Clone>(
    env: &str,
    base: &T,
    overrides: Option<&Options>,
) -> Result<T, EnvError> {
    match overrides {
        Some(o) if !o.is_empty() => merge_options(env, base, o, &[]),
        _ => Ok(base.clone()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Demo options.
    #[derive(Clone, Default, Serialize, serde::Deserialize, JsonSchema, Debug, PartialEq)]
    #[serde(deny_unknown_fields, default)]
    struct Demo {
        /// How wide.
        width: f32,
        hidden: bool,
        start: Option<[f64; 2]>,
    }

    fn options(json: &str) -> Options {
        serde_json::from_str(json).unwrap()
    }

    fn error(json: &str) -> String {
        merge_options("Demo-v0", &Demo::default(), &options(json), &[])
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn an_unknown_key_is_an_error_naming_env_key_and_the_options() {
        assert_eq!(
            error(r#"{"hidden": true, "widht": 1.0}"#),
            "Demo-v0: bad option: unknown key `widht` (its options: hidden, start, width)"
        );
    }

    #[test]
    fn a_wrong_value_is_an_error_naming_key_value_and_what_it_takes() {
        assert_eq!(
            error(r#"{"width": 2.0, "hidden": 3}"#),
            "Demo-v0: bad option: `hidden` = 3 is not true or false \
             (its options: hidden, start, width)"
        );
        let e = error(r#"{"start": [1.0]}"#);
        assert!(
            e.contains("`start` = [1.0] is not a list of 2 numbers or null"),
            "{e}"
        );
        let e = error(r#"{"width": "wide"}"#);
        assert!(e.contains(r#"`width` = "wide" is not a number"#), "{e}");
    }

    #[test]
    fn overrides_replace_only_their_keys() {
        let base = Demo {
            width: 2.0,
            hidden: true,
            start: None,
        };
        assert_eq!(
            merge_options("D", &base, &options(r#"{"width": 3.0}"#), &[]).unwrap(),
            Demo { width: 3.0, ..base }
        );
        assert_eq!(episode_options("D", &base, None).unwrap(), base);
    }

    #[test]
    fn the_schema_is_the_structs_fields_with_the_given_defaults() {
        let defaults = Demo {
            width: 0.05,
            hidden: false,
            start: Some([0.1, 0.2]),
        };
        let schema = option_schema(&defaults);
        let names: Vec<&str> = schema.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["hidden", "start", "width"]);
        let width = &schema[2];
        assert_eq!(width.default, serde_json::json!(0.05));
        assert_eq!(width.schema["type"], "number");
        assert_eq!(width.schema["description"], "How wide.");
        assert_eq!(schema[1].default, serde_json::json!([0.1, 0.2]));
        assert_eq!(
            schema[1].schema["type"],
            serde_json::json!(["array", "null"])
        );
    }
}
