//! A language's message catalog: `assets/locales/<code>.json`, a flat JSON object from key to
//! message, read with serde_json.

use std::collections::{BTreeSet, HashMap};
use std::fmt;

use super::Language;

/// One language's messages, by key.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Catalog {
    language: Language,
    messages: HashMap<String, String>,
}

/// Why a catalog was not taken. Its words are the page's (said when shown, so a notice follows a
/// later change of language).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CatalogError {
    /// The file is not a JSON object of strings; where (1-based) and what serde_json says.
    Json {
        /// The catalog's language.
        language: Language,
        /// Line of the fault.
        line: usize,
        /// Column of the fault.
        column: usize,
        /// serde_json's description.
        message: String,
    },
    /// The server answered with an HTTP error status.
    Http {
        /// The catalog's language.
        language: Language,
        /// The status (404, …).
        status: u16,
    },
    /// No answer at all: offline before the catalog was ever kept, or the server is gone.
    Unreachable {
        /// The catalog's language.
        language: Language,
    },
}

impl fmt::Display for CatalogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use super::t_with;
        let text = match self {
            Self::Json {
                language,
                line,
                column,
                message,
            } => t_with(
                "language.error_json",
                &[
                    ("language", &language.native_name()),
                    ("code", &language.code()),
                    ("line", line),
                    ("column", column),
                    ("message", message),
                ],
            ),
            Self::Http { language, status } => t_with(
                "language.error_http",
                &[("language", &language.native_name()), ("status", status)],
            ),
            Self::Unreachable { language } => t_with(
                "language.error_offline",
                &[("language", &language.native_name())],
            ),
        };
        f.write_str(&text)
    }
}

impl std::error::Error for CatalogError {}

impl Catalog {
    /// Reads `json` as `language`'s catalog.
    ///
    /// # Errors
    /// [`CatalogError::Json`] when it is not one JSON object whose values are all strings.
    pub fn parse(language: Language, json: &str) -> Result<Self, CatalogError> {
        let messages: HashMap<String, String> =
            serde_json::from_str(json).map_err(|e| CatalogError::Json {
                language,
                line: e.line(),
                column: e.column(),
                message: e.to_string(),
            })?;
        Ok(Self { language, messages })
    }

    /// A catalog with no messages (every message shows as its key).
    #[must_use]
    pub fn empty(language: Language) -> Self {
        Self {
            language,
            messages: HashMap::new(),
        }
    }

    /// Its language.
    #[must_use]
    pub const fn language(&self) -> Language {
        self.language
    }

    /// The message for `key`, if this catalog has it.
    #[must_use]
    pub fn get(&self, key: &str) -> Option<&str> {
        self.messages.get(key).map(String::as_str)
    }

    /// Its keys, sorted.
    #[must_use]
    pub fn keys(&self) -> BTreeSet<&str> {
        self.messages.keys().map(String::as_str).collect()
    }
}

/// The `{name}` placeholders of a message (the tests compare them across catalogs).
#[cfg(test)]
#[must_use]
pub fn placeholders(message: &str) -> BTreeSet<&str> {
    let mut found = BTreeSet::new();
    let mut rest = message;
    while let Some(open) = rest.find('{') {
        let after = &rest[open + 1..];
        let Some(close) = after.find('}') else { break };
        let name = &after[..close];
        if !name.is_empty() && name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_') {
            found.insert(name);
        }
        rest = &after[close + 1..];
    }
    found
}
