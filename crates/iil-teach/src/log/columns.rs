//! JSON values gathered into columns, one value per row, typed the way a table library types
//! them: a column holding only integers is integers, only numbers, nulls and gaps (but not
//! nulls alone) floats with NaN in the gaps, only booleans booleans; any other column keeps
//! each value as it was ([`Cells`]). This is how pandas types a frame built from the decoded
//! JSON records, so the Python reader hands numeric columns over as arrays and builds objects
//! only for the rest.
//!
//! A column is built as a stream: a one-byte tag per value, and an eight-byte word for the
//! values that carry one (a number, a string's index, a list's length), a list's items in a
//! child stream. Rows are read back in order, so nothing is indexed.

use serde::de::{Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::Value;
use std::{collections::HashMap, fmt};

/// What one value of a column is; its payload, if any, is the next word (or child, or side
/// value) of its stream.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[repr(u8)]
enum Tag {
    /// The row has no such field (a key its JSON object lacks).
    Missing,
    Null,
    False,
    True,
    /// Word: the i64's bits.
    Int,
    /// Word: the f64's bits.
    Float,
    /// Word: the index of the string in the stream's strings.
    Str,
    /// Word: the number of items, which follow in the child stream.
    List,
    /// The next side value: a JSON object, or an integer outside i64.
    Json,
    /// The next image.
    Image,
}

const TAGS: usize = Tag::Image as usize + 1;

/// An image's pixels and their array shape (`[height, width, channels]`, or `[n]` for pixels
/// that do not fill one).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// The bytes, row by row.
    pub pixels: Vec<u8>,
    /// The array's shape.
    pub shape: Vec<usize>,
}

/// One value of [`Cells`], as its reader gives it.
#[derive(Debug, PartialEq)]
pub enum Cell<'a> {
    /// The row lacks the field.
    Missing,
    /// JSON's null.
    Null,
    /// A boolean.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A number with a fraction or exponent.
    Float(f64),
    /// A string.
    Str(&'a str),
    /// A list of this many values: the next ones [`CellReader::items`] gives.
    List(usize),
    /// A JSON object (or an integer outside i64), as it was.
    Json(&'a Value),
    /// Decoded pixels (a camera image).
    Image(&'a Image),
}

/// A stream of values of any kind (see the module doc).
#[derive(Debug, Default)]
pub struct Cells {
    tags: Vec<Tag>,
    words: Vec<u64>,
    /// Distinct strings in order of appearance; a column has few (a run's name, a phase).
    strings: Vec<String>,
    string_index: HashMap<String, u64>,
    /// The items of this stream's lists.
    items: Option<Box<Cells>>,
    json: Vec<Value>,
    images: Vec<Image>,
    /// Values per tag.
    counts: [usize; TAGS],
}

impl Cells {
    /// Values in the stream (lists count one, their items none).
    pub fn len(&self) -> usize {
        self.tags.len()
    }

    /// True if the stream holds no value.
    pub fn is_empty(&self) -> bool {
        self.tags.is_empty()
    }

    fn tag(&mut self, tag: Tag) {
        self.tags.push(tag);
        self.counts[tag as usize] += 1;
    }

    fn word(&mut self, tag: Tag, word: u64) {
        self.tag(tag);
        self.words.push(word);
    }

    /// A gap: the row lacks the field.
    pub fn push_missing(&mut self) {
        self.tag(Tag::Missing);
    }

    /// JSON's null.
    pub fn push_null(&mut self) {
        self.tag(Tag::Null);
    }

    /// A boolean.
    pub fn push_bool(&mut self, b: bool) {
        self.tag(if b { Tag::True } else { Tag::False });
    }

    /// An integer.
    pub fn push_int(&mut self, i: i64) {
        self.word(Tag::Int, i as u64);
    }

    /// An integer that may not fit i64 (kept whole then, as JSON).
    pub fn push_u64(&mut self, u: u64) {
        match i64::try_from(u) {
            Ok(i) => self.push_int(i),
            Err(_) => self.push_json(u.into()),
        }
    }

    /// A number with a fraction or exponent.
    pub fn push_float(&mut self, f: f64) {
        self.word(Tag::Float, f.to_bits());
    }

    /// A string (stored once per distinct string).
    pub fn push_str(&mut self, s: &str) {
        // Rows repeat the string of the row before (a run's name): no lookup for those.
        let index = match self.strings.last() {
            Some(last) if last == s => self.strings.len() as u64 - 1,
            _ => match self.string_index.get(s) {
                Some(&i) => i,
                None => {
                    let i = self.strings.len() as u64;
                    self.strings.push(s.to_owned());
                    self.string_index.insert(s.to_owned(), i);
                    i
                }
            },
        };
        self.word(Tag::Str, index);
    }

    /// A JSON value kept whole.
    pub fn push_json(&mut self, value: Value) {
        self.tag(Tag::Json);
        self.json.push(value);
    }

    /// Decoded pixels.
    pub fn push_image(&mut self, image: Image) {
        self.tag(Tag::Image);
        self.images.push(image);
    }

    /// Pushes a list whose items `fill` pushes into the child stream it is given.
    pub fn push_list<E>(
        &mut self,
        fill: impl FnOnce(&mut Cells) -> Result<(), E>,
    ) -> Result<(), E> {
        let items = self.items.get_or_insert_default();
        let before = items.len();
        fill(items)?;
        let n = items.len() - before;
        self.word(Tag::List, n as u64);
        Ok(())
    }

    /// Pushes the JSON value `deserializer` holds, without building it first (objects are
    /// kept whole, as [`Cell::Json`]).
    pub fn push_from<'de, D: Deserializer<'de>>(
        &mut self,
        deserializer: D,
    ) -> Result<(), D::Error> {
        deserializer.deserialize_any(Push(self))
    }

    /// The values in order.
    pub fn reader(&self) -> CellReader<'_> {
        CellReader {
            cells: self,
            at: [0; 4],
            items: self.items.as_deref().map(|c| Box::new(c.reader())),
        }
    }

    /// The column these values make (see the module doc).
    pub fn into_column(self) -> Column {
        let n = self.len();
        let count = |tags: &[Tag]| tags.iter().map(|&t| self.counts[t as usize]).sum::<usize>();
        let ints = count(&[Tag::Int]);
        let numbers = ints + count(&[Tag::Float]);
        let nulls = count(&[Tag::Null]);
        let gaps = nulls + count(&[Tag::Missing]);
        let bools = count(&[Tag::False, Tag::True]);
        if n > 0 && ints == n {
            Column::Int(self.words.into_iter().map(|w| w as i64).collect())
        } else if n > 0 && numbers + gaps == n && nulls < n {
            // Gaps alone are floats too (all NaN), unless every one is a null: pandas keeps
            // a column of None as objects.
            let mut words = self.words.into_iter();
            let floats = self.tags.iter().map(|tag| match tag {
                Tag::Int => words.next().map_or(f64::NAN, |w| w as i64 as f64),
                Tag::Float => words.next().map_or(f64::NAN, f64::from_bits),
                _ => f64::NAN,
            });
            Column::Float(floats.collect())
        } else if n > 0 && bools == n {
            Column::Bool(self.tags.iter().map(|&t| t == Tag::True).collect())
        } else {
            Column::Cells(Box::new(self))
        }
    }
}

/// A finished column.
#[derive(Debug)]
pub enum Column {
    /// Integers only.
    Int(Vec<i64>),
    /// Numbers, NaN where a row had null or lacked the field.
    Float(Vec<f64>),
    /// Booleans only.
    Bool(Vec<bool>),
    /// Anything else: each value as it was.
    Cells(Box<Cells>),
}

/// Reads [`Cells`] back in order.
pub struct CellReader<'a> {
    cells: &'a Cells,
    /// The next tag, word, JSON value and image.
    at: [usize; 4],
    items: Option<Box<CellReader<'a>>>,
}

