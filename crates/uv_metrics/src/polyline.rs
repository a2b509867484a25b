//! Nearest point of the reference polyline (paper Eq. 11, `P_near`), without a quadratic
//! search.
//!
//! # Method
//! The polyline's segments are *sampled* at a spacing of at most `δ` (the mean segment
//! length, so about two samples per segment), and each sample — a point plus the segment it
//! lies on — is filed in a dense uniform grid of cube cells of edge `h ≥ 4δ` (at most
//! `4·segments + 64` cells, compressed-row layout). Every point of a segment lies within
//! `δ/2` of one of its samples, so a segment at distance `d` from a query point `p` has a
//! sample within `d + δ/2` of `p`.
//!
//! A query takes an index hint (the reference point the trajectory point corresponds to):
//! 1. *Window*: the exact distance to the segments on either side of the hint
//!    (`WINDOW` more each way) gives an upper bound `r` (for a trajectory that follows its
//!    reference this is already the answer).
//!    Each point also stores a *clearance*: a lower bound of its distance to all segments
//!    outside its window (computed once through the grid). When `r ≤ clearance − |p − P_hint|`
//!    no other segment can be closer and the query ends here (the common case: two or
//!    three segment distances per query).
//! 2. *Own cell*: when `r` exceeds a cell edge, every segment filed in `p`'s cell tightens
//!    it.
//! 3. *Certificate*: every cell meeting the cube `p ± (r + δ/2)` is scanned; a sample
//!    farther than `r + δ/2` is skipped with three multiplications, the others' segments
//!    are measured exactly. By the bound above no closer segment can be missed, so the
//!    result is the exact nearest point of the whole polyline.
//!
//! Cost: O(1) per query while the point lies within about a cell of the path (the case of
//! any usable trajectory); when the cube would cover more cells than there are segments,
//! the query measures all segments instead (O(n) for that query, never worse).

use nalgebra::Vector3;

/// Segments measured on either side of the hint in step 1.
pub const WINDOW: usize = 1;

/// Result of a nearest-point query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Distance from the query point to the polyline, in the polyline's unit.
    pub distance: f64,
    /// Segment holding the nearest point (`segment` → `segment + 1`).
    pub segment: usize,
    /// Position of the nearest point on that segment, 0..=1.
    pub fraction: f64,
}

/// A polyline with its nearest-point index.
#[derive(Debug, Clone)]
pub struct PolylineIndex {
    points: Vec<Vector3<f64>>,
    /// Sample spacing bound δ.
    spacing: f64,
    origin: Vector3<f64>,
    cell: f64,
    dims: [usize; 3],
    /// Compressed rows: samples of cell c are `samples[cell_start[c]..cell_start[c + 1]]`.
    cell_start: Vec<u32>,
    samples: Vec<(Vector3<f64>, u32)>,
    /// Per point i: a lower bound of the distance from point i to every segment outside
    /// its window (`window(i)`).
    clearance: Vec<f64>,
}

/// Squared distance from `p` to segment `a`→`b` and the fraction of the foot point.
#[inline]
fn segment_distance2(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> (f64, f64) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a + ab * t - p).norm_squared(), t)
}

impl PolylineIndex {
    /// Indexes `points` (at least one; all finite — the caller checks).
    pub fn new(points: Vec<Vector3<f64>>) -> Self {
        let segments = points.len().saturating_sub(1);
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in &points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        if points.is_empty() {
            lo = Vector3::zeros();
            hi = Vector3::zeros();
        }
        let total: f64 = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        let extent = hi - lo;
        let scale = extent.max().max(1e-9);
        let spacing = if segments > 0 && total > 0.0 {
            (total / segments as f64).max(scale * 1e-6)
        } else {
            scale
        };
        let max_cells = 4 * segments + 64;
        let mut cell = 4.0 * spacing;
        let dims_for = |cell: f64| -> [usize; 3] {
            [0, 1, 2].map(|a| ((extent[a] / cell).floor() as usize).saturating_add(1))
        };
        let mut dims = dims_for(cell);
        while dims
            .iter()
            .try_fold(1usize, |acc, &d| acc.checked_mul(d))
            .is_none_or(|n| n > max_cells)
        {
            cell *= 1.25;
            dims = dims_for(cell);
        }
        let mut index = PolylineIndex {
            points,
            spacing,
            origin: lo,
            cell,
            dims,
            cell_start: Vec::new(),
            samples: Vec::new(),
            clearance: Vec::new(),
        };
        index.fill();
        index.clearance = (0..index.points.len())
            .map(|i| index.clearance_of(i))
            .collect();
        index
    }

