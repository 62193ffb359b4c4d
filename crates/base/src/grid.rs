//! A uniform grid of points, built once by counting sort, for neighbour queries in O(1) each:
//! the frozen bed of the DEM (queried around mobile grains), overlap checks and pocket searches
//! of the bed builder.

use glam::DVec3;

/// The memory a grid needs could not be reserved ([`Grid::try_new`], [`Grid::try_rebuild`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutOfMemory {
    /// Bytes asked for: 4 a point twice (items, each point's cell) and 4 a cell.
    pub bytes: u128,
}

impl std::fmt::Display for OutOfMemory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "cannot reserve {} bytes for a neighbour grid",
            self.bytes
        )
    }
}

impl std::error::Error for OutOfMemory {}

/// Points binned into cubic cells; `items[start[c]..start[c + 1]]` are the points of cell `c`,
/// in ascending index order, and cells are laid out x fastest, then y, then z.
#[derive(Debug, Clone, Default)]
pub struct Grid {
    lo: DVec3,
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
    /// Each point's cell, kept between rebuilds so that a warm rebuild does not allocate.
    cell_of: Vec<u32>,
}

impl Grid {
    /// Bins points `0..n` (`point(i)`) into cells of edge at least `cell` (the caller picks
    /// about the largest diameter; a cell that is not finite and > 0 becomes the whole extent).
    /// The edge is enlarged by factors of 1.5 until there are at most 2n + 64 cells, so memory
    /// stays O(n) whatever the spread of the points. `n` must fit in `u32`. Aborts, as any
    /// allocation does, when the memory cannot be had; [`Grid::try_new`] returns an error.
    pub fn new(n: usize, point: impl Fn(usize) -> DVec3, cell: f64) -> Grid {
        let mut grid = Grid::default();
        grid.rebuild(n, point, cell);
        grid
    }

    /// [`Grid::new`], but memory the machine cannot give is an error rather than an abort: for
    /// a grid sized by a user's input (a bed of 10⁸ spheres needs ~2 GB of grid), where an
    /// abort would end the program without saying which input asked for too much.
    pub fn try_new(
        n: usize,
        point: impl Fn(usize) -> DVec3,
        cell: f64,
    ) -> Result<Grid, OutOfMemory> {
        let mut grid = Grid::default();
        grid.try_rebuild(n, point, cell)?;
        Ok(grid)
    }

    /// Bins a new set of points as [`Grid::new`] does, reusing this grid's memory: moving
    /// bodies rebin often, and once the buffers are large enough a rebuild allocates nothing.
    pub fn rebuild(&mut self, n: usize, point: impl Fn(usize) -> DVec3, cell: f64) {
        self.layout(n, &point, cell);
        self.fill(n, &point);
    }

    /// [`Grid::rebuild`], reserving the memory first and returning an error when it cannot be
    /// had; the grid is then left as [`Grid::default()`], which must be rebuilt before it is
    /// queried. The cells and their order are those of [`Grid::rebuild`].
    pub fn try_rebuild(
        &mut self,
        n: usize,
        point: impl Fn(usize) -> DVec3,
        cell: f64,
    ) -> Result<(), OutOfMemory> {
        // After a clear, `try_reserve_exact(k)` makes room for k elements, so `fill` only writes
        // into reserved memory. The two arrays of n come first: an impossible n fails before
        // the points are scanned.
        let reserve = |v: &mut Vec<u32>, k: usize| {
            v.clear();
            v.try_reserve_exact(k).is_ok()
        };
        let mut ncells = 0;
        let reserved = reserve(&mut self.cell_of, n) && reserve(&mut self.items, n) && {
            ncells = self.layout(n, &point, cell);
            reserve(&mut self.start, ncells + 1)
        };
        if !reserved {
            // Nothing half-built is left behind, and what was reserved is given back.
            *self = Grid::default();
            // The cells are at most 2n + 64, and that is the count until the layout is known.
            let cells = if ncells == 0 {
                2 * n as u128 + 64
            } else {
                ncells as u128
            };
            return Err(OutOfMemory {
                bytes: 4 * (2 * n as u128 + cells + 1),
            });
        }
        self.fill(n, &point);
        Ok(())
    }

