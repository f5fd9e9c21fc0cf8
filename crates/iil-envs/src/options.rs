//! Env options: a JSON object at construction (`make`) and, per episode, at `reset`.

use serde::{Serialize, de::DeserializeOwned};

use crate::EnvError;

/// Options as a JSON object, e.g. `{"goal": [0.1, 0.1], "hide_goal": true}`.
pub type Options = serde_json::Map<String, serde_json::Value>;

/// `base` with the keys of `overrides` replaced. `T` should deny unknown fields, so a
/// misspelt key is an error naming it (and the env).
pub fn merge_options<T: Serialize + DeserializeOwned>(
    env: &str,
    base: &T,
    overrides: &Options,
) -> Result<T, EnvError> {
    let bad = |message: String| EnvError::BadOption {
        env: env.to_string(),
        message,
    };
    let mut merged = match serde_json::to_value(base).map_err(|e| bad(e.to_string()))? {
        serde_json::Value::Object(map) => map,
        _ => return Err(bad("options must be a JSON object".into())),
    };
    for (key, value) in overrides {
        merged.insert(key.clone(), value.clone());
    }
    serde_json::from_value(serde_json::Value::Object(merged)).map_err(|e| bad(e.to_string()))
}

/// Options of `T`'s defaults overridden by `options` (for `make`).
pub fn parse_options<T: Serialize + DeserializeOwned + Default>(
    env: &str,
    options: &Options,
) -> Result<T, EnvError> {
    merge_options(env, &T::default(), options)
}

/// The options in force for one episode: `base`, or `base` overridden by the reset options.
pub fn episode_options<T: Serialize + DeserializeOwned + Clone>(
    env: &str,
    base: &T,
    overrides: Option<&Options>,
) -> Result<T, EnvError> {
    match overrides {
        Some(o) if !o.is_empty() => merge_options(env, base, o),
        _ => Ok(base.clone()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Default, Serialize, serde::Deserialize, Debug, PartialEq)]
    #[serde(deny_unknown_fields, default)]
    struct Demo {
        width: f32,
        hidden: bool,
    }

    #[test]
    fn unknown_key_is_an_error_naming_env_and_key() {
        let o: Options = serde_json::from_str(r#"{"widht": 1.0}"#).unwrap();
        let e = parse_options::<Demo>("Demo-v0", &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("Demo-v0") && e.contains("widht"), "{e}");
    }

    #[test]
    fn overrides_replace_only_their_keys() {
        let base = Demo {
            width: 2.0,
            hidden: true,
        };
        let o: Options = serde_json::from_str(r#"{"width": 3.0}"#).unwrap();
        assert_eq!(
            merge_options("D", &base, &o).unwrap(),
            Demo {
                width: 3.0,
                hidden: true
            }
        );
        assert_eq!(episode_options("D", &base, None).unwrap(), base);
    }

    #[test]
    fn wrong_type_is_an_error() {
        let o: Options = serde_json::from_str(r#"{"hidden": 3}"#).unwrap();
        let e = parse_options::<Demo>("Demo-v0", &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("Demo-v0") && e.contains("invalid type"), "{e}");
    }
}