    fn fill(&mut self) {
        let mut raw: Vec<(usize, Vector3<f64>, u32)> = Vec::new();
        if self.points.len() == 1 {
            let p = self.points[0];
            raw.push((self.cell_of(&p), p, 0));
        }
        for (s, w) in self.points.windows(2).enumerate() {
            let steps = ((w[1] - w[0]).norm() / self.spacing).ceil().max(1.0) as usize;
            for k in 0..=steps {
                let p = w[0] + (w[1] - w[0]) * (k as f64 / steps as f64);
                raw.push((self.cell_of(&p), p, s as u32));
            }
        }
        raw.sort_by_key(|r| r.0); // stable: segment order within a cell
        let n_cells = self.dims[0] * self.dims[1] * self.dims[2];
        let mut cell_start = vec![0u32; n_cells + 1];
        for r in &raw {
            cell_start[r.0 + 1] += 1;
        }
        for c in 0..n_cells {
            cell_start[c + 1] += cell_start[c];
        }
        self.cell_start = cell_start;
        self.samples = raw.into_iter().map(|(_, p, s)| (p, s)).collect();
    }

    #[inline]
    fn axis_cell(&self, v: f64, axis: usize) -> usize {
        let c = ((v - self.origin[axis]) / self.cell).floor();
        if c <= 0.0 {
            0
        } else {
            (c as usize).min(self.dims[axis] - 1)
        }
    }

