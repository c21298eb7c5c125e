//! The languages the page speaks, and how the reader's is chosen from the browser's.

/// A language of the page.
///
/// Spanish is the third (after English and Indonesian, the paper's): it is among the most taught
/// second languages in the world and the language of the technical schools of Spain and Latin
/// America, and its locales write numbers both ways (`es-ES` 12,5 and `es-MX` 12.5), which keeps
/// the number style honest: it follows the reader's locale, not the language alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Language {
    /// English (`en`): the catalog every other falls back to.
    English,
    /// Bahasa Indonesia (`id`).
    Indonesian,
    /// Español (`es`).
    Spanish,
}

impl Language {
    /// Every language, in the picker's order.
    pub const ALL: [Self; 3] = [Self::English, Self::Indonesian, Self::Spanish];

    /// Its BCP 47 language subtag (the catalog's file name, the `lang` attribute).
    #[must_use]
    pub const fn code(self) -> &'static str {
        match self {
            Self::English => "en",
            Self::Indonesian => "id",
            Self::Spanish => "es",
        }
    }

    /// Its name in itself, as the picker shows it.
    #[must_use]
    pub const fn native_name(self) -> &'static str {
        match self {
            Self::English => "English",
            Self::Indonesian => "Bahasa Indonesia",
            Self::Spanish => "Español",
        }
    }

    /// The language of a code or a locale tag (`"id"`, `"id-ID"`, `"ES-mx"`, `"in"`), if the
    /// page speaks it. `in` is Indonesian's withdrawn code, which older systems still send.
    #[must_use]
    pub fn from_tag(tag: &str) -> Option<Self> {
        let primary = tag.trim().split(['-', '_']).next()?.to_ascii_lowercase();
        match primary.as_str() {
            "en" => Some(Self::English),
            "id" | "in" => Some(Self::Indonesian),
            "es" => Some(Self::Spanish),
            _ => None,
        }
    }

    /// The first of the reader's preferred locales (`navigator.languages`, best first) the page
    /// speaks; English when it speaks none of them.
    #[must_use]
    pub fn negotiate<S: AsRef<str>>(preferred: &[S]) -> Self {
        preferred
            .iter()
            .find_map(|tag| Self::from_tag(tag.as_ref()))
            .unwrap_or(Self::English)
    }

    /// The locale whose number style the page uses for this language: the reader's own preferred
    /// locale in it (`es-MX` keeps its point), or the language alone (`es`: a comma).
    #[must_use]
    pub fn locale<S: AsRef<str>>(self, preferred: &[S]) -> &str {
        preferred
            .iter()
            .map(AsRef::as_ref)
            .find(|tag| Self::from_tag(tag) == Some(self))
            .unwrap_or(self.code())
    }
}
