//! The four areas of the arena and the geometry of its walls.
//!
//! Areas are bands along x: nest – cache – slope – source. A body is *in* an area when its
//! centre is. Never does IO.

use serde::{Deserialize, Serialize};

use crate::params::ArenaParams;

/// The angle `a` wrapped into (−π, π].
#[inline(always)]
pub(crate) fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > PI {
        a - TAU * ((a + PI) / TAU).floor()
    } else if a <= -PI {
        a + TAU * ((PI - a) / TAU).floor()
    } else {
        a
    }
}

/// One of the four areas along the arena's length, in order of increasing x.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Area {
    /// x ∈ [0, nest_end): where the objects must end up; the lights are behind its wall.
    Nest,
    /// x ∈ [nest_end, cache_end): flat band where sliding objects come to rest.
    Cache,
    /// x ∈ [cache_end, slope_end): rises towards the source; free objects slide down.
    Slope,
    /// x ∈ [slope_end, length]: where the objects start.
    Source,
}

impl Area {
    /// All areas in order along x.
    pub const ALL: [Area; 4] = [Area::Nest, Area::Cache, Area::Slope, Area::Source];

    /// Index along x: nest 0, cache 1, slope 2, source 3.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The area with index `i` (0..4).
    pub fn from_index(i: usize) -> Area {
        Area::ALL[i.min(3)]
    }

    /// Distance between two areas: the difference of their indices.
    pub fn distance(self, other: Area) -> usize {
        self.index().abs_diff(other.index())
    }

    /// Lower-case name, as in configuration files and CSV headers.
    pub fn name(self) -> &'static str {
        match self {
            Area::Nest => "nest",
            Area::Cache => "cache",
            Area::Slope => "slope",
            Area::Source => "source",
        }
    }
}

impl std::fmt::Display for Area {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl ArenaParams {
    /// The area containing abscissa `x`, m (values outside the arena map to the end areas).
    #[inline(always)]
    pub fn area_of(&self, x: f64) -> Area {
        if x < self.nest_end {
            Area::Nest
        } else if x < self.cache_end {
            Area::Cache
        } else if x < self.slope_end {
            Area::Slope
        } else {
            Area::Source
        }
    }

    /// The x interval `[start, end)` of an area, m.
    pub fn x_range(&self, area: Area) -> (f64, f64) {
        match area {
            Area::Nest => (0.0, self.nest_end),
            Area::Cache => (self.nest_end, self.cache_end),
            Area::Slope => (self.cache_end, self.slope_end),
            Area::Source => (self.slope_end, self.length),
        }
    }
}

/// Distance along the unit ray (ox, oy) + t·(ux, uy) from a point inside the box
/// [0, lx] × [0, ly] to its boundary (the reference for [`ray_to_walls_within`]).
#[cfg(test)]
pub(crate) fn ray_to_walls(ox: f64, oy: f64, ux: f64, uy: f64, lx: f64, ly: f64) -> f64 {
    let tx = if ux > 1e-12 {
        (lx - ox) / ux
    } else if ux < -1e-12 {
        -ox / ux
    } else {
        f64::INFINITY
    };
    let ty = if uy > 1e-12 {
        (ly - oy) / uy
    } else if uy < -1e-12 {
        -oy / uy
    } else {
        f64::INFINITY
    };
    tx.min(ty).max(0.0)
}

/// [`ray_to_walls`] where only distances up to `range` matter: returns exactly the same
/// value when that is ≤ `range`, else some value > `range` (a wall more than 2·`range`
/// away along an axis is not divided out: rounding cannot bring its quotient to `range`).
#[inline(always)]
pub(crate) fn ray_to_walls_within(
    ox: f64,
    oy: f64,
    ux: f64,
    uy: f64,
    lx: f64,
    ly: f64,
    range: f64,
) -> f64 {
    let far = 2.0 * range;
    let tx = if ux > 1e-12 {
        let n = lx - ox;
        if n > far * ux {
            f64::INFINITY
        } else {
            n / ux
        }
    } else if ux < -1e-12 {
        if ox > far * -ux {
            f64::INFINITY
        } else {
            -ox / ux
        }
    } else {
        f64::INFINITY
    };
    let ty = if uy > 1e-12 {
        let n = ly - oy;
        if n > far * uy {
            f64::INFINITY
        } else {
            n / uy
        }
    } else if uy < -1e-12 {
        if oy > far * -uy {
            f64::INFINITY
        } else {
            -oy / uy
        }
    } else {
        f64::INFINITY
    };
    tx.min(ty).max(0.0)
}

/// Distance along the unit ray from `o` to the circle (c, r), or `None` when it misses.
/// A ray starting inside the circle hits at distance 0. (The IR and LiDAR rule for a
/// round body, at both fidelity levels.)
#[inline(always)]
pub fn ray_to_circle(ox: f64, oy: f64, ux: f64, uy: f64, cx: f64, cy: f64, r: f64) -> Option<f64> {
    let wx = cx - ox;
    let wy = cy - oy;
    let c2 = wx * wx + wy * wy - r * r;
    if c2 <= 0.0 {
        return Some(0.0);
    }
    let b = wx * ux + wy * uy;
    if b <= 0.0 {
        return None;
    }
    let disc = b * b - c2;
    if disc < 0.0 {
        return None;
    }
    Some(b - disc.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn walls_within_range_equal_the_full_computation() {
        let (lx, ly) = (7.5, 4.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut close = 0;
        for _ in 0..200_000 {
            let (ox, oy) = (rng.random_range(0.0..lx), rng.random_range(0.0..ly));
            let a: f64 = rng.random_range(-3.2..3.2);
            let (ux, uy) = (a.cos(), a.sin());
            let range = rng.random_range(0.01..1.0);
            let full = ray_to_walls(ox, oy, ux, uy, lx, ly);
            let within = ray_to_walls_within(ox, oy, ux, uy, lx, ly, range);
            if full <= range {
                assert_eq!(within.to_bits(), full.to_bits(), "({ox}, {oy}) along {a}");
                close += 1;
            } else {
                assert!(within > range, "({ox}, {oy}) along {a}: {within} vs {full}");
            }
        }
        assert!(close > 1000, "the close case was exercised {close} times");
        // Axis-aligned rays and rays from the walls themselves.
        for (ox, oy, ux, uy) in [
            (0.0, 1.0, -1.0, 0.0),
            (7.5, 2.0, 1.0, 0.0),
            (3.0, 0.1, 0.0, -1.0),
        ] {
            assert_eq!(
                ray_to_walls_within(ox, oy, ux, uy, lx, ly, 0.2).to_bits(),
                ray_to_walls(ox, oy, ux, uy, lx, ly).to_bits()
            );
        }
    }
}
