//! A uniform grid of points, built once by counting sort, for neighbour queries in O(1) each.

use glam::DVec3;

/// Points binned into cubic cells; `items[start[c]..start[c + 1]]` are the points of cell `c`.
pub(crate) struct Grid {
    lo: DVec3,
    inv_cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    /// Bins points `0..n` (`point(i)`, finite) into cells of edge at least `cell`; the edge is
    /// enlarged when needed so that there are at most about 2n + 64 cells. `n` must fit in `u32`.
    pub(crate) fn new(n: usize, point: impl Fn(usize) -> DVec3, cell: f64) -> Grid {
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
        // At most about 2n + 64 cells, so every cell index and count fits in `u32` for every
        // bed below `MAX_SPHERES`.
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
        let ncells = dims[0] * dims[1] * dims[2];
        let inv_cell = 1.0 / cell;
        let mut grid = Grid {
            lo,
            inv_cell,
            dims,
            start: vec![0; ncells + 1],
            items: vec![0; n],
        };
        let cells: Vec<u32> = (0..n).map(|i| grid.cell_of(point(i)) as u32).collect();
        for &c in &cells {
            grid.start[c as usize + 1] += 1;
        }
        for c in 0..ncells {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            let slot = &mut fill[c as usize];
            grid.items[*slot as usize] = i as u32;
            *slot += 1;
        }
        grid
    }

    /// Cell coordinate along `axis`, clamped into the grid.
    #[inline]
    fn coord(&self, x: f64, axis: usize) -> usize {
        let lo = self.lo.to_array()[axis];
        let c = ((x - lo) * self.inv_cell).floor();
        if c.is_nan() || c < 0.0 {
            0
        } else {
            (c as usize).min(self.dims[axis] - 1)
        }
    }

    #[inline]
    fn cell_of(&self, p: DVec3) -> usize {
        let [x, y, z] = [self.coord(p.x, 0), self.coord(p.y, 1), self.coord(p.z, 2)];
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    /// Calls `f` with every point whose cell overlaps the cube `p ± reach` (a superset of the
    /// points within `reach` of `p`).
    #[inline]
    pub(crate) fn query(&self, p: DVec3, reach: f64, mut f: impl FnMut(usize)) {
        let lo = [
            self.coord(p.x - reach, 0),
            self.coord(p.y - reach, 1),
            self.coord(p.z - reach, 2),
        ];
        let hi = [
            self.coord(p.x + reach, 0),
            self.coord(p.y + reach, 1),
            self.coord(p.z + reach, 2),
        ];
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                let row = (z * self.dims[1] + y) * self.dims[0];
                let a = self.start[row + lo[0]] as usize;
                let b = self.start[row + hi[0] + 1] as usize;
                for &i in &self.items[a..b] {
                    f(i as usize);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every point a query must find, by brute force, for points whose extent overflows f64.
    #[test]
    fn points_spread_over_more_than_the_f64_range_get_one_cell() {
        let pts = [
            DVec3::new(1e308, 0.0, 0.0),
            DVec3::new(-1e308, 0.0, 0.0),
            DVec3::new(0.0, -1.7e308, 1.7e308),
        ];
        for cell in [0.008, f64::INFINITY, f64::NAN, 0.0] {
            let g = Grid::new(pts.len(), |i| pts[i], cell);
            assert_eq!(g.dims, [1, 1, 1]);
            for p in pts {
                let mut found = Vec::new();
                g.query(p, 0.004, |i| found.push(i));
                found.sort_unstable();
                assert_eq!(found, [0, 1, 2]);
            }
        }
    }

    /// A finite but huge extent with a tiny cell stays within the cell budget.
    #[test]
    fn the_cell_budget_holds_for_huge_finite_extents() {
        let pts = [DVec3::ZERO, DVec3::splat(1e300)];
        let g = Grid::new(2, |i| pts[i], 1e-300);
        assert!(
            g.dims.iter().product::<usize>() <= 2 * 2 + 64,
            "{:?}",
            g.dims
        );
        let mut found = Vec::new();
        g.query(pts[1], 1.0, |i| found.push(i));
        assert!(found.contains(&1));
    }
}
