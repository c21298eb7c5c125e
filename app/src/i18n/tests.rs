//! The catalogs checked against each other and against the code that asks for their keys.

use std::collections::BTreeSet;
use std::path::Path;

use super::catalog::placeholders;
use super::*;

fn shipped(language: Language) -> Catalog {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(CATALOG_PATH)
        .join(format!("{}.json", language.code()));
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    Catalog::parse(language, &text).unwrap_or_else(|e| panic!("{e}"))
}

/// What `other` lacks of `reference`'s keys, and what it has that `reference` does not; and the
/// keys whose placeholders differ.
fn differences(reference: &Catalog, other: &Catalog) -> Vec<String> {
    let mut found = Vec::new();
    let (a, b) = (reference.keys(), other.keys());
    for key in a.difference(&b) {
        found.push(format!("{} lacks {key:?}", other.language().code()));
    }
    for key in b.difference(&a) {
        found.push(format!(
            "{} has {key:?}, which {} lacks",
            other.language().code(),
            reference.language().code()
        ));
    }
    for key in a.intersection(&b) {
        let (pa, pb) = (
            placeholders(reference.get(key).unwrap_or_default()),
            placeholders(other.get(key).unwrap_or_default()),
        );
        if pa != pb {
            found.push(format!(
                "{key:?}: {} has placeholders {pa:?}, {} has {pb:?}",
                reference.language().code(),
                other.language().code()
            ));
        }
    }
    found
}

#[test]
fn catalogs_are_complete() {
    let english = shipped(Language::English);
    assert_eq!(
        Some(&english),
        super::english().as_deref(),
        "the compiled-in English is the file"
    );
    let mut faults = Vec::new();
    for language in [Language::Indonesian, Language::Spanish] {
        faults.extend(differences(&english, &shipped(language)));
    }
    assert!(
        faults.is_empty(),
        "catalogs disagree:\n{}",
        faults.join("\n")
    );
    for language in Language::ALL {
        let catalog = shipped(language);
        for key in catalog.keys() {
            let text = catalog.get(key).unwrap_or_default();
            assert!(
                !text.trim().is_empty(),
                "{}: {key:?} is empty",
                language.code()
            );
        }
    }
}

#[test]
fn a_catalog_lacking_a_key_or_a_placeholder_is_found() {
    let en = Catalog::parse(
        Language::English,
        r#"{"a.one": "One", "a.two": "{n} cm", "a.three": "Three"}"#,
    )
    .unwrap();
    let id = Catalog::parse(
        Language::Indonesian,
        r#"{"a.one": "Satu", "a.two": "{m} cm", "a.four": "Empat"}"#,
    )
    .unwrap();
    let found = differences(&en, &id);
    assert_eq!(found.len(), 3, "{found:?}");
    assert!(found[0].contains("id lacks \"a.three\""), "{found:?}");
    assert!(found[1].contains("\"a.four\""), "{found:?}");
    assert!(found[2].contains("placeholders"), "{found:?}");
}

/// The keys the page's code asks for: every `t("…")` and `t_with("…"` literal under `src/`.
fn keys_in_source() -> BTreeSet<(String, String)> {
    fn walk(dir: &Path, out: &mut BTreeSet<(String, String)>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs")
                && !path.ends_with("i18n/tests.rs")
            {
                let source = std::fs::read_to_string(&path).unwrap();
                // Comments (a doc's example) ask for nothing.
                let text: String = source
                    .lines()
                    .filter(|l| !l.trim_start().starts_with("//"))
                    .collect::<Vec<_>>()
                    .join("\n");
                for call in ["t(", "t_with("] {
                    let mut rest = text.as_str();
                    while let Some(at) = rest.find(call) {
                        let before = rest[..at].chars().next_back();
                        rest = &rest[at + call.len()..];
                        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                            continue;
                        }
                        // rustfmt may put the key on the next line.
                        let Some(key) = rest.trim_start().strip_prefix('"') else {
                            continue;
                        };
                        if let Some(end) = key.find('"') {
                            out.insert((key[..end].to_owned(), path.display().to_string()));
                        }
                    }
                }
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut out);
    out
}

#[test]
fn every_key_the_page_asks_for_is_in_english() {
    let english = shipped(Language::English);
    let used = keys_in_source();
    assert!(used.len() > 20, "the scan found only {} keys", used.len());
    let shaped = |key: &str| {
        key.split('.').count() >= 2
            && key.split('.').all(|part| {
                !part.is_empty()
                    && part
                        .bytes()
                        .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_')
            })
    };
    let missing: Vec<String> = used
        .iter()
        .filter(|(key, _)| !shaped(key) || english.get(key).is_none())
        .map(|(key, file)| format!("{key:?} (asked for in {file})"))
        .collect();
    assert!(
        missing.is_empty(),
        "not in en.json:\n{}",
        missing.join("\n")
    );
}

#[test]
fn a_catalog_that_is_not_json_says_where() {
    let e = Catalog::parse(Language::Spanish, "{\n  \"a\": \"b\",\n  \"c\": 3\n}").unwrap_err();
    match e {
        CatalogError::Json { line, column, .. } => assert_eq!((line, column), (3, 8)),
        ref other => panic!("{other}"),
    }
    assert!(e.to_string().contains("line 3"), "{e}");
}

#[test]
fn messages_fall_back_to_english_then_to_the_key() {
    let id = Catalog::parse(Language::Indonesian, r#"{"page.title": "Judul"}"#).unwrap();
    let active = Active {
        language: Language::Indonesian,
        catalog: Rc::new(id),
        numbers: NumberStyle::COMMA,
    };
    assert_eq!(active.message("page.title"), "Judul");
    let en = english().unwrap();
    let some_english_key = *en.keys().iter().next().unwrap();
    assert_eq!(
        active.message(some_english_key),
        en.get(some_english_key).unwrap()
    );
    assert_eq!(active.message("no.such.key"), "no.such.key");
}

#[test]
fn placeholders_are_filled_by_name() {
    let text = fill(
        "{x} cm from {name}; {x} again",
        &[("x", &12.5), ("name", &"base")],
    );
    assert_eq!(text, "12.5 cm from base; 12.5 again");
    assert_eq!(fill("{missing} stays", &[]), "{missing} stays");
    assert_eq!(
        placeholders("{a} and {b_2}, not { c } or {}"),
        BTreeSet::from(["a", "b_2"])
    );
}

#[test]
fn the_readers_language_is_negotiated() {
    assert_eq!(
        Language::negotiate(&["id-ID", "en-US"]),
        Language::Indonesian
    );
    assert_eq!(Language::negotiate(&["fr-FR", "es-MX"]), Language::Spanish);
    assert_eq!(Language::negotiate(&["in"]), Language::Indonesian);
    assert_eq!(Language::negotiate(&["de-DE", "fr"]), Language::English);
    assert_eq!(Language::negotiate::<&str>(&[]), Language::English);
    assert_eq!(Language::Spanish.locale(&["en-GB", "es-MX"]), "es-MX");
    assert_eq!(Language::Indonesian.locale(&["en-GB"]), "id");
    for language in Language::ALL {
        assert_eq!(Language::from_tag(language.code()), Some(language));
    }
}