    /// Chooses the box, the cell edge and the cells along each axis for points `0..n` (see
    /// [`Grid::new`]); returns the number of cells. Allocates nothing.
    fn layout(&mut self, n: usize, point: &impl Fn(usize) -> DVec3, cell: f64) -> usize {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for i in 0..n {
            let p = point(i);
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if n == 0 {
            lo = DVec3::ZERO;
            hi = DVec3::ZERO;
        }
        let extent = hi - lo;
        let max_cells = 2 * n + 64;
        let mut cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            extent.max_element().max(1.0)
        };
        let dims_for =
            |cell: f64| -> [f64; 3] { (extent / cell).floor().to_array().map(|d| d + 1.0) };
        let mut dims = dims_for(cell);
        // With a finite extent a growing cell reaches one cell per axis (if the cell overflows
        // to infinity, extent / cell = 0: one cell). An infinite extent (points spread over more
        // than the f64 range, e.g. at ±1e308) gives NaN, handled below.
        while extent.is_finite() && dims[0] * dims[1] * dims[2] > max_cells as f64 {
            cell *= 1.5;
            dims = dims_for(cell);
        }
        // `as usize` saturates and maps NaN to 0; the clamp keeps every axis in [1, max_cells].
        let mut dims = dims.map(|d| (d as usize).clamp(1, max_cells));
        let fits = dims[0]
            .checked_mul(dims[1])
            .and_then(|a| a.checked_mul(dims[2]))
            .is_some_and(|c| c <= max_cells);
        if !extent.is_finite() || !fits {
            // One cell is always correct: every query then scans every point.
            dims = [1; 3];
            cell = f64::INFINITY;
        }
        (self.lo, self.cell, self.dims) = (lo, cell, dims);
        dims[0] * dims[1] * dims[2]
    }

