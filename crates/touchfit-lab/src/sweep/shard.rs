//! One part of a sweep split across machines: shard K of N runs the trials i with
//! i mod N = K. Trial i's draw comes from its own random stream ([`super::draw`]), so a
//! shard's rows are the very rows an unsharded sweep computes for those trials.

use crate::LabError;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Shard `index` of `count` (0 <= index < count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K: this shard's number, from 0.
    pub index: usize,
    /// N: how many shards the sweep is split into.
    pub count: usize,
}

impl Shard {
    /// A shard, checked: `count` >= 1 and `index` < `count`.
    pub fn new(index: usize, count: usize) -> Result<Shard, LabError> {
        if count == 0 {
            return Err(shard_error(format!(
                "{index}/{count}: the number of shards N must be at least 1"
            )));
        }
        if index >= count {
            return Err(shard_error(format!(
                "{index}/{count}: the shard number K must be in 0..{count} (0 <= K < N)"
            )));
        }
        Ok(Shard { index, count })
    }

    /// Whether trial `trial` belongs to this shard (`trial mod N == K`).
    #[must_use]
    pub fn holds(&self, trial: usize) -> bool {
        trial % self.count == self.index
    }

    /// How many of the trials 0..`trials` this shard runs.
    #[must_use]
    pub fn len_of(&self, trials: usize) -> usize {
        (0..trials).filter(|&i| self.holds(i)).count()
    }
}

fn shard_error(message: String) -> LabError {
    LabError::Argument {
        argument: "--shard",
        message,
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = LabError;

    /// Parses `K/N`, e.g. `0/3`.
    fn from_str(s: &str) -> Result<Shard, LabError> {
        let Some((k, n)) = s.split_once('/') else {
            return Err(shard_error(format!(
                "{s:?} is not K/N (e.g. 0/3: the first of three shards)"
            )));
        };
        let num = |part: &str, what: &str| {
            part.trim().parse::<usize>().map_err(|_| {
                shard_error(format!("{s:?}: {what} {part:?} is not a whole number >= 0"))
            })
        };
        Shard::new(num(k, "K")?, num(n, "N")?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_k_of_n_and_names_what_is_wrong() {
        assert_eq!(
            "1/3".parse::<Shard>().unwrap(),
            Shard { index: 1, count: 3 }
        );
        assert_eq!(Shard::new(2, 3).unwrap().to_string(), "2/3");
        for (text, needle) in [
            ("3", "not K/N"),
            ("3/3", "0 <= K < N"),
            ("0/0", "at least 1"),
            ("a/3", "K \"a\""),
            ("1/-2", "N \"-2\""),
        ] {
            let e = text.parse::<Shard>().unwrap_err().to_string();
            assert!(
                e.starts_with("--shard") && e.contains(needle),
                "{text}: {e}"
            );
        }
    }

    #[test]
    fn the_shards_of_a_sweep_partition_its_trials() {
        let n = 4;
        for trial in 0..50 {
            let owners = (0..n).filter(|&k| Shard::new(k, n).unwrap().holds(trial));
            assert_eq!(owners.count(), 1, "trial {trial}");
        }
        let sizes: Vec<usize> = (0..n)
            .map(|k| Shard::new(k, n).unwrap().len_of(10))
            .collect();
        assert_eq!(sizes, [3, 3, 2, 2]);
    }
}
