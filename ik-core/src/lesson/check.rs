//! A step's check: a predicate tree over named quantities, and what it says about a situation.
//!
//! Data, not a script: a teacher combines comparisons with `all`, `any` and `not`, and nothing
//! else runs. Every name and operand is checked while the file is read — an unknown quantity, a
//! number where a name belongs, a negative tolerance — so a lesson that loads can always be
//! checked, and a mistake is reported at its line and column, not when a student meets it.
//!
//! ```json
//! { "all": [
//!     { "quantity": "reachable_at_pitch", "pitch_deg": -90, "is": true },
//!     { "not": { "quantity": "reachable_at_pitch", "pitch_deg": 0, "is": true } }
//! ] }
//! ```
//!
//! A comparison on a quantity with no value in the situation (a joint angle when the target is
//! not reached) is false, and its reason says why.

use std::borrow::ToOwned;
use std::boxed::Box;
use std::fmt;
use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

use serde::de::{Error as _, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};

use super::quantity::{Kind, Names, Quantity, Unit};
use super::situation::{Situation, Value};

/// Largest tolerance a comparison may have: wider than any quantity's useful range.
pub const MAX_TOLERANCE: f64 = 10_000.0;

/// A predicate over a situation.
#[derive(Clone, Debug, PartialEq)]
pub enum Check {
    /// Every one holds.
    All(Vec<Check>),
    /// At least one holds.
    Any(Vec<Check>),
    /// This one does not hold.
    Not(Box<Check>),
    /// A quantity compared with a value.
    Compare(Comparison),
}

/// One quantity and the test it must pass.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// What is tested.
    pub quantity: Quantity,
    /// How.
    pub test: Test,
}

/// How a quantity is tested.
#[derive(Clone, Debug, PartialEq)]
pub enum Test {
    /// A number within `tolerance` of the value.
    Equals(f64, f64),
    /// A number at least the value, less `tolerance`.
    AtLeast(f64, f64),
    /// A number at most the value, plus `tolerance`.
    AtMost(f64, f64),
    /// A number within `[lo, hi]`, widened by `tolerance` each way.
    Between(f64, f64, f64),
    /// Yes or no.
    Is(bool),
    /// One of these names.
    OneOf(Vec<String>),
    /// The same as another quantity's value (numbers within `tolerance`).
    SameAs(Quantity, f64),
}

/// Where a check failed and why: what the page shows beside the hint.
#[derive(Clone, Debug, PartialEq)]
pub struct Miss {
    /// The failing part's position in the check: child indices from the top (`[]` the whole
    /// check, `[1, 0]` the first child of its second child).
    pub path: Vec<usize>,
    /// What the part wanted and what the situation has, as a sentence.
    pub reason: String,
}

impl fmt::Display for Miss {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.reason)
    }
}

/// The outcome of a check.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckResult {
    /// Whether the step is done.
    pub passed: bool,
    /// On a fail, the part that failed.
    pub miss: Option<Miss>,
}

impl CheckResult {
    /// A pass.
    #[must_use]
    pub const fn pass() -> Self {
        Self {
            passed: true,
            miss: None,
        }
    }

    /// A fail for `reason` at `path`.
    #[must_use]
    pub fn fail(path: Vec<usize>, reason: String) -> Self {
        Self {
            passed: false,
            miss: Some(Miss { path, reason }),
        }
    }
}

/// A number with its unit, as a student reads it.
fn show(v: f64, unit: Unit) -> String {
    match unit {
        Unit::Count => format!("{v}"),
        Unit::Us => format!("{v:.0} µs"),
        Unit::CmPerDeg => format!("{v:.3} cm/°"),
        Unit::Cm => format!("{v:.1} cm"),
        Unit::Deg => format!("{v:.1}°"),
    }
}

fn show_value(v: &Value, unit: Unit) -> String {
    match v {
        Value::Number(n) => show(*n, unit),
        Value::Flag(b) => b.to_string(),
        Value::Name(s) => format!("\"{s}\""),
        Value::Missing(why) => format!("not known ({why})"),
    }
}

fn plus_minus(tolerance: f64, unit: Unit) -> String {
    if tolerance > 0.0 {
        format!(" (± {})", show(tolerance, unit))
    } else {
        String::new()
    }
}

impl Comparison {
    fn unit(&self) -> Unit {
        match self.quantity.kind() {
            Kind::Number(u) => u,
            _ => Unit::Count,
        }
    }

