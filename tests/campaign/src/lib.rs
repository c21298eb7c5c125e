//! What reachlab's hostile-input campaigns share: a proptest runner with a fixed seed (CI sees
//! the same cases every run) and a case count an environment variable can raise.
//!
//! The campaigns themselves live beside what they attack: the wire decoder
//! (`ik-core/src/proto/campaign.rs`, `PROTO_CAMPAIGN_CASES`), the reachlab CLI's inputs
//! (`ik-core/src/bin/reachlab/campaign.rs`, `REACHLAB_CAMPAIGN_CASES`) and the firmware's console
//! (`firmware/src/controller/tests/hostile.rs`, `CONSOLE_CAMPAIGN_CASES`). A test-only crate,
//! never a dependency of anything shipped.

use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// One campaign's size: how many cases, and the variable that overrides it.
#[derive(Clone, Copy, Debug)]
pub struct Campaign {
    /// The environment variable that sets the case count (e.g. `PROTO_CAMPAIGN_CASES`).
    pub variable: &'static str,
    /// Cases when the variable is unset or not a number: what CI runs.
    pub default_cases: u32,
}

impl Campaign {
    /// The case count: the variable's value when it parses as a number, else the default.
    #[must_use]
    pub fn cases(&self) -> u32 {
        std::env::var(self.variable)
            .ok()
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(self.default_cases)
    }

    /// A runner for [`cases`](Self::cases) cases from the fixed `seed` (one per property, so
    /// each sees its own cases), with no failure file: a campaign's failures are reported, not
    /// replayed from disk.
    #[must_use]
    pub fn runner(&self, seed: u8) -> TestRunner {
        self.runner_with_cases(seed, self.cases())
    }

    /// The same with `cases` cases, for a property that runs a fraction of the campaign's size.
    #[must_use]
    pub fn runner_with_cases(&self, seed: u8, cases: u32) -> TestRunner {
        let config = Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        };
        TestRunner::new_with_rng(
            config,
            TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]),
        )
    }
}

#[cfg(test)]
mod tests {
    use proptest::strategy::{Strategy, ValueTree};

    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_cases_and_another_seed_others() {
        let campaign = Campaign {
            variable: "CAMPAIGN_TEST_UNSET_VARIABLE",
            default_cases: 7,
        };
        assert_eq!(campaign.cases(), 7);
        let draw = |seed| {
            let mut runner = campaign.runner(seed);
            (0..16)
                .map(|_| (0u32..1_000_000).new_tree(&mut runner).unwrap().current())
                .collect::<Vec<_>>()
        };
        assert_eq!(draw(1), draw(1));
        assert_ne!(draw(1), draw(2));
        assert_eq!(campaign.runner(1).config().cases, 7);
    }
}
