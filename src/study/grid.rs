//! Direction grids: angle lists (`0:85:5`, `0,45,90`, `30`) and the θ × φ product, with shards.

use serde::{Deserialize, Serialize};

use crate::direction::Direction;
use crate::error::{Error, Param, Result};

/// Parses `START:STOP:STEP` (inclusive of STOP when it falls on the grid) or a comma list.
/// `param` names the list in errors.
pub fn parse_angles(param: Param, s: &str) -> Result<Vec<f64>> {
    let bad = |why: &str| Error::param(param, s, why);
    let s = s.trim();
    if s.is_empty() {
        return Err(bad(
            "expected START:STOP:STEP or a comma-separated list of degrees",
        ));
    }
    if s.contains(':') {
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("a range is START:STOP:STEP"));
        }
        let v: Vec<f64> = parts
            .iter()
            .map(|p| p.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad("range bounds must be numbers"))?;
        let (a, b, step) = (v[0], v[1], v[2]);
        if !(a.is_finite() && b.is_finite() && step.is_finite() && step > 0.0 && b >= a) {
            return Err(bad("a range needs START ≤ STOP and a positive STEP"));
        }
        let n = ((b - a) / step + 1e-9).floor() as usize;
        if n > 100_000 {
            return Err(bad("more than 100000 angles"));
        }
        return Ok((0..=n).map(|k| a + k as f64 * step).collect());
    }
    s.split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad("every angle must be a finite number"))
        })
        .collect()
}

/// The directions of a sweep: φ-major (all θ for the first φ, then the next), each validated.
pub fn directions(thetas: &[f64], phis: &[f64]) -> Result<Vec<Direction>> {
    if thetas.is_empty() || phis.is_empty() {
        let (p, which) = if thetas.is_empty() {
            (Param::Thetas, "θ")
        } else {
            (Param::Phis, "φ")
        };
        return Err(Error::param(
            p,
            "",
            format!("no {which} given: a run needs a direction"),
        ));
    }
    let mut out = Vec::with_capacity(thetas.len() * phis.len());
    for &p in phis {
        for &t in thetas {
            out.push(Direction::new(t, p)?);
        }
    }
    Ok(out)
}

/// One slice of a sweep, `index` of `count` (0-based): the directions k with k mod count = index
/// (round-robin, so that cheap and expensive θ spread evenly over a cluster array job).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    pub fn parse(s: &str) -> Result<Shard> {
        let bad = || {
            Error::param(
                Param::Shard,
                s,
                "expected I/N with 0 ≤ I < N (e.g. $SLURM_ARRAY_TASK_ID/8)",
            )
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || i >= n {
            return Err(bad());
        }
        Ok(Shard { index: i, count: n })
    }

    pub fn takes(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_lists() {
        assert_eq!(parse_angles(Param::Thetas, "0:85:5").unwrap().len(), 18);
        assert_eq!(
            parse_angles(Param::Thetas, "0:10:5").unwrap(),
            vec![0.0, 5.0, 10.0]
        );
        assert_eq!(
            parse_angles(Param::Phis, "0, 45,90").unwrap(),
            vec![0.0, 45.0, 90.0]
        );
        assert_eq!(parse_angles(Param::Phis, "30").unwrap(), vec![30.0]);
        for bad in ["", "a", "0:1", "5:0:1", "0:10:0", "1,x"] {
            assert!(parse_angles(Param::Thetas, bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn shards_partition_the_directions() {
        let s: Vec<Shard> = (0..3)
            .map(|i| Shard::parse(&format!("{i}/3")).unwrap())
            .collect();
        for k in 0..20 {
            assert_eq!(s.iter().filter(|sh| sh.takes(k)).count(), 1);
        }
        for bad in ["3/3", "1", "a/2", "0/0"] {
            assert!(Shard::parse(bad).is_err());
        }
    }
}