    /// Sorts points `0..n` into the cells [`Grid::layout`] chose (growing the buffers when they
    /// are too small).
    fn fill(&mut self, n: usize, point: &impl Fn(usize) -> DVec3) {
        let ncells = self.dims[0] * self.dims[1] * self.dims[2];
        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.clear();
        cell_of.extend((0..n).map(|i| self.cell_of(point(i)) as u32));
        self.start.clear();
        self.start.resize(ncells + 1, 0);
        for &c in &cell_of {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..ncells {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(n, 0);
        // Fill each cell from its start, moving the starts up, then move them back: no second
        // array of cursors.
        for (i, &c) in cell_of.iter().enumerate() {
            let slot = &mut self.start[c as usize];
            self.items[*slot as usize] = i as u32;
            *slot += 1;
        }
        for c in (1..=ncells).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
        self.cell_of = cell_of;
    }

    /// The grid of a slice of points (see [`Grid::new`]).
    pub fn from_points(points: &[DVec3], cell: f64) -> Grid {
        Grid::new(points.len(), |i| points[i], cell)
    }

    /// Cells along x, y and z.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The cell edge (m; infinite for the one-cell grid of points spread beyond the f64 range).
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Cell coordinate along `axis`, clamped into the grid (NaN to 0). A division, not a
    /// multiplication by the inverse edge: lattice beds put points exactly on cell boundaries,
    /// and the DEM's candidate order (hence its force sums, bit for bit) follows these cells.
    #[inline]
    fn coord(&self, x: f64, axis: usize) -> usize {
        let q = (x - self.lo.to_array()[axis]) / self.cell;
        (q.max(0.0) as usize).min(self.dims[axis] - 1)
    }

    #[inline]
    fn cell_of(&self, p: DVec3) -> usize {
        let [x, y, z] = [self.coord(p.x, 0), self.coord(p.y, 1), self.coord(p.z, 2)];
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    /// The cells `[lo, hi]` along `axis` that overlap the interval `[a, b]` (in cells, floored),
    /// or `None` when it lies wholly outside the grid. NaN ends take the whole axis.
    #[inline]
    fn span(&self, a: f64, b: f64, axis: usize) -> Option<(usize, usize)> {
        let d = self.dims[axis];
        if b < 0.0 || a >= d as f64 {
            return None;
        }
        let lo = if a >= 0.0 { a as usize } else { 0 };
        let hi = if b < d as f64 { b as usize } else { d - 1 };
        Some((lo, hi))
    }

    /// Calls `visit` with every point whose cell overlaps the cube `p ± reach` (a superset of the
    /// points within `reach` of `p`), cell by cell (x fastest) and in index order within a cell.
    #[inline]
    pub fn query(&self, p: DVec3, reach: f64, mut visit: impl FnMut(usize)) {
        let a = ((p - reach - self.lo) / self.cell).floor();
        let b = ((p + reach - self.lo) / self.cell).floor();
        let (Some(x), Some(y), Some(z)) = (
            self.span(a.x, b.x, 0),
            self.span(a.y, b.y, 1),
            self.span(a.z, b.z, 2),
        ) else {
            return;
        };
        for k in z.0..=z.1 {
            for j in y.0..=y.1 {
                let row = (k * self.dims[1] + j) * self.dims[0];
                let (from, to) = (
                    self.start[row + x.0] as usize,
                    self.start[row + x.1 + 1] as usize,
                );
                for &i in &self.items[from..to] {
                    visit(i as usize);
                }
            }
        }
    }

    /// How many points [`Grid::query`] with the same arguments would visit, counted from the
    /// cell starts without visiting them (one subtraction a row of cells): the work of a search
    /// can be known, and refused, before it is done.
    #[inline]
    pub fn query_count(&self, p: DVec3, reach: f64) -> usize {
        let a = ((p - reach - self.lo) / self.cell).floor();
        let b = ((p + reach - self.lo) / self.cell).floor();
        let (Some(x), Some(y), Some(z)) = (
            self.span(a.x, b.x, 0),
            self.span(a.y, b.y, 1),
            self.span(a.z, b.z, 2),
        ) else {
            return 0;
        };
        let mut count = 0;
        for k in z.0..=z.1 {
            for j in y.0..=y.1 {
                let row = (k * self.dims[1] + j) * self.dims[0];
                count += (self.start[row + x.1 + 1] - self.start[row + x.0]) as usize;
            }
        }
        count
    }

    /// Calls `visit` for every non-empty cell with its points (ascending) and the number of
    /// points in the 3 × 3 × 3 cells around it (itself included, clipped at the grid's faces).
    /// A query of reach at most [`Grid::cell`] from a point of the cell spans at most those cells
    /// (up to rounding at a cell face), so this bounds the work of one such query a point from the
    /// cell starts alone — one subtraction a row of cells, no point read — and a search can be
    /// refused before it runs.
    pub fn neighbourhoods(&self, mut visit: impl FnMut(&[u32], usize)) {
        let [nx, ny, nz] = self.dims;
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let c = (z * ny + y) * nx + x;
                    let (from, to) = (self.start[c] as usize, self.start[c + 1] as usize);
                    if from == to {
                        continue;
                    }
                    let (x0, x1) = (x.saturating_sub(1), (x + 1).min(nx - 1));
                    let mut around = 0;
                    for k in z.saturating_sub(1)..=(z + 1).min(nz - 1) {
                        for j in y.saturating_sub(1)..=(y + 1).min(ny - 1) {
                            let row = (k * ny + j) * nx;
                            around += (self.start[row + x1 + 1] - self.start[row + x0]) as usize;
                        }
                    }
                    visit(&self.items[from..to], around);
                }
            }
        }
    }