    /// What the comparison wants, in words: `target.z_cm at least 10.0 cm`.
    #[must_use]
    pub fn describe(&self) -> String {
        let u = self.unit();
        let q = self.quantity.name();
        match &self.test {
            Test::Equals(v, t) => format!("{q} equal to {}{}", show(*v, u), plus_minus(*t, u)),
            Test::AtLeast(v, t) => format!("{q} at least {}{}", show(*v, u), plus_minus(*t, u)),
            Test::AtMost(v, t) => format!("{q} at most {}{}", show(*v, u), plus_minus(*t, u)),
            Test::Between(a, b, t) => format!(
                "{q} between {} and {}{}",
                show(*a, u),
                show(*b, u),
                plus_minus(*t, u)
            ),
            Test::Is(b) => format!("{q} {b}"),
            Test::OneOf(names) if names.len() == 1 => format!("{q} \"{}\"", names[0]),
            Test::OneOf(names) => format!("{q} one of \"{}\"", names.join("\", \"")),
            Test::SameAs(other, t) => {
                format!("{q} the same as {}{}", other.name(), plus_minus(*t, u))
            }
        }
    }

    /// Whether `situation` passes; on a fail, why.
    fn holds(&self, situation: &Situation) -> Result<(), String> {
        let value = situation.value(&self.quantity);
        let wanted = || self.describe();
        let u = self.unit();
        if let Value::Missing(why) = value {
            return Err(format!(
                "{} has no value ({why}); wanted {}",
                self.quantity.name(),
                wanted()
            ));
        }
        let ok = match (&self.test, &value) {
            (Test::Equals(v, t), Value::Number(n)) => (n - v).abs() <= *t,
            (Test::AtLeast(v, t), Value::Number(n)) => *n >= v - t,
            (Test::AtMost(v, t), Value::Number(n)) => *n <= v + t,
            (Test::Between(a, b, t), Value::Number(n)) => *n >= a - t && *n <= b + t,
            (Test::Is(b), Value::Flag(f)) => b == f,
            (Test::OneOf(names), Value::Name(s)) => names.iter().any(|n| n == s),
            (Test::SameAs(other, t), _) => {
                let theirs = situation.value(other);
                let same = match (&value, &theirs) {
                    (Value::Number(a), Value::Number(b)) => (a - b).abs() <= *t,
                    (a, b) => a == b && !matches!(b, Value::Missing(_)),
                };
                if !same {
                    return Err(format!(
                        "{} is {} but {} is {}; wanted {}",
                        self.quantity.name(),
                        show_value(&value, u),
                        other.name(),
                        show_value(&theirs, u),
                        wanted()
                    ));
                }
                true
            }
            // The reader refused every test that does not fit its quantity's kind.
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "{} is {}; wanted {}",
                self.quantity.name(),
                show_value(&value, u),
                wanted()
            ))
        }
    }
}

impl Check {
    /// Evaluates the check in `situation`: a pass, or the first part that failed and why.
    #[must_use]
    pub fn evaluate(&self, situation: &Situation) -> CheckResult {
        match self {
            Self::Compare(c) => match c.holds(situation) {
                Ok(()) => CheckResult::pass(),
                Err(reason) => CheckResult::fail(Vec::new(), reason),
            },
            Self::All(parts) => {
                for (i, part) in parts.iter().enumerate() {
                    let r = part.evaluate(situation);
                    if let Some(mut miss) = r.miss {
                        miss.path.insert(0, i);
                        return CheckResult {
                            passed: false,
                            miss: Some(miss),
                        };
                    }
                }
                CheckResult::pass()
            }
            Self::Any(parts) => {
                let mut reasons = Vec::new();
                for part in parts {
                    match part.evaluate(situation).miss {
                        None => return CheckResult::pass(),
                        Some(m) => reasons.push(m.reason),
                    }
                }
                CheckResult::fail(
                    Vec::new(),
                    format!("none of these holds: {}", reasons.join("; or ")),
                )
            }
            Self::Not(inner) => {
                if inner.evaluate(situation).passed {
                    CheckResult::fail(
                        Vec::new(),
                        format!("wanted the opposite of: {}", inner.describe()),
                    )
                } else {
                    CheckResult::pass()
                }
            }
        }
    }

    /// The check in words.
    #[must_use]
    pub fn describe(&self) -> String {
        let list = |parts: &[Check], joint: &str| {
            parts
                .iter()
                .map(|p| match p {
                    Self::Compare(_) | Self::Not(_) => p.describe(),
                    _ => format!("({})", p.describe()),
                })
                .collect::<Vec<_>>()
                .join(joint)
        };
        match self {
            Self::Compare(c) => c.describe(),
            Self::All(parts) => list(parts, " and "),
            Self::Any(parts) => list(parts, " or "),
            Self::Not(inner) => format!("not {}", inner.describe()),
        }
    }

