//! A fit in words: why a parameter was held, and everything a person should be told before
//! trusting a calibration. The CLI and the page say the same sentences.

use core::fmt;
use std::format;
use std::string::String;
use std::vec::Vec;

use super::{CONDITION_LIMIT, Corrected, Fit, Held, Parameter};

impl fmt::Display for Held {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NoEffect => {
                f.write_str("it moves no measured tip (under 0.01 mm for a typical size)")
            }
            Self::Conditioning(k) => write!(
                f,
                "the rows cannot tell it from the parameters before it (condition number {k:.0}, over {CONDITION_LIMIT:.0})"
            ),
            Self::TooFewRows => f.write_str("too few rows: no more residuals than parameters"),
            Self::Uncertain(r) => write!(
                f,
                "lost in the noise (standard error {r:.1} times its typical size)"
            ),
        }
    }
}

impl Fit {
    /// The value of a parameter in its unit ([`Parameter::unit`]); 0 for one held.
    #[must_use]
    pub fn value(&self, p: Parameter) -> f64 {
        match p {
            Parameter::Offset(j) => self.offsets_deg[j.index()],
            Parameter::Sag(j) => self.sag_deg_per_nm[j.index() - 1],
            Parameter::Length(k) => self.length_corrections_cm[k],
        }
    }

    /// Everything a person should be told about the fit of `rows` rows before writing it to an
    /// arm: what it cannot identify, what it pins only loosely, whether it carries over to rows
    /// it did not see, and what the corrected arm (`corrected`) gives up.
    #[must_use]
    pub fn warnings(&self, corrected: &Corrected, rows: usize) -> Vec<String> {
        let mut w = Vec::new();
        for &(p, h) in &self.held {
            w.push(format!(
                "cannot identify the {p}: {h}; held at 0 (measure targets spread over x, y, z and reach to identify it)"
            ));
        }
        for (p, r) in &self.uncertain {
            w.push(format!(
                "the {p} is only loosely identified: its standard error is {r:.1} times 1 deg; treat it with care"
            ));
        }
        if let Some(cv) = self.cross_validated_rms_cm {
            if cv >= self.rms_before_cm {
                w.push(format!(
                    "leave-one-out RMS {cv:.2} cm is no better than the uncalibrated {:.2} cm: the fit does not carry over to new targets; measure more rows",
                    self.rms_before_cm
                ));
            } else if cv > 2.0 * self.rms_after_cm && self.rms_after_cm > 0.1 {
                w.push(format!(
                    "leave-one-out RMS {cv:.2} cm is over twice the fitted {:.2} cm: most of the improvement is the fit bending to these rows; check it on new measurements before writing it to the arm",
                    self.rms_after_cm
                ));
            }
        }
        if rows < 20 {
            w.push(format!(
                "only {rows} rows: each parameter rests on a handful of measurements; 20 or more spread over the workspace would pin them"
            ));
        }
        for (&joint, _) in crate::Joint::ALL
            .iter()
            .zip(&corrected.narrowed)
            .filter(|(_, n)| **n)
        {
            let l = corrected.arm.limit(joint);
            w.push(format!(
                "{joint} limits narrowed to {:.1}..{:.1} deg in the corrected arm: its servo's shifted travel reaches no further",
                l.min.to_degrees(),
                l.max.to_degrees()
            ));
        }
        w
    }
}
