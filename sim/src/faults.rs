//! Faults of the measured output: samples that are dropped (never arrive),
//! bursts of NaN samples (a sensor that reports garbage) and outliers (one
//! sample with a wrong value), applied to `y_k` on its way to the agent in
//! the on-line scenario ([`RunSettings::faults`](crate::simulation::RunSettings::faults)).
//!
//! The plant, its noise and what it records are not affected: the trajectory
//! keeps the true output, so a run with faults and one without are compared
//! on the same plant and noise.

use alloc::vec::Vec;

use crate::noise::Xoshiro256StarStar;

/// A burst of NaN samples: `length` samples from the one at time `start`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Burst {
    /// Time of the first bad sample, in seconds.
    pub start: f64,
    /// Number of bad samples.
    pub length: usize,
}

/// One sample whose every output component reads `value`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outlier {
    /// Time of the sample, in seconds.
    pub time: f64,
    /// What the sensor reports (any f64: a huge or non-finite value counts as
    /// a bad sample for the agent).
    pub value: f64,
}

/// The faults of one run. [`SampleFaults::default`] has none.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SampleFaults {
    /// Probability that a sample is dropped, in `[0, 1]`; each sample is
    /// dropped independently, from a stream seeded by `seed`.
    pub drop_rate: f64,
    /// Seed of the drop decisions (the same seed drops the same samples).
    pub seed: u64,
    /// NaN bursts.
    pub bursts: Vec<Burst>,
    /// Outliers.
    pub outliers: Vec<Outlier>,
}

/// What happens to one sample on its way to the agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SampleFault {
    /// It arrives as measured.
    None,
    /// It does not arrive.
    Dropped,
    /// Every component reads this value (NaN for a burst).
    Replaced(f64),
}

impl SampleFaults {
    /// Whether the run has no faults at all.
    pub fn is_empty(&self) -> bool {
        self.drop_rate <= 0.0 && self.bursts.is_empty() && self.outliers.is_empty()
    }

    /// The fault of each of `steps` samples at sample time `dt`: drops
    /// first, then bursts and outliers (the later entry wins where they
    /// overlap). A time falls on the sample nearest to it.
    pub fn schedule(&self, steps: usize, dt: f64) -> Vec<SampleFault> {
        let mut plan = alloc::vec![SampleFault::None; steps];
        if self.drop_rate > 0.0 {
            let mut rng = Xoshiro256StarStar::from_seed(self.seed);
            for slot in plan.iter_mut() {
                if rng.next_unit() < self.drop_rate {
                    *slot = SampleFault::Dropped;
                }
            }
        }
        let index = |t: f64| (t / dt).round().max(0.0) as usize;
        for burst in &self.bursts {
            let start = index(burst.start);
            for slot in plan.iter_mut().skip(start).take(burst.length) {
                *slot = SampleFault::Replaced(f64::NAN);
            }
        }
        for outlier in &self.outliers {
            if let Some(slot) = plan.get_mut(index(outlier.time)) {
                *slot = SampleFault::Replaced(outlier.value);
            }
        }
        plan
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drops_follow_the_rate_and_the_seed() {
        let faults = SampleFaults { drop_rate: 0.1, seed: 7, ..SampleFaults::default() };
        let plan = faults.schedule(100_000, 0.001);
        let dropped = plan.iter().filter(|f| **f == SampleFault::Dropped).count();
        // Binomial(100 000, 0.1): standard deviation about 95.
        assert!((dropped as f64 - 10_000.0).abs() < 500.0, "{dropped} dropped");
        assert_eq!(plan, faults.schedule(100_000, 0.001), "the same seed drops the same samples");
        let other = SampleFaults { seed: 8, ..faults.clone() }.schedule(100_000, 0.001);
        assert_ne!(plan, other);
    }

    #[test]
    fn bursts_and_outliers_fall_on_their_samples() {
        let faults = SampleFaults {
            bursts: alloc::vec![Burst { start: 0.002, length: 3 }],
            outliers: alloc::vec![Outlier { time: 0.009, value: 5.0 }, Outlier { time: 1.0, value: 1.0 }],
            ..SampleFaults::default()
        };
        let plan = faults.schedule(10, 0.001);
        let nan = |f: &SampleFault| matches!(f, SampleFault::Replaced(v) if v.is_nan());
        assert_eq!(
            plan.iter().map(nan).collect::<Vec<_>>(),
            [false, false, true, true, true, false, false, false, false, false]
        );
        assert_eq!(plan[9], SampleFault::Replaced(5.0));
        assert!(SampleFaults::default().is_empty() && !faults.is_empty());
    }
}
