//! Numbers in the reader's locale: written with its decimal separator, read back with either.

/// How a locale writes a decimal number (the page writes no thousands separators: its numbers
/// are centimetres, degrees and microseconds, none past a few thousand).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NumberStyle {
    /// The decimal separator: `.` or `,` (or what the browser's locale data says).
    pub decimal: char,
}

impl NumberStyle {
    /// `12.5` (English, Mexican Spanish).
    pub const POINT: Self = Self { decimal: '.' };
    /// `12,5` (Indonesian, Spanish of Spain).
    pub const COMMA: Self = Self { decimal: ',' };

    /// `value` with `decimals` places, in this style; never "-0.0".
    #[must_use]
    pub fn format(self, value: f32, decimals: usize) -> String {
        let text = crate::state::fixed(value, decimals);
        if self.decimal == '.' {
            text
        } else {
            text.replace('.', self.decimal.encode_utf8(&mut [0; 4]))
        }
    }

    /// The style of a locale tag as the browser formats numbers in it (`Intl.NumberFormat`'s
    /// decimal part of 1.5); [`Self::POINT`] when the browser gives none.
    #[must_use]
    pub fn of_locale(tag: &str) -> Self {
        use wasm_bindgen::JsCast;
        let locales = js_sys::Array::of1(&tag.into());
        let format = js_sys::Intl::NumberFormat::new(&locales, &js_sys::Object::new());
        let parts = format.format_to_parts(1.5);
        for part in parts.iter() {
            let kind = js_sys::Reflect::get(&part, &"type".into()).ok();
            if kind.and_then(|k| k.as_string()).as_deref() == Some("decimal") {
                let value = js_sys::Reflect::get(&part, &"value".into())
                    .ok()
                    .and_then(|v| v.dyn_into::<js_sys::JsString>().ok())
                    .map(String::from);
                if let Some(c) = value.and_then(|v| v.chars().next()) {
                    return Self { decimal: c };
                }
            }
        }
        Self::POINT
    }
}

/// A number box's text as a number, in either style: `12.5`, `12,5`, `-3`, `−3` (the typographic
/// minus the page writes), surrounding spaces ignored. NaN when it is not a number. A comma is
/// only ever a decimal separator here (no box takes thousands), so `1,5` is 1.5, and a text with
/// both a comma and a point, or two separators, is no number.
#[must_use]
pub fn parse_number(text: &str) -> f32 {
    let text = text.trim();
    let commas = text.matches(',').count();
    let points = text.matches('.').count();
    if commas + points > 1 {
        return f32::NAN;
    }
    let normal: String = text
        .chars()
        .map(|c| match c {
            ',' => '.',
            '\u{2212}' => '-',
            other => other,
        })
        .collect();
    normal.parse().unwrap_or(f32::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_written_in_the_locales_style() {
        assert_eq!(NumberStyle::POINT.format(12.345, 1), "12.3");
        assert_eq!(NumberStyle::COMMA.format(12.345, 2), "12,35");
        assert_eq!(NumberStyle::COMMA.format(-0.001, 1), "0,0");
        assert_eq!(NumberStyle::COMMA.format(1500.0, 0), "1500");
    }

    #[test]
    fn numbers_are_read_in_either_style() {
        assert_eq!(parse_number("12.5"), 12.5);
        assert_eq!(parse_number(" 12,5 "), 12.5);
        assert_eq!(parse_number("-3,25"), -3.25);
        assert_eq!(parse_number("\u{2212}7"), -7.0);
        assert_eq!(parse_number("20"), 20.0);
        for bad in ["", "1,2.3", "1.2.3", "1,,2", "abc", "12,5cm"] {
            assert!(parse_number(bad).is_nan(), "{bad:?} read as a number");
        }
        // Written then read back, in both styles.
        for style in [NumberStyle::POINT, NumberStyle::COMMA] {
            assert_eq!(parse_number(&style.format(-17.25, 2)), -17.25);
        }
    }
}