impl<'a> CellReader<'a> {
    /// The reader of the items of the lists read so far; a [`Cell::List`] of n is followed
    /// by its n items here.
    pub fn items(&mut self) -> &mut CellReader<'a> {
        self.items
            .as_deref_mut()
            .expect("a list's items are read only after the list")
    }

    fn word(&mut self) -> u64 {
        self.at[1] += 1;
        self.cells.words[self.at[1] - 1]
    }

    fn side(&mut self, which: usize) -> usize {
        self.at[which] += 1;
        self.at[which] - 1
    }
}

impl<'a> Iterator for CellReader<'a> {
    type Item = Cell<'a>;

    fn next(&mut self) -> Option<Cell<'a>> {
        let cells = self.cells;
        let tag = *cells.tags.get(self.at[0])?;
        self.at[0] += 1;
        Some(match tag {
            Tag::Missing => Cell::Missing,
            Tag::Null => Cell::Null,
            Tag::False => Cell::Bool(false),
            Tag::True => Cell::Bool(true),
            Tag::Int => Cell::Int(self.word() as i64),
            Tag::Float => Cell::Float(f64::from_bits(self.word())),
            Tag::Str => Cell::Str(&cells.strings[self.word() as usize]),
            Tag::List => Cell::List(self.word() as usize),
            Tag::Json => Cell::Json(&cells.json[self.side(2)]),
            Tag::Image => Cell::Image(&cells.images[self.side(3)]),
        })
    }
}

/// Makes a visitor of one value (`Name<'_>`, visiting to `()`) its own seed, which hands it
/// to the deserializer's `$how` (`deserialize_any`, `deserialize_map`, ...).
macro_rules! seed_by_visiting {
    ($visitor:ident, $how:ident) => {
        impl<'de> serde::de::DeserializeSeed<'de> for $visitor<'_> {
            type Value = ();

            fn deserialize<D: serde::de::Deserializer<'de>>(
                self,
                deserializer: D,
            ) -> Result<(), D::Error> {
                deserializer.$how(self)
            }
        }
    };
}
pub(super) use seed_by_visiting;

