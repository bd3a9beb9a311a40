//! Broad phase: a uniform grid over the arena that finds the bodies near a point without
//! looking at every body.
//!
//! Each body (robot or object) is linked into the cell of its centre; the lists are doubly
//! linked, so moving a body to another cell costs O(1). A query visits the cells of a
//! square around a point and hands every body linked there to the caller, in no particular
//! order: the grid only finds *candidates* (a superset of the bodies within the square);
//! the callers then apply exactly the tests of the all-pairs code and combine the results
//! in an order-independent way (minimum index, minimum distance), which is why the grid
//! gives the same bits as testing every body.
//!
//! Cell coordinates are a monotone function of the position, clamped to the grid, so a body
//! slightly outside the arena (within the contact tolerance) is still found. Never does IO.
//! Only the positional index (`near`) asks it; nothing else names it.

/// No body: end of a cell's list.
const NONE: u32 = u32::MAX;
/// Upper bound on the number of cells; a larger arena gets larger cells.
const MAX_CELLS: f64 = (1u64 << 22) as f64;

/// Bodies linked into the cells of a uniform grid over [0, lx] × [0, ly].
#[derive(Clone, Debug, Default)]
pub(crate) struct Grid {
    /// 1 / cell size, 1/m.
    inv: f64,
    nx: usize,
    ny: usize,
    /// First body of each cell (row-major, x fastest).
    head: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
    /// Cell of each body.
    cell: Vec<u32>,
}

impl Grid {
    /// An empty grid of square cells of at least `cell` m over [0, lx] × [0, ly].
    pub(crate) fn new(cell: f64, lx: f64, ly: f64) -> Grid {
        let mut cs = cell;
        if (lx / cs).ceil() * (ly / cs).ceil() > MAX_CELLS {
            cs = (lx * ly / MAX_CELLS).sqrt() * 1.01;
        }
        let nx = ((lx / cs).ceil() as usize).max(1);
        let ny = ((ly / cs).ceil() as usize).max(1);
        Grid {
            inv: 1.0 / cs,
            nx,
            ny,
            head: vec![NONE; nx * ny],
            ..Grid::default()
        }
    }

    /// Number of bodies linked in.
    pub(crate) fn len(&self) -> usize {
        self.cell.len()
    }

    #[inline]
    fn coord(&self, v: f64, n: usize) -> usize {
        // `as` truncates (monotone) and saturates; NaN gives 0.
        ((v * self.inv) as i64).clamp(0, n as i64 - 1) as usize
    }

    #[inline]
    fn cell_of(&self, x: f64, y: f64) -> u32 {
        (self.coord(y, self.ny) * self.nx + self.coord(x, self.nx)) as u32
    }

    #[inline]
    fn link(&mut self, i: usize, c: u32) {
        let h = self.head[c as usize];
        self.next[i] = h;
        self.prev[i] = NONE;
        if h != NONE {
            self.prev[h as usize] = i as u32;
        }
        self.head[c as usize] = i as u32;
        self.cell[i] = c;
    }

    #[inline]
    fn unlink(&mut self, i: usize) {
        let (p, n) = (self.prev[i], self.next[i]);
        if p == NONE {
            self.head[self.cell[i] as usize] = n;
        } else {
            self.next[p as usize] = n;
        }
        if n != NONE {
            self.prev[n as usize] = p;
        }
    }

    /// Links bodies 0.. at the given centres, replacing the previous content.
    pub(crate) fn rebuild(&mut self, centres: impl ExactSizeIterator<Item = (f64, f64)>) {
        self.head.fill(NONE);
        let n = centres.len();
        self.next.clear();
        self.next.resize(n, NONE);
        self.prev.clear();
        self.prev.resize(n, NONE);
        self.cell.clear();
        self.cell.resize(n, 0);
        for (i, (x, y)) in centres.enumerate() {
            let c = self.cell_of(x, y);
            self.link(i, c);
        }
    }

    /// Body `i` is now centred at (x, y).
    #[inline]
    pub(crate) fn update(&mut self, i: usize, x: f64, y: f64) {
        let c = self.cell_of(x, y);
        if c != self.cell[i] {
            self.unlink(i);
            self.link(i, c);
        }
    }

    /// Calls `f` with every body whose centre's cell meets the square of half-side `half`
    /// around (x, y): all bodies with |bx − x| ≤ half and |by − y| ≤ half, and some more.
    #[inline]
    pub(crate) fn for_each_near(&self, x: f64, y: f64, half: f64, mut f: impl FnMut(usize)) {
        let (x0, x1) = (self.coord(x - half, self.nx), self.coord(x + half, self.nx));
        let (y0, y1) = (self.coord(y - half, self.ny), self.coord(y + half, self.ny));
        for cy in y0..=y1 {
            let row = cy * self.nx;
            for cx in x0..=x1 {
                let mut b = self.head[row + cx];
                while b != NONE {
                    f(b as usize);
                    b = self.next[b as usize];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Grid;

    use rand::{RngExt, SeedableRng};

    #[test]
    fn queries_find_every_body_in_the_square_after_moves() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (lx, ly) = (7.5, 40.0);
        let mut pos: Vec<(f64, f64)> = (0..500)
            .map(|_| {
                (
                    rng.random_range(-0.1..lx + 0.1),
                    rng.random_range(-0.1..ly + 0.1),
                )
            })
            .collect();
        let mut g = Grid::new(0.47, lx, ly);
        g.rebuild(pos.iter().copied());
        for round in 0..200 {
            // Move a few bodies, some far.
            for _ in 0..20 {
                let i = rng.random_range(0..pos.len());
                let step = if round % 3 == 0 { 5.0 } else { 0.3 };
                pos[i].0 = (pos[i].0 + rng.random_range(-step..step)).clamp(-0.1, lx + 0.1);
                pos[i].1 = (pos[i].1 + rng.random_range(-step..step)).clamp(-0.1, ly + 0.1);
                g.update(i, pos[i].0, pos[i].1);
            }
            let (x, y) = (rng.random_range(0.0..lx), rng.random_range(0.0..ly));
            let half = rng.random_range(0.0..1.5);
            let mut found = vec![false; pos.len()];
            g.for_each_near(x, y, half, |i| {
                assert!(!found[i], "body {i} reported twice");
                found[i] = true;
            });
            for (i, &(bx, by)) in pos.iter().enumerate() {
                if (bx - x).abs() <= half && (by - y).abs() <= half {
                    assert!(
                        found[i],
                        "body {i} at ({bx}, {by}) missed near ({x}, {y}) ± {half}"
                    );
                }
            }
        }
        assert_eq!(g.len(), 500);
    }
}
