//! How a message of each channel becomes a row of its table ([`tables`](super::tables)): the
//! serde visitors that push a JSON object's fields straight into the table's columns, and
//! the shapes of the channels whose rows are not their fields as they are.

use std::{borrow::Cow, fmt};

use serde::de::{
    self, Deserialize, DeserializeSeed, Deserializer, Error as _, IgnoredAny, MapAccess, Visitor,
};
use serde_json::{Map, Value};

use super::Topic;
use super::base64_decode;
use super::columns::{Image, Push, seed_by_visiting};
use super::tables::TableBuilder;

/// Decodes one message's fields into the row `table` is filling, in `topic`'s shape.
pub(super) fn decode(
    table: &mut TableBuilder,
    topic: Topic,
    sequence: u32,
    data: &[u8],
) -> Result<(), String> {
    // One UTF-8 check of the whole message, not one per string.
    let text = std::str::from_utf8(data).map_err(|e| format!("it is not UTF-8: {e}"))?;
    let mut json = serde_json::Deserializer::from_str(text);
    match topic {
        Topic::Transition => Row::<Transition>::new(table).deserialize(&mut json),
        Topic::Episode | Topic::Evaluation => Row::<Plain>::new(table).deserialize(&mut json),
        Topic::Feedback | Topic::Camera => Map::deserialize(&mut json).and_then(|object| {
            let shaped = match topic {
                Topic::Feedback => feedback_row(table, object),
                _ => camera_row(table, object, sequence),
            };
            shaped.map_err(serde_json::Error::custom)
        }),
    }
    .and_then(|()| json.end())
    .map_err(|e| e.to_string())
}

/// The event's fields and its signal's (which win), as `{**event, **signal}`.
fn feedback_row(table: &mut TableBuilder, mut event: Map<String, Value>) -> Result<(), String> {
    let Some(Value::Object(signal)) = event.remove("signal") else {
        return Err("its signal is missing or not an object".into());
    };
    let event = event.iter().filter(|(k, _)| !signal.contains_key(*k));
    for (key, value) in event.chain(&signal) {
        if key != "log_time" {
            table
                .column(key)?
                .push_from(value)
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// A `foxglove.RawImage`'s size and encoding, and its pixels as an image.
fn camera_row(
    table: &mut TableBuilder,
    image: Map<String, Value>,
    sequence: u32,
) -> Result<(), String> {
    let field = |key: &str| image.get(key).ok_or(format!("it has no {key}"));
    let size = |key: &str| {
        field(key)?
            .as_u64()
            .map(|n| n as usize)
            .ok_or(format!("its {key} is not a size"))
    };
    let text = field("data")?.as_str().ok_or("its data is not a string")?;
    let pixels = base64_decode(text)?;
    let (width, height) = (size("width")?, size("height")?);
    let channels = size("step")? / width.max(1);
    let shape = if pixels.is_empty() {
        vec![0]
    } else if width
        .checked_mul(height)
        .and_then(|n| n.checked_mul(channels))
        == Some(pixels.len())
    {
        vec![height, width, channels]
    } else {
        return Err(format!(
            "{} bytes of pixels are not {height} × {width} × {channels}",
            pixels.len()
        ));
    };
    table.column("sequence")?.push_int(sequence.into());
    for key in ["width", "height", "encoding"] {
        table
            .column(key)?
            .push_from(field(key)?)
            .map_err(|e| e.to_string())?;
    }
    table.column("image")?.push_image(Image { pixels, shape });
    Ok(())
}

/// The fields of the applied feedback a transition row shows, and their columns.
const FEEDBACK_FIELDS: [(&str, &str); 4] = [
    ("kind", "feedback_kind"),
    ("source", "feedback_source"),
    ("h", "feedback_h"),
    ("action", "feedback_action"),
];

/// A row's shape: what a field of the message's JSON object becomes.
trait Shape {
    /// Decodes the value of `key` into the row; false for a field the shape leaves to the
    /// columns as it is.
    fn field<'de, A: MapAccess<'de>>(
        table: &mut TableBuilder,
        key: &str,
        map: &mut A,
    ) -> Result<bool, A::Error>;

    /// Fields the row must have had (checked when it ends).
    const REQUIRED: &'static [&'static str];
}

/// The episode and evaluation summaries: every field as it is.
struct Plain;

impl Shape for Plain {
    fn field<'de, A: MapAccess<'de>>(
        _: &mut TableBuilder,
        key: &str,
        map: &mut A,
    ) -> Result<bool, A::Error> {
        let own = key == "log_time";
        if own {
            map.next_value::<IgnoredAny>()?;
        }
        Ok(own)
    }

    const REQUIRED: &'static [&'static str] = &[];
}

/// A transition: `feedback` and `info` split into columns.
struct Transition;

impl Shape for Transition {
    fn field<'de, A: MapAccess<'de>>(
        table: &mut TableBuilder,
        key: &str,
        map: &mut A,
    ) -> Result<bool, A::Error> {
        match key {
            "feedback" => map.next_value_seed(Feedback(table))?,
            "info" => map.next_value_seed(Info(table))?,
            // The columns the row makes itself: the JSON's own would be overwritten.
            key if key == "log_time" || FEEDBACK_FIELDS.iter().any(|(_, c)| *c == key) => {
                map.next_value::<IgnoredAny>()?;
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    const REQUIRED: &'static [&'static str] = &["feedback", "info"];
}

/// Decodes one message's JSON object into a row of shape `S`.
struct Row<'a, S> {
    table: &'a mut TableBuilder,
    shape: std::marker::PhantomData<S>,
}

impl<'a, S> Row<'a, S> {
    fn new(table: &'a mut TableBuilder) -> Self {
        Row {
            table,
            shape: std::marker::PhantomData,
        }
    }
}

impl<'de, S: Shape> DeserializeSeed<'de> for Row<'_, S> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_map(self)
    }
}