/// The visitor that pushes one JSON value onto a stream.
pub(super) struct Push<'a>(pub(super) &'a mut Cells);

seed_by_visiting!(Push, deserialize_any);

impl<'de> Visitor<'de> for Push<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, b: bool) -> Result<(), E> {
        self.0.push_bool(b);
        Ok(())
    }

    fn visit_i64<E>(self, i: i64) -> Result<(), E> {
        self.0.push_int(i);
        Ok(())
    }

    fn visit_u64<E>(self, u: u64) -> Result<(), E> {
        self.0.push_u64(u);
        Ok(())
    }

    fn visit_f64<E>(self, f: f64) -> Result<(), E> {
        self.0.push_float(f);
        Ok(())
    }

    fn visit_str<E>(self, s: &str) -> Result<(), E> {
        self.0.push_str(s);
        Ok(())
    }

    fn visit_unit<E>(self) -> Result<(), E> {
        self.0.push_null();
        Ok(())
    }

    fn visit_none<E>(self) -> Result<(), E> {
        self.0.push_null();
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        self.0.push_list(|items| {
            while seq.next_element_seed(Push(items))?.is_some() {}
            Ok(())
        })
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<(), A::Error> {
        let value =
            serde::Deserialize::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
        self.0.push_json(value);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The column of one value per row, each given as JSON (`None`: the row lacks it).
    fn column(rows: &[Option<&str>]) -> Column {
        let mut cells = Cells::default();
        for row in rows {
            match row {
                Some(json) => cells
                    .push_from(&mut serde_json::Deserializer::from_str(json))
                    .unwrap(),
                None => cells.push_missing(),
            }
        }
        cells.into_column()
    }

    #[test]
    fn columns_are_typed_as_pandas_types_decoded_records() {
        assert!(matches!(column(&[Some("1"), Some("-2")]), Column::Int(v) if v == [1, -2]));
        let Column::Float(v) = column(&[Some("1"), Some("2.5"), Some("null"), None]) else {
            panic!("numbers with gaps are floats");
        };
        assert_eq!(v[..2], [1.0, 2.5]);
        assert!(v[2].is_nan() && v[3].is_nan());
        // Gaps alone are floats, but a column of nulls stays objects (None).
        assert!(matches!(column(&[Some("null"), None]), Column::Float(v) if v.len() == 2));
        assert!(matches!(
            column(&[Some("null"), Some("null")]),
            Column::Cells(_)
        ));
        assert!(
            matches!(column(&[Some("true"), Some("false")]), Column::Bool(v) if v == [true, false])
        );
        for mixed in [
            [Some("true"), Some("null")],
            [Some("true"), Some("1")],
            [Some("\"a\""), Some("1")],
            [Some("[1]"), None],
        ] {
            assert!(matches!(column(&mixed), Column::Cells(_)), "{mixed:?}");
        }
        // Beyond i64, an integer is kept whole.
        assert!(matches!(
            column(&[Some("18446744073709551615")]),
            Column::Cells(_)
        ));
    }

    fn next<'a>(reader: &mut CellReader<'a>) -> Cell<'a> {
        reader.next().unwrap()
    }

    #[test]
    fn cells_read_back_as_they_were_pushed() {
        let Column::Cells(cells) = column(&[
            Some(r#""train""#),
            Some(r#"[1.5, null, [2, "x"], []]"#),
            None,
            Some(r#"{"a": [1]}"#),
            Some(r#""train""#),
        ]) else {
            panic!("a mixed column keeps its cells");
        };
        let mut reader = cells.reader();
        assert_eq!(next(&mut reader), Cell::Str("train"));
        assert_eq!(next(&mut reader), Cell::List(4));
        let items = reader.items();
        assert_eq!(next(items), Cell::Float(1.5));
        assert_eq!(next(items), Cell::Null);
        assert_eq!(next(items), Cell::List(2));
        assert_eq!(next(items.items()), Cell::Int(2));
        assert_eq!(next(items.items()), Cell::Str("x"));
        assert_eq!(next(items), Cell::List(0));
        assert_eq!(next(&mut reader), Cell::Missing);
        assert_eq!(
            next(&mut reader),
            Cell::Json(&serde_json::json!({"a": [1]}))
        );
        assert_eq!(next(&mut reader), Cell::Str("train"));
        assert_eq!(reader.next(), None);
        // Each distinct string is kept once.
        assert_eq!(cells.strings.len(), 1);
    }

    #[test]
    fn numbers_parse_as_python_parses_them() {
        // Correctly rounded (serde_json's `float_roundtrip`), as Python's float(): the
        // writer's shortest representations of f32 and f64 values read back exactly.
        for text in [
            "-0.5828438469725051",
            "0.1",
            "9.9081",
            "1e-7",
            "2.2250738585072014e-308",
        ] {
            let Column::Float(v) = column(&[Some(text)]) else {
                panic!("{text} is a float");
            };
            assert_eq!(v[0], text.parse::<f64>().unwrap(), "{text}");
        }
    }
}