    /// Every comparison in the tree.
    pub(crate) fn comparisons(&self, out: &mut Vec<Comparison>) {
        match self {
            Self::Compare(c) => out.push(c.clone()),
            Self::All(parts) | Self::Any(parts) => {
                for p in parts {
                    p.comparisons(out);
                }
            }
            Self::Not(inner) => inner.comparisons(out),
        }
    }
}

/// `is`'s operand: yes/no or a name.
#[derive(Deserialize)]
#[serde(untagged, expecting = "true, false, or a name in quotes")]
enum IsOperand {
    Flag(bool),
    Name(String),
}

/// The keys a comparison may have, as read.
#[derive(Default)]
struct Raw {
    quantity: Option<String>,
    pitch_deg: Option<f32>,
    tolerance: Option<f64>,
    /// The test's key and its operand.
    test: Option<(&'static str, RawTest)>,
}

enum RawTest {
    Number(f64),
    Pair(f64, f64),
    Is(IsOperand),
    OneOf(Vec<String>),
    SameAs(String),
}

const FORMS: &str = "a check is {\"all\": [...]}, {\"any\": [...]}, {\"not\": {...}} or {\"quantity\": ..., and one test: \"is\", \"one_of\", \"equals\", \"at_least\", \"at_most\", \"between\" or \"same_as\"}";

fn finite<E: serde::de::Error>(key: &str, v: f64) -> Result<f64, E> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(E::custom(format_args!("\"{key}\" must be a finite number")))
    }
}

impl Raw {
    /// The comparison these keys make, or what is wrong with them.
    fn build(self) -> Result<Comparison, String> {
        let Some(name) = self.quantity else {
            return Err(format!("this comparison has no \"quantity\"; {FORMS}"));
        };
        let quantity = Quantity::parse(&name, self.pitch_deg)?;
        let Some((key, raw)) = self.test else {
            return Err(format!(
                "the comparison on \"{name}\" has no test; give one of \"is\", \"one_of\", \"equals\", \"at_least\", \"at_most\", \"between\", \"same_as\""
            ));
        };
        let kind = quantity.kind();
        let tolerance = match self.tolerance {
            None => 0.0,
            Some(t) if (0.0..=MAX_TOLERANCE).contains(&t) => t,
            Some(t) => {
                return Err(format!(
                    "\"tolerance\" {t} is not usable; give 0 or more, up to {MAX_TOLERANCE}, in the quantity's unit"
                ));
            }
        };
        let numeric = matches!(kind, Kind::Number(_));
        if self.tolerance.is_some() && !numeric {
            return Err(format!(
                "\"{name}\" is not a number, so \"tolerance\" means nothing for it; remove it"
            ));
        }
        let mismatch = |wants: &str| {
            Err(format!(
                "\"{key}\" does not fit \"{name}\", which is {}; {wants}",
                kind_words(kind)
            ))
        };
        let test = match (raw, kind) {
            (RawTest::Number(v), Kind::Number(_)) => match key {
                "equals" => Test::Equals(v, tolerance),
                "at_least" => Test::AtLeast(v, tolerance),
                _ => Test::AtMost(v, tolerance),
            },
            (RawTest::Pair(a, b), Kind::Number(_)) if a <= b => Test::Between(a, b, tolerance),
            (RawTest::Pair(a, b), Kind::Number(_)) => {
                return Err(format!(
                    "\"between\" [{a}, {b}] is reversed; give the lower end first"
                ));
            }
            (RawTest::Is(IsOperand::Flag(b)), Kind::Flag) => Test::Is(b),
            (RawTest::Is(IsOperand::Name(n)), Kind::Name(names)) => {
                Test::OneOf(check_names(&name, names, std::vec![n])?)
            }
            (RawTest::OneOf(list), Kind::Name(names)) if !list.is_empty() => {
                Test::OneOf(check_names(&name, names, list)?)
            }
            (RawTest::OneOf(_), Kind::Name(_)) => {
                return Err("\"one_of\" is empty; list at least one name".to_owned());
            }
            (RawTest::SameAs(other), _) => {
                let other_q = Quantity::parse(&other, None)?;
                let same_kind = match (kind, other_q.kind()) {
                    (Kind::Name(_), Kind::Name(_)) => true,
                    (a, b) => a == b,
                };
                if !same_kind {
                    return Err(format!(
                        "\"{name}\" ({}) cannot be the same as \"{other}\" ({}); compare quantities of one kind and unit",
                        kind_words(kind),
                        kind_words(other_q.kind())
                    ));
                }
                Test::SameAs(other_q, tolerance)
            }
            (_, Kind::Number(_)) => {
                return mismatch(
                    "use \"equals\", \"at_least\", \"at_most\" or \"between\" with numbers",
                );
            }
            (_, Kind::Flag) => return mismatch("use \"is\": true or \"is\": false"),
            (_, Kind::Name(_)) => return mismatch("use \"is\" or \"one_of\" with names in quotes"),
        };
        Ok(Comparison { quantity, test })
    }
}

