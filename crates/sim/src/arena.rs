//! The four areas of the arena and the geometry of its walls.
//!
//! Areas are bands along x: nest – cache – slope – source. A body is *in* an area when its
//! centre is. Never does IO.

use serde::{Deserialize, Serialize};

use crate::params::ArenaParams;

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
    #[inline]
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
/// [0, lx] × [0, ly] to its boundary.
#[inline]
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

/// Distance along the unit ray from `o` to the circle (c, r), or `None` when it misses.
/// A ray starting inside the circle hits at distance 0.
#[inline]
pub(crate) fn ray_to_circle(
    ox: f64,
    oy: f64,
    ux: f64,
    uy: f64,
    cx: f64,
    cy: f64,
    r: f64,
) -> Option<f64> {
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