impl<'de, S: Shape> Visitor<'de> for Row<'_, S> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON object")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let table = self.table;
        let mut required = vec![false; S::REQUIRED.len()];
        while let Some(Key(key)) = map.next_key()? {
            if let Some(i) = S::REQUIRED.iter().position(|r| *r == key) {
                required[i] = true;
            }
            if !S::field(table, &key, &mut map)? {
                let cells = table.column(&key).map_err(A::Error::custom)?;
                map.next_value_seed(Push(cells))?;
            }
        }
        match S::REQUIRED.iter().zip(required).find(|(_, seen)| !seen) {
            Some((missing, _)) => Err(A::Error::custom(format!("it has no {missing}"))),
            None => Ok(()),
        }
    }
}

/// A transition's applied feedback (null, or an object) as its `feedback_<field>` columns.
struct Feedback<'a>(&'a mut TableBuilder);

impl Feedback<'_> {
    fn nulls_but(self, given: [bool; 4]) -> Result<(), String> {
        for ((_, column), given) in FEEDBACK_FIELDS.into_iter().zip(given) {
            if !given {
                self.0.column(column)?.push_null();
            }
        }
        Ok(())
    }
}

seed_by_visiting!(Feedback, deserialize_any);

impl<'de> Visitor<'de> for Feedback<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("null or a feedback object")
    }

    fn visit_unit<E: de::Error>(self) -> Result<(), E> {
        self.nulls_but([false; 4]).map_err(E::custom)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut given = [false; 4];
        while let Some(Key(key)) = map.next_key()? {
            let Some(i) = FEEDBACK_FIELDS.iter().position(|(f, _)| *f == key) else {
                map.next_value::<IgnoredAny>()?;
                continue;
            };
            given[i] = true;
            let cells = self
                .0
                .column(FEEDBACK_FIELDS[i].1)
                .map_err(A::Error::custom)?;
            map.next_value_seed(Push(cells))?;
        }
        self.nulls_but(given).map_err(A::Error::custom)
    }
}

/// A transition's `info` object as one float column per key, `info.<key>`.
struct Info<'a>(&'a mut TableBuilder);

seed_by_visiting!(Info, deserialize_map);

impl<'de> Visitor<'de> for Info<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an object of numbers")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(Key(key)) = map.next_key()? {
            let value = match map.next_value()? {
                Value::Number(n) => n.as_f64(),
                Value::Bool(b) => Some(f64::from(u8::from(b))),
                _ => None,
            };
            let value =
                value.ok_or_else(|| A::Error::custom(format!("info.{key} is not a number")))?;
            let cells = self
                .0
                .column(&format!("info.{key}"))
                .map_err(A::Error::custom)?;
            cells.push_float(value);
        }
        Ok(())
    }
}

/// True if the transition `data` is an episode's first (its `step` is 0), read no further
/// than that field; one without a step (or whose JSON breaks before it) is decoded whole,
/// which reports a broken one.
pub(super) fn starts_episode(data: &[u8]) -> bool {
    let mut step = None;
    // The probe stops the parser at the step with an error: the rest is not read.
    let _ = StepProbe(&mut step).deserialize(&mut serde_json::Deserializer::from_slice(data));
    step.is_none_or(|s| s == 0.0)
}

/// Reads a JSON object's fields up to `step`, which it notes.
struct StepProbe<'a>(&'a mut Option<f64>);

seed_by_visiting!(StepProbe, deserialize_map);

impl<'de> Visitor<'de> for StepProbe<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON object")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(Key(key)) = map.next_key()? {
            if key == "step" {
                let step: Value = map.next_value()?;
                *self.0 = Some(step.as_f64().unwrap_or(f64::NAN));
                return Err(A::Error::custom("stopped at the step"));
            }
            map.next_value::<IgnoredAny>()?;
        }
        Ok(())
    }
}

/// An object's key, borrowed from the message where it has no escapes.
struct Key<'de>(Cow<'de, str>);

impl<'de> Deserialize<'de> for Key<'de> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct KeyVisitor;
        impl<'de> Visitor<'de> for KeyVisitor {
            type Value = Key<'de>;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a key")
            }

            fn visit_borrowed_str<E>(self, s: &'de str) -> Result<Key<'de>, E> {
                Ok(Key(Cow::Borrowed(s)))
            }

            fn visit_str<E>(self, s: &str) -> Result<Key<'de>, E> {
                Ok(Key(Cow::Owned(s.to_owned())))
            }
        }
        deserializer.deserialize_str(KeyVisitor)
    }
}
