//! How far a write has got: per part, and overall with each part weighed by its size.
//!
//! esptool-js reports a part's progress in compressed bytes sent of the compressed total; the
//! share is the same uncompressed, so each part's share is weighed by its image size.

/// Progress of one install.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Progress {
    /// Each part's file name.
    names: Vec<String>,
    /// Each part's size (bytes).
    sizes: Vec<usize>,
    /// Each part's share written (0..=1).
    shares: Vec<f64>,
    /// The part being written, once one is.
    current: Option<usize>,
}

impl Progress {
    /// Nothing written yet, of these parts (file name, size in bytes).
    #[must_use]
    pub fn new(parts: Vec<(String, usize)>) -> Self {
        let (names, sizes): (Vec<String>, Vec<usize>) = parts.into_iter().unzip();
        let shares = vec![0.0; sizes.len()];
        Self {
            names,
            sizes,
            shares,
            current: None,
        }
    }

    /// esptool-js's report: part `index` has `sent` of `total` (compressed) bytes written. Every
    /// part before it is complete. Out-of-range parts are ignored.
    pub fn report(&mut self, index: usize, sent: f64, total: f64) {
        if index >= self.shares.len() {
            return;
        }
        let share = if total > 0.0 {
            (sent / total).clamp(0.0, 1.0)
        } else {
            1.0
        };
        for s in &mut self.shares[..index] {
            *s = 1.0;
        }
        self.shares[index] = share;
        self.current = Some(index);
    }

    /// Part `index`'s share written (0..=1; 0 for a part that does not exist).
    #[must_use]
    pub fn part(&self, index: usize) -> f64 {
        self.shares.get(index).copied().unwrap_or(0.0)
    }

    /// The share of all bytes written (0..=1).
    #[must_use]
    pub fn overall(&self) -> f64 {
        let total: usize = self.sizes.iter().sum();
        if total == 0 {
            return 0.0;
        }
        let done: f64 = self
            .sizes
            .iter()
            .zip(&self.shares)
            .map(|(&size, share)| size as f64 * share)
            .sum();
        done / total as f64
    }

    /// The part being written, once one is.
    #[must_use]
    pub fn current(&self) -> Option<usize> {
        self.current
    }

    /// The parts' file names, in flash order.
    #[must_use]
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// How many parts there are.
    #[must_use]
    pub fn len(&self) -> usize {
        self.sizes.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.sizes.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts(sizes: &[usize]) -> Vec<(String, usize)> {
        sizes
            .iter()
            .enumerate()
            .map(|(i, &s)| (format!("part{i}.bin"), s))
            .collect()
    }

    #[test]
    fn overall_progress_weighs_each_part_by_its_size() {
        let mut p = Progress::new(parts(&[20_000, 3_000, 77_000]));
        assert_eq!(p.overall(), 0.0);
        assert_eq!(p.current(), None);
        p.report(0, 6_500.0, 13_000.0);
        assert!((p.part(0) - 0.5).abs() < 1e-12);
        assert!((p.overall() - 0.1).abs() < 1e-12, "{}", p.overall());
        // The third part's first report: the first two are done.
        p.report(2, 0.0, 40_000.0);
        assert_eq!((p.part(0), p.part(1), p.part(2)), (1.0, 1.0, 0.0));
        assert!((p.overall() - 0.23).abs() < 1e-12, "{}", p.overall());
        p.report(2, 40_000.0, 40_000.0);
        assert_eq!(p.overall(), 1.0);
        assert_eq!(p.current(), Some(2));
        assert_eq!(p.names()[1], "part1.bin");
        assert_eq!(p.len(), 3);
    }

    #[test]
    fn odd_reports_neither_overshoot_nor_panic() {
        let mut p = Progress::new(parts(&[10, 10]));
        p.report(0, 50.0, 10.0);
        assert_eq!(p.part(0), 1.0);
        p.report(1, 0.0, 0.0);
        assert_eq!(p.part(1), 1.0);
        p.report(7, 1.0, 2.0);
        assert_eq!(p.part(7), 0.0);
        assert_eq!(p.overall(), 1.0);
        assert_eq!(Progress::new(vec![]).overall(), 0.0);
    }
}