    #[inline]
    fn cell_of(&self, p: &Vector3<f64>) -> usize {
        let (x, y, z) = (
            self.axis_cell(p.x, 0),
            self.axis_cell(p.y, 1),
            self.axis_cell(p.z, 2),
        );
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    /// Segments `lo..=hi` measured first for a query hinted at point `i`.
    #[inline]
    fn window(&self, i: usize) -> (usize, usize) {
        let n_seg = self.points.len().saturating_sub(1).max(1);
        let i = i.min(self.points.len().saturating_sub(1));
        (
            i.saturating_sub(WINDOW + 1).min(n_seg - 1),
            (i + WINDOW).min(n_seg - 1),
        )
    }

    /// Lower bound of the distance from point `i` to the segments outside `window(i)`:
    /// the exact minimum over those within `reach` (found through their samples, as in
    /// [`Self::nearest`]), else `reach` itself; infinite when the window holds every segment.
    fn clearance_of(&self, i: usize) -> f64 {
        let n_seg = self.points.len().saturating_sub(1);
        let (lo_s, hi_s) = self.window(i);
        if n_seg <= 1 || (lo_s == 0 && hi_s + 1 >= n_seg) {
            return f64::INFINITY;
        }
        let p = self.points[i];
        let reach = 0.5 * self.cell;
        let scan = reach + 0.5 * self.spacing * (1.0 + 1e-9);
        let lo = [
            self.axis_cell(p.x - scan, 0),
            self.axis_cell(p.y - scan, 1),
            self.axis_cell(p.z - scan, 2),
        ];
        let hi = [
            self.axis_cell(p.x + scan, 0),
            self.axis_cell(p.y + scan, 1),
            self.axis_cell(p.z + scan, 2),
        ];
        let mut best2 = reach * reach;
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                let row = (z * self.dims[1] + y) * self.dims[0];
                let a = self.cell_start[row + lo[0]] as usize;
                let b = self.cell_start[row + hi[0] + 1] as usize;
                for (q, s) in &self.samples[a..b] {
                    let s = *s as usize;
                    if (s < lo_s || s > hi_s) && (q - p).norm_squared() <= scan * scan {
                        best2 = best2.min(self.point_or_segment(&p, s).0);
                    }
                }
            }
        }
        best2.sqrt()
    }

    /// The indexed points.
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points
    }

    /// Grid cell edge and sample spacing (for the docs and tests).
    pub fn resolution(&self) -> (f64, f64) {
        (self.cell, self.spacing)
    }

    fn point_or_segment(&self, p: &Vector3<f64>, s: usize) -> (f64, f64) {
        if self.points.len() == 1 {
            ((self.points[0] - p).norm_squared(), 0.0)
        } else {
            segment_distance2(p, &self.points[s], &self.points[s + 1])
        }
    }

    /// Exact nearest point of the polyline to `p`, searching first around point `hint`.
    /// An empty polyline gives `None`.
    pub fn nearest(&self, p: &Vector3<f64>, hint: usize) -> Option<Nearest> {
        let n_seg = self.points.len().checked_sub(1)?.max(1);
        let mut best = (f64::INFINITY, 0usize, 0.0f64);
        let consider = |s: usize, best: &mut (f64, usize, f64)| {
            let (d2, t) = self.point_or_segment(p, s);
            if d2 < best.0 {
                *best = (d2, s, t);
            }
        };
        // 1. window
        let (lo_s, hi_s) = self.window(hint);
        for s in lo_s..=hi_s {
            consider(s, &mut best);
        }
        // 1b. clearance: every segment outside the window is at least
        //     clearance − |p − P_hint| away; if that is no less than the window's best, done
        let h = hint.min(self.points.len() - 1);
        let outside_at_least = self.clearance[h] - (p - self.points[h]).norm();
        if best.0.sqrt() <= outside_at_least {
            return Some(Nearest {
                distance: best.0.sqrt(),
                segment: best.1,
                fraction: best.2,
            });
        }
        // 2. own cell, when the window left a bound larger than a cell
        if best.0 > self.cell * self.cell {
            let own = self.cell_of(p);
            let (a, b) = (
                self.cell_start[own] as usize,
                self.cell_start[own + 1] as usize,
            );
            for &(_, s) in &self.samples[a..b] {
                consider(s as usize, &mut best);
            }
        }
        // 3. certificate: all cells meeting the cube p ± (r + δ/2)
        let reach = best.0.sqrt() + 0.5 * self.spacing * (1.0 + 1e-9);
        let lo = [
            self.axis_cell(p.x - reach, 0),
            self.axis_cell(p.y - reach, 1),
            self.axis_cell(p.z - reach, 2),
        ];
        let hi = [
            self.axis_cell(p.x + reach, 0),
            self.axis_cell(p.y + reach, 1),
            self.axis_cell(p.z + reach, 2),
        ];
        let cube_cells = (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
        if cube_cells > n_seg {
            for s in 0..n_seg {
                consider(s, &mut best);
            }
        } else {
            let reach2 = reach * reach;
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    let row = (z * self.dims[1] + y) * self.dims[0];
                    let a = self.cell_start[row + lo[0]] as usize;
                    let b = self.cell_start[row + hi[0] + 1] as usize;
                    let mut last = u32::MAX;
                    for (q, s) in &self.samples[a..b] {
                        // samples of a cell are in segment order: skip repeats
                        if *s != last && (q - p).norm_squared() <= reach2 {
                            consider(*s as usize, &mut best);
                            last = *s;
                        }
                    }
                }
            }
        }
        Some(Nearest {
            distance: best.0.sqrt(),
            segment: best.1,
            fraction: best.2,
        })
    }

    /// Reference answer by measuring every segment (tests and benches).
    pub fn nearest_brute_force(&self, p: &Vector3<f64>) -> Option<Nearest> {
        let n_seg = self.points.len().checked_sub(1)?.max(1);
        let mut best = (f64::INFINITY, 0usize, 0.0f64);
        for s in 0..n_seg {
            let (d2, t) = self.point_or_segment(p, s);
            if d2 < best.0 {
                best = (d2, s, t);
            }
        }
        Some(Nearest {
            distance: best.0.sqrt(),
            segment: best.1,
            fraction: best.2,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64)
    }

    #[test]
    fn single_point_and_empty() {
        let idx = PolylineIndex::new(vec![Vector3::new(1.0, 2.0, 3.0)]);
        let n = idx.nearest(&Vector3::new(1.0, 2.0, 4.0), 0).unwrap();
        assert!((n.distance - 1.0).abs() < 1e-12);
        assert!(PolylineIndex::new(vec![])
            .nearest(&Vector3::zeros(), 0)
            .is_none());
    }

    #[test]
    fn straight_line_foot_point() {
        let pts = (0..11).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        let idx = PolylineIndex::new(pts);
        let n = idx.nearest(&Vector3::new(3.25, 0.5, 0.0), 9).unwrap();
        assert!((n.distance - 0.5).abs() < 1e-12);
        assert_eq!(n.segment, 3);
        assert!((n.fraction - 0.25).abs() < 1e-12);
    }

    /// Property: on a serpentine raster with a long rapid link and random query points
    /// (near and far, with wrong hints), the indexed search equals the brute-force one.
    #[test]
    fn equals_brute_force_on_raster_with_wrong_hints() {
        let mut pts = Vec::new();
        for line in 0..8 {
            for i in 0..200 {
                let x = if line % 2 == 0 {
                    i as f64
                } else {
                    199.0 - i as f64
                };
                pts.push(Vector3::new(
                    x * 1e-3,
                    line as f64 * 5e-3,
                    0.002 * (x * 0.05).sin(),
                ));
            }
        }
        pts.push(Vector3::new(0.5, 0.5, 0.3)); // a long link far away
        pts.push(Vector3::new(0.0, 0.0, 0.0));
        let idx = PolylineIndex::new(pts.clone());
        let mut seed = 7u64;
        for k in 0..3000 {
            let base = pts[k % pts.len()];
            let scale = if k % 3 == 0 { 0.05 } else { 0.002 };
            let p = base
                + Vector3::new(
                    lcg(&mut seed) - 0.5,
                    lcg(&mut seed) - 0.5,
                    lcg(&mut seed) - 0.5,
                ) * scale;
            let hint = (lcg(&mut seed) * pts.len() as f64) as usize;
            let a = idx.nearest(&p, hint).unwrap();
            let b = idx.nearest_brute_force(&p).unwrap();
            assert!(
                (a.distance - b.distance).abs() < 1e-12,
                "{k}: {a:?} vs {b:?}"
            );
        }
    }
}
