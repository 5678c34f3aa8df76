//! `--shard I/N`: one of N deterministic, disjoint parts of a batch.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Shard `index` of `count` (1-based: `1 <= index <= count`), as given by `--shard I/N`.
///
/// The planned trials, sorted by path, are dealt round-robin: shard I takes the trials at
/// positions I, I + N, I + 2N, ... (counting from 1). The parts are disjoint, their union is
/// the whole plan, their sizes differ by at most one, and the same inputs always give the
/// same parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Shard {
    /// Which part, from 1 to `count`.
    pub index: usize,
    /// How many parts.
    pub count: usize,
}

/// Why a `--shard` value was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShardError {
    /// Not two whole numbers separated by `/`.
    Malformed(String),
    /// N is 0.
    NoShards,
    /// I is 0 or greater than N.
    OutOfRange {
        /// The I given.
        index: usize,
        /// The N given.
        count: usize,
    },
}

impl fmt::Display for ShardError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ShardError::Malformed(s) => {
                write!(f, "expected I/N, two whole numbers such as 3/8, got {s:?}")
            }
            ShardError::NoShards => write!(f, "N, the number of shards, must be at least 1"),
            ShardError::OutOfRange { index, count } => write!(
                f,
                "shard {index}/{count}: I must be from 1 to N (shards count from 1; with a \
                 0-based task id pass $((ID + 1))/{count})"
            ),
        }
    }
}

impl std::error::Error for ShardError {}

impl FromStr for Shard {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let malformed = || ShardError::Malformed(s.to_string());
        let (i, n) = s.trim().split_once('/').ok_or_else(malformed)?;
        let number = |t: &str| {
            let t = t.trim();
            if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
                return Err(malformed());
            }
            t.parse::<usize>().map_err(|_| malformed())
        };
        let (index, count) = (number(i)?, number(n)?);
        if count == 0 {
            return Err(ShardError::NoShards);
        }
        if index == 0 || index > count {
            return Err(ShardError::OutOfRange { index, count });
        }
        Ok(Shard { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Whether the trial at `position` (0-based) of the sorted plan belongs to this shard.
    pub fn contains(&self, position: usize) -> bool {
        position % self.count == self.index - 1
    }

    /// This shard's part of `sorted`, which must already be in the plan's sorted order.
    pub fn take<T>(&self, sorted: Vec<T>) -> Vec<T> {
        sorted
            .into_iter()
            .enumerate()
            .filter(|(p, _)| self.contains(*p))
            .map(|(_, t)| t)
            .collect()
    }

    /// How many of a plan of `planned` trials this shard takes.
    pub fn size(&self, planned: usize) -> usize {
        (planned + self.count - self.index) / self.count
    }

    /// The stem of this shard's report files: `batch-report.shard-I-of-N`.
    pub fn report_stem(&self) -> String {
        format!("batch-report.shard-{}-of-{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_i_of_n_and_refuses_the_rest() {
        assert_eq!("3/8".parse(), Ok(Shard { index: 3, count: 8 }));
        assert_eq!(" 1 / 1 ".parse(), Ok(Shard { index: 1, count: 1 }));
        assert_eq!("8/8".parse::<Shard>().unwrap().to_string(), "8/8");
        assert_eq!(
            "0/8".parse::<Shard>(),
            Err(ShardError::OutOfRange { index: 0, count: 8 })
        );
        assert_eq!(
            "9/8".parse::<Shard>(),
            Err(ShardError::OutOfRange { index: 9, count: 8 })
        );
        assert_eq!("1/0".parse::<Shard>(), Err(ShardError::NoShards));
        for bad in [
            "", "3", "3/", "/8", "a/8", "3/b", "-1/8", "+1/8", "1.5/8", "1/8/2", "3 8",
        ] {
            assert_eq!(
                bad.parse::<Shard>(),
                Err(ShardError::Malformed(bad.into())),
                "{bad:?}"
            );
        }
        let e = "0/4".parse::<Shard>().unwrap_err().to_string();
        assert!(
            e.contains("from 1 to N") && e.contains("$((ID + 1))/4"),
            "{e}"
        );
    }

    #[test]
    fn shards_partition_the_sorted_plan_for_1_to_7() {
        let paths: Vec<String> = (0..23)
            .map(|i| format!("data/s{:02}/t.c3d", (i * 7) % 23))
            .collect();
        let mut sorted = paths.clone();
        sorted.sort();
        for count in 1..=7 {
            let parts: Vec<Vec<String>> = (1..=count)
                .map(|index| Shard { index, count }.take(sorted.clone()))
                .collect();
            let mut union: Vec<String> = parts.concat();
            assert_eq!(union.len(), sorted.len(), "N = {count}: no overlap");
            union.sort();
            union.dedup();
            assert_eq!(union, sorted, "N = {count}: the union is the whole plan");
            let sizes: Vec<usize> = parts.iter().map(Vec::len).collect();
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1, "N = {count}: balanced within one, {sizes:?}");
            for (k, part) in parts.iter().enumerate() {
                let shard = Shard {
                    index: k + 1,
                    count,
                };
                assert_eq!(part.len(), shard.size(sorted.len()));
                assert_eq!(*part, shard.take(sorted.clone()), "deterministic");
            }
        }
        // More shards than trials: the extra shards are empty, the others one trial each.
        let sizes: Vec<usize> = (1..=5)
            .map(|index| Shard { index, count: 5 }.size(3))
            .collect();
        assert_eq!(sizes, [1, 1, 1, 0, 0]);
    }
}
