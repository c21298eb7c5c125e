//! A piece of lesson text in one or more languages.
//!
//! A teacher writing for one class writes a plain string; a lesson shared across languages writes
//! a map from language code to text, `{"en": "…", "id": "…"}`. English is required in the map,
//! so every lesson can be shown somewhere, and the page falls back to it for a language the
//! lesson lacks. Checked while the file is read: a missing English text or an empty one is a
//! mistake at its line and column, like any other.

use std::borrow::ToOwned;
use std::collections::BTreeMap;
use std::fmt;
use std::string::String;

use serde::de::{Error as _, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};

/// The language every text must have.
pub const ENGLISH: &str = "en";

/// Lesson text: English, and optionally other languages by code (`"id"`, `"de"`, …).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Text {
    english: String,
    others: BTreeMap<String, String>,
}

impl Text {
    /// English text only.
    #[must_use]
    pub fn english(text: &str) -> Self {
        Self {
            english: text.to_owned(),
            others: BTreeMap::new(),
        }
    }

    /// The English text.
    #[must_use]
    pub fn en(&self) -> &str {
        &self.english
    }

    /// The text in `language` (a code such as `"id"`), or English when the lesson has none in it.
    #[must_use]
    pub fn get(&self, language: &str) -> &str {
        if language == ENGLISH {
            return &self.english;
        }
        self.others
            .get(language)
            .map_or(&self.english, String::as_str)
    }

    /// The languages this text has besides English.
    pub fn languages(&self) -> impl Iterator<Item = &str> {
        self.others.keys().map(String::as_str)
    }
}

impl fmt::Display for Text {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.english)
    }
}

/// Whether a language code looks like one: 2–3 lowercase letters, optionally `-` and a region
/// (`"pt-BR"`).
fn is_language_code(code: &str) -> bool {
    let (lang, region) = match code.split_once('-') {
        Some((l, r)) => (l, Some(r)),
        None => (code, None),
    };
    (2..=3).contains(&lang.len())
        && lang.bytes().all(|b| b.is_ascii_lowercase())
        && region.is_none_or(|r| {
            (2..=8).contains(&r.len()) && r.bytes().all(|b| b.is_ascii_alphanumeric())
        })
}

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> Visitor<'de> for Visit {
            type Value = Text;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("text: a string, or a map of language to string with \"en\" in it")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Text, E> {
                if v.trim().is_empty() {
                    return Err(E::custom(
                        "this text is empty; write something for students",
                    ));
                }
                Ok(Text::english(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Text, A::Error> {
                let mut english = None;
                let mut others = BTreeMap::new();
                while let Some(code) = map.next_key::<String>()? {
                    let text: String = map.next_value()?;
                    if !is_language_code(&code) {
                        return Err(A::Error::custom(format_args!(
                            "\"{code}\" is not a language code; use codes like \"en\", \"id\" or \"pt-BR\""
                        )));
                    }
                    if text.trim().is_empty() {
                        return Err(A::Error::custom(format_args!(
                            "the \"{code}\" text is empty; write it, or leave the language out"
                        )));
                    }
                    let twice = if code == ENGLISH {
                        english.replace(text).is_some()
                    } else {
                        others.insert(code.clone(), text).is_some()
                    };
                    if twice {
                        return Err(A::Error::custom(format_args!(
                            "the \"{code}\" text is given twice; keep one"
                        )));
                    }
                }
                match english {
                    Some(english) => Ok(Text { english, others }),
                    None => Err(A::Error::custom(
                        "this text has no English; add \"en\": \"…\" (the page falls back to it)",
                    )),
                }
            }
        }
        d.deserialize_any(Visit)
    }
}
