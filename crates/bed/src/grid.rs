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
        let mut cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            extent.max_element().max(1.0)
        };
        let max_cells = 2.0 * n as f64 + 64.0;
        let dims_for =
            |cell: f64| -> [f64; 3] { (extent / cell).floor().to_array().map(|d| d + 1.0) };
        let mut dims = dims_for(cell);
        while dims[0] * dims[1] * dims[2] > max_cells {
            cell *= 1.5;
            dims = dims_for(cell);
        }
        let dims = dims.map(|d| d as usize);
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