    /// Heap bytes held by the grid.
    pub fn heap_bytes(&self) -> usize {
        4 * (self.start.capacity() + self.items.capacity() + self.cell_of.capacity())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Stream;

    /// Every point a query must find, by brute force, for points whose extent overflows f64.
    #[test]
    fn points_spread_over_more_than_the_f64_range_get_one_cell() {
        let pts = [
            DVec3::new(1e308, 0.0, 0.0),
            DVec3::new(-1e308, 0.0, 0.0),
            DVec3::new(0.0, -1.7e308, 1.7e308),
        ];
        for cell in [0.008, f64::INFINITY, f64::NAN, 0.0] {
            let g = Grid::from_points(&pts, cell);
            assert_eq!(g.dims, [1, 1, 1]);
            for p in pts {
                let mut found = Vec::new();
                g.query(p, 0.004, |i| found.push(i));
                found.sort_unstable();
                assert_eq!(found, [0, 1, 2]);
            }
        }
    }

    /// `try_new` and `try_rebuild` bin exactly as `new` and `rebuild` do (same cells, same
    /// order), and a reservation that cannot succeed is an error, not an abort, found before
    /// any point is read (the point function here would panic).
    #[test]
    fn fallible_builds_match_and_fail_cleanly() {
        let mut rng = crate::random::Xoshiro256::new(11);
        let pts: Vec<DVec3> = (0..300)
            .map(|_| DVec3::new(rng.uniform(), rng.uniform(), 0.1 * rng.uniform()))
            .collect();
        let g = Grid::from_points(&pts, 0.03);
        let t = Grid::try_new(pts.len(), |i| pts[i], 0.03).unwrap();
        assert_eq!(
            (t.lo, t.cell, t.dims, &t.start, &t.items),
            (g.lo, g.cell, g.dims, &g.start, &g.items)
        );
        let mut r = Grid::from_points(&pts[..5], 1.0);
        r.try_rebuild(pts.len(), |i| pts[i], 0.03).unwrap();
        assert_eq!((&r.start, &r.items), (&g.start, &g.items));
        let n = usize::MAX / 2;
        let e = r
            .try_rebuild(n, |_| panic!("no point is read"), 1.0)
            .unwrap_err();
        assert_eq!(e.bytes, 4 * (4 * n as u128 + 65));
        assert!(e.to_string().starts_with("cannot reserve "), "{e}");
        assert_eq!(r.dims, [0; 3]);
        assert!(Grid::try_new(n, |_| DVec3::ZERO, 1.0).is_err());
    }

    /// A finite but huge extent with a tiny cell stays within the cell budget.
    #[test]
    fn the_cell_budget_holds_for_huge_finite_extents() {
        let pts = [DVec3::ZERO, DVec3::splat(1e300)];
        let g = Grid::from_points(&pts, 1e-300);
        assert!(
            g.dims.iter().product::<usize>() <= 2 * 2 + 64,
            "{:?}",
            g.dims
        );
        let mut found = Vec::new();
        g.query(pts[1], 1.0, |i| found.push(i));
        assert!(found.contains(&1));
    }

    /// Queries find exactly what a brute-force search finds (after the distance filter), in
    /// the documented order, for random clouds and reaches, inside and around the grid.
    #[test]
    fn queries_match_brute_force() {
        let mut rng = crate::random::Xoshiro256::new(7);
        let pts: Vec<DVec3> = (0..500)
            .map(|_| DVec3::new(rng.uniform(), rng.uniform(), 0.2 * rng.uniform()))
            .collect();
        let g = Grid::from_points(&pts, 0.05);
        for _ in 0..200 {
            let p = DVec3::new(
                1.4 * rng.uniform() - 0.2,
                1.4 * rng.uniform() - 0.2,
                0.6 * rng.uniform() - 0.2,
            );
            let reach = 0.2 * rng.uniform();
            let mut found = Vec::new();
            g.query(p, reach, |i| {
                if pts[i].distance(p) < reach {
                    found.push(i);
                }
            });
            found.sort_unstable();
            let brute: Vec<usize> = (0..pts.len())
                .filter(|&i| pts[i].distance(p) < reach)
                .collect();
            assert_eq!(found, brute);
        }
        // A rebuild over other points gives the grid a fresh build gives.
        let mut again = Grid::from_points(&pts[..7], 0.3);
        again.rebuild(pts.len(), |i| pts[i], 0.05);
        assert_eq!(
            (again.start.clone(), again.items.clone()),
            (g.start.clone(), g.items.clone())
        );
        // Far outside: nothing visited at all.
        let mut visited = 0;
        g.query(DVec3::new(0.5, 0.5, 10.0), 0.1, |_| visited += 1);
        assert_eq!(visited, 0);
        assert_eq!(g.query_count(DVec3::new(0.5, 0.5, 10.0), 0.1), 0);
        // A query of reach below the cell edge visits at most the points of the cells around.
        let mut around = vec![0; pts.len()];
        let mut seen = 0;
        g.neighbourhoods(|points, n| {
            for &i in points {
                around[i as usize] = n;
                seen += 1;
            }
        });
        assert_eq!(seen, pts.len());
        for (i, &p) in pts.iter().enumerate() {
            for f in [0.3, 0.999] {
                assert!(g.query_count(p, f * g.cell()) <= around[i], "{i} {f}");
            }
        }
        // `query_count` is the number of points `query` visits, for any query.
        for _ in 0..200 {
            let p = DVec3::new(
                1.6 * rng.uniform() - 0.3,
                1.6 * rng.uniform() - 0.3,
                0.8 * rng.uniform() - 0.3,
            );
            let reach = 0.5 * rng.uniform();
            let mut visited = 0;
            g.query(p, reach, |_| visited += 1);
            assert_eq!(g.query_count(p, reach), visited);
        }
    }
}
