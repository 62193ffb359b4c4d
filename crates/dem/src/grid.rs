//! The frozen bed as data: a static uniform grid over the fixed spheres, built once and queried
//! only around mobile bodies, so a query costs the same whatever the size of the bed.

use glam::DVec3;

/// Fixed spheres in a compressed uniform grid (cell lists stored contiguously).
#[derive(Debug, Clone)]
pub struct StaticGrid {
    origin: DVec3,
    cell: f64,
    dims: [usize; 3],
    /// `starts[c]..starts[c + 1]` indexes `items` for cell c.
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl StaticGrid {
    /// Bins sphere centres in cells of side `cell` (> 0; the caller picks ~ the largest diameter).
    pub fn new(centres: &[DVec3], cell: f64) -> Self {
        let cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            1.0
        };
        if centres.is_empty() {
            return Self {
                origin: DVec3::ZERO,
                cell,
                dims: [1, 1, 1],
                starts: vec![0, 0],
                items: vec![],
            };
        }
        let (mut lo, mut hi) = (centres[0], centres[0]);
        for c in centres {
            lo = lo.min(*c);
            hi = hi.max(*c);
        }
        // Cap the cell count near the sphere count so memory stays O(n).
        let mut cell = cell;
        let count = |cell: f64| {
            let e = (hi - lo) / cell;
            [e.x as usize + 1, e.y as usize + 1, e.z as usize + 1]
        };
        let mut dims = count(cell);
        while (dims[0] as u128) * (dims[1] as u128) * (dims[2] as u128)
            > 2 * centres.len() as u128 + 64
        {
            cell *= 1.5;
            dims = count(cell);
        }
        let n_cells = dims[0] * dims[1] * dims[2];
        let index = |p: DVec3| {
            let q = (p - lo) / cell;
            let c = |v: f64, d: usize| (v.max(0.0) as usize).min(d - 1);
            (c(q.z, dims[2]) * dims[1] + c(q.y, dims[1])) * dims[0] + c(q.x, dims[0])
        };
        let mut counts = vec![0u32; n_cells + 1];
        for c in centres {
            counts[index(*c) + 1] += 1;
        }
        for k in 1..=n_cells {
            counts[k] += counts[k - 1];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; centres.len()];
        for (i, c) in centres.iter().enumerate() {
            let k = index(*c);
            items[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        Self {
            origin: lo,
            cell,
            dims,
            starts: counts,
            items,
        }
    }

    /// Calls `visit` with every sphere whose centre lies within the cells overlapping the cube of
    /// half-side `reach` around `p` (a superset of those within `reach`).
    pub fn for_each_near(&self, p: DVec3, reach: f64, mut visit: impl FnMut(u32)) {
        let lo = ((p - reach - self.origin) / self.cell).floor();
        let hi = ((p + reach - self.origin) / self.cell).floor();
        let clamp = |v: f64, d: usize| -> Option<usize> {
            if v < 0.0 {
                Some(0)
            } else if v >= d as f64 {
                None
            } else {
                Some(v as usize)
            }
        };
        let range = |a: f64, b: f64, d: usize| -> Option<(usize, usize)> {
            if b < 0.0 || a >= d as f64 {
                return None;
            }
            Some((clamp(a, d)?, (b.min(d as f64 - 1.0)) as usize))
        };
        let (Some(x), Some(y), Some(z)) = (
            range(lo.x, hi.x, self.dims[0]),
            range(lo.y, hi.y, self.dims[1]),
            range(lo.z, hi.z, self.dims[2]),
        ) else {
            return;
        };
        for k in z.0..=z.1 {
            for j in y.0..=y.1 {
                let row = (k * self.dims[1] + j) * self.dims[0];
                let (a, b) = (
                    self.starts[row + x.0] as usize,
                    self.starts[row + x.1 + 1] as usize,
                );
                for &i in &self.items[a..b] {
                    visit(i);
                }
            }
        }
    }

    /// Heap bytes held by the grid.
    pub fn heap_bytes(&self) -> usize {
        4 * (self.starts.capacity() + self.items.capacity())
    }
}