fn kind_words(kind: Kind) -> String {
    match kind {
        Kind::Number(Unit::Count) => "a count".to_owned(),
        Kind::Number(u) => format!("a number in {}", u.symbol()),
        Kind::Flag => "true or false".to_owned(),
        Kind::Name(Names::Fixed(names)) => format!("one of \"{}\"", names.join("\", \"")),
        Kind::Name(Names::Choices) => "the id of a choice of the step's question".to_owned(),
    }
}

/// `list` when every name is one the quantity can take (the question's choices are checked
/// with the step).
fn check_names(quantity: &str, names: Names, list: Vec<String>) -> Result<Vec<String>, String> {
    if let Names::Fixed(known) = names
        && let Some(bad) = list.iter().find(|n| !known.contains(&n.as_str()))
    {
        return Err(format!(
            "\"{bad}\" is not a value of \"{quantity}\"; it is one of \"{}\"",
            known.join("\", \"")
        ));
    }
    Ok(list)
}

impl<'de> Deserialize<'de> for Check {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> Visitor<'de> for Visit {
            type Value = Check;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(FORMS)
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Check, A::Error> {
                let mut raw = Raw::default();
                let mut logic: Option<Check> = None;
                let mut first = true;
                while let Some(key) = map.next_key::<String>()? {
                    let is_logic = matches!(key.as_str(), "all" | "any" | "not");
                    if !first && (is_logic || logic.is_some()) {
                        return Err(A::Error::custom(format_args!(
                            "\"{key}\" beside another key: \"all\", \"any\" and \"not\" stand alone in their object; {FORMS}"
                        )));
                    }
                    first = false;
                    let test = |k: &'static str, t: RawTest, raw: &mut Raw| match raw.test {
                        Some((other, _)) => Err(A::Error::custom(format_args!(
                            "this comparison has two tests, \"{other}\" and \"{k}\"; keep one (for a range, use \"between\")"
                        ))),
                        None => {
                            raw.test = Some((k, t));
                            Ok(())
                        }
                    };
                    match key.as_str() {
                        "all" | "any" => {
                            let parts: Vec<Check> = map.next_value()?;
                            if parts.is_empty() {
                                return Err(A::Error::custom(format_args!(
                                    "\"{key}\" is empty; list at least one check"
                                )));
                            }
                            logic = Some(if key == "all" {
                                Check::All(parts)
                            } else {
                                Check::Any(parts)
                            });
                        }
                        "not" => logic = Some(Check::Not(Box::new(map.next_value()?))),
                        "quantity" => {
                            let name: String = map.next_value()?;
                            if let Some(problem) = super::quantity::Quantity::unknown_name(&name) {
                                return Err(A::Error::custom(problem));
                            }
                            raw.quantity = Some(name);
                        }
                        "pitch_deg" => {
                            let p: f32 = map.next_value()?;
                            if !(p.is_finite() && p.abs() <= 360.0) {
                                return Err(A::Error::custom(
                                    "\"pitch_deg\" must be a pitch in degrees, −360 to 360",
                                ));
                            }
                            raw.pitch_deg = Some(p);
                        }
                        "tolerance" => raw.tolerance = Some(map.next_value()?),
                        "equals" | "at_least" | "at_most" => {
                            let k = match key.as_str() {
                                "equals" => "equals",
                                "at_least" => "at_least",
                                _ => "at_most",
                            };
                            let v = finite(k, map.next_value()?)?;
                            test(k, RawTest::Number(v), &mut raw)?;
                        }
                        "between" => {
                            let [a, b]: [f64; 2] = map.next_value()?;
                            let pair = RawTest::Pair(finite("between", a)?, finite("between", b)?);
                            test("between", pair, &mut raw)?;
                        }
                        "is" => test("is", RawTest::Is(map.next_value()?), &mut raw)?,
                        "one_of" => test("one_of", RawTest::OneOf(map.next_value()?), &mut raw)?,
                        "same_as" => test("same_as", RawTest::SameAs(map.next_value()?), &mut raw)?,
                        other => {
                            return Err(A::Error::custom(format_args!(
                                "unknown key \"{other}\" in a check; {FORMS}"
                            )));
                        }
                    }
                }
                match logic {
                    Some(c) => Ok(c),
                    None => raw.build().map(Check::Compare).map_err(A::Error::custom),
                }
            }
        }
        d.deserialize_map(Visit)
    }
}
