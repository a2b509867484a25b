//! Nearest point of the reference polyline (paper Eq. 11, `P_near`), without a quadratic
//! search.
//!
//! # Method
//! A bounding-volume hierarchy whose leaves are *runs of consecutive segments*: a leaf
//! holds [`LEAF`] consecutive segments (a piece of a swath, a lead or a link is spatially
//! coherent in the path's own order). Above the leaves the tree is built by space: the
//! leaves are ordered by a top-down median split of their boxes' centres
//! ([`spatial_order`]), and a node of level k + 1 holds two neighbouring nodes of level k in that order, up to
//! one root. Each node bounds its segments twice: an axis-aligned box, and a capsule
//! around a chord (a leaf's from its first to its last point, radius: the farthest
//! point; a parent's from its first child's first end to its second child's last, radius:
//! each child's chord ends plus its radius, so O(1) per node): the capsule is the tight
//! one along a swath (its radius is the sagitta), the box across swaths. Building is
//! O(n log n) for the order (a median selection per level), O(n) for the nodes. (Until
//! session 19 the nodes above the leaves followed the path's order too; a node of a few
//! thousand segments then held a swath and the link back across the part, its bounds
//! spanned the part, and a query far off the path entered ~220 nodes for ~5 leaves.)
//!
//! A query takes an index hint (the reference point the trajectory point corresponds to):
//! 1. *Window*: the exact distance to the segments on either side of the hint (`WINDOW`
//!    more each way) gives an upper bound `r` (for a trajectory that follows its reference
//!    this is already the answer).
//!    Each point also stores a *clearance*: its distance to the segments outside its
//!    window, capped at the mean segment length (computed once, by the search below with
//!    the window left out and nothing farther than the cap looked for). When
//!    `r + slack < clearance − |p − P_hint|`, every other segment is strictly farther and
//!    the query ends here (the common case: three segment distances per query).
//! 2. *Branch and bound*: the leaf of the hint's segment, then, up from it to the root,
//!    the other child of each ancestor (or, when the point is farther from the path than
//!    that leaf is long, the whole tree from the root), each searched depth first, nearer
//!    child first; a node is entered only when both its bounds are within `r + slack` of
//!    the query point (`slack` = 1e-9 × the size of the coordinates, far above the
//!    rounding of either distance); a leaf's segments are measured exactly and tighten
//!    `r`. A skipped node holds no segment as near as `r`, so nothing nearer, nor equally
//!    near, is missed.
//!
//! The result is therefore that of [`PolylineIndex::nearest_brute_force`], bit for bit:
//! the same `segment_distance2` of the same segment, the lowest-numbered segment among equal
//! distances (the brute force's first minimum), whatever the hint. The sampled grid this
//! replaces was exact as well, so every distance, and every metric, is the one it gave
//! (checked byte for byte on `uv_print evaluate --json` of the golden runs and of the scale
//! example's cases).
//!
//! # Cost
//! Building: O(n log n) for the hierarchy, plus one capped search per point for the
//! clearances (in parallel). A query on the path: O(1) (the clearance test). Off the
//! path: O(log n) node tests plus the leaves whose bounds come within the distance found; for a point
//! at distance d above a raster that is about the swaths within d of it (their runs'
//! boxes are thin slabs), independent of n. Measured by
//! `cargo run --release -p uv_metrics --example scale` (figures in the crate doc).
//! The sampled grid it replaces had to scan every cell of a cube of edge 2d, O(n) per
//! query once d was a fair part of the part's size, which made `evaluate` quadratic on a
//! trajectory far off its path (issue 19: 276 s for an NX program of 394k points). The
//! worst case here (a query equidistant from most of the path, e.g. the centre of a
//! circle) is O(n) per query as well, never worse.

use nalgebra::Vector3;

/// Segments measured on either side of the hint in step 1.
pub const WINDOW: usize = 1;

/// Segments per leaf of the hierarchy.
pub const LEAF: usize = 8;

/// Threads for the clearances (wall time only), and the fewest points worth a thread.
const MAX_THREADS: usize = 8;
const MIN_POINTS_PER_THREAD: usize = 4096;

/// Result of a nearest-point query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Distance from the query point to the polyline, in the polyline's unit.
    pub distance: f64,
    /// Segment holding the nearest point (`segment` → `segment + 1`); among equally near
    /// segments the lowest-numbered.
    pub segment: usize,
    /// Position of the nearest point on that segment, 0..=1.
    pub fraction: f64,
}

/// A node of the hierarchy: the axis-aligned box of its points, and a capsule (every
/// point within `radius` of the chord from its first to its last point). Both are lower
/// bounds of the distance to its segments; the capsule is the tight one along a swath
/// (radius ≈ the sagitta), where a box of a sloped run is loose.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    a: Vector3<f64>,
    b: Vector3<f64>,
    /// `b − a` and `1 / |b − a|²` (0 for a point), for [`Self::chord_distance2`].
    ab: Vector3<f64>,
    inv_len2: f64,
    radius: f64,
}

impl Node {
    fn new(
        lo: Vector3<f64>,
        hi: Vector3<f64>,
        a: Vector3<f64>,
        b: Vector3<f64>,
        radius: f64,
    ) -> Self {
        let ab = b - a;
        let len2 = ab.norm_squared();
        Node {
            lo,
            hi,
            a,
            b,
            ab,
            inv_len2: if len2 > 0.0 { 1.0 / len2 } else { 0.0 },
            radius,
        }
    }

    /// Squared distance from `p` to the chord, without a division: the foot parameter
    /// differs from [`segment_distance2`]'s in the last bits, which moves the distance to
    /// second order only (the foot is a minimum), far below the search's slack.
    #[inline]
    fn chord_distance2(&self, p: &Vector3<f64>) -> f64 {
        let ap = p - self.a;
        let t = (ap.dot(&self.ab) * self.inv_len2).clamp(0.0, 1.0);
        (ap - self.ab * t).norm_squared()
    }

    /// The leaf over `points` (a run of consecutive points: the segments between them lie
    /// within the capsule, distance to a segment being convex).
    fn leaf(points: &[Vector3<f64>]) -> Self {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let (a, b) = (points[0], points[points.len() - 1]);
        let radius = points
            .iter()
            .map(|p| segment_distance2(p, &a, &b).0.sqrt())
            .fold(0.0, f64::max);
        Node::new(lo, hi, a, b, radius)
    }

    /// The parent of `first` and `second` (neighbours in the leaves' spatial order, not
    /// in the path's; `second` may be absent):
    /// every child's capsule lies within `radius` of the new chord (the child's chord
    /// endpoints' distance plus its radius, by convexity again).
    fn parent(first: &Node, second: Option<&Node>) -> Self {
        let Some(second) = second else {
            return *first;
        };
        let (a, b) = (first.a, second.b);
        let reach = |n: &Node| {
            n.radius
                + segment_distance2(&n.a, &a, &b)
                    .0
                    .sqrt()
                    .max(segment_distance2(&n.b, &a, &b).0.sqrt())
        };
        Node::new(
            first.lo.inf(&second.lo),
            first.hi.sup(&second.hi),
            a,
            b,
            reach(first).max(reach(second)),
        )
    }

    /// [`Self::distance2`] when it is at most `limit` (squared: `limit2`), else `None`;
    /// the box first, the capsule (and its square root) only for a box within the limit.
    #[inline]
    fn within(&self, p: &Vector3<f64>, limit: f64, limit2: f64) -> Option<f64> {
        let mut d2 = 0.0;
        for k in 0..3 {
            let g = (self.lo[k] - p[k]).max(p[k] - self.hi[k]).max(0.0);
            d2 += g * g;
        }
        if d2 > limit2 {
            return None;
        }
        let s2 = self.chord_distance2(p);
        let reach = self.radius + limit;
        if s2 > reach * reach {
            return None;
        }
        let c = s2.sqrt() - self.radius;
        Some(if c > 0.0 { d2.max(c * c) } else { d2 })
    }

    /// A lower bound of the squared distance from `p` to the node's segments (tests).
    #[cfg(test)]
    fn distance2(&self, p: &Vector3<f64>) -> f64 {
        let mut d2 = 0.0;
        for k in 0..3 {
            let g = (self.lo[k] - p[k]).max(p[k] - self.hi[k]).max(0.0);
            d2 += g * g;
        }
        let c = self.chord_distance2(p).sqrt() - self.radius;
        if c > 0.0 {
            d2.max(c * c)
        } else {
            d2
        }
    }
}

/// A polyline with its nearest-point index.
#[derive(Debug, Clone)]
pub struct PolylineIndex {
    points: Vec<Vector3<f64>>,
    /// `levels[0][j]`: the segments `LEAF·o .. LEAF·(o + 1)` of run `o = leaf_order[j]`;
    /// `levels[k + 1][i]`: those of `levels[k][2i]` and `levels[k][2i + 1]`; the last level
    /// has one node (none for an empty polyline).
    levels: Vec<Vec<Node>>,
    /// The runs in the leaves' order ([`spatial_order`]), and each run's leaf.
    leaf_order: Vec<usize>,
    leaf_position: Vec<usize>,
    /// Margin on the pruning distance (see the module doc), raised per query to 1e-9 × the
    /// query point's own size.
    slack: f64,
    /// Per point i: a lower bound of its distance to the segments outside `window(i)`.
    clearance: Vec<f64>,
}

/// The order of the runs (leaves) under the hierarchy: every node of the implicit tree
/// (`levels[k + 1][i]` over `levels[k][2i]`, `levels[k][2i + 1]`, so the node of span 2^k
/// from leaf i·2^k) gets the runs on one side of the median of its runs' box centres, along
/// the axis on which they spread most, and its sibling the rest (a top-down median split).
///
/// In the path's own order a node of a few thousand segments holds a swath with its
/// lead-in, lead-out and the link back across the part: its bounds spanned the part, and a
/// query far off the path entered ~220 nodes to measure ~5 leaves (the scale example's
/// far-off case, session 19). Split by space, a node is a compact patch. The leaves stay
/// runs of consecutive segments (a swath's are coherent), and the answer is the same bit
/// for bit: it does not depend on the order in which segments are measured.
fn spatial_order(runs: &[Node]) -> Vec<usize> {
    fn split(order: &mut [usize], span: usize, centre: &dyn Fn(usize) -> Vector3<f64>) {
        if order.len() <= 1 || span <= 1 {
            return;
        }
        let half = span / 2;
        if order.len() <= half {
            // every run of this node lies in its first child (the tree's last, short node)
            split(order, half, centre);
            return;
        }
        let (lo, hi) = order.iter().fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), &o| (lo.inf(&centre(o)), hi.sup(&centre(o))),
        );
        let axis = (hi - lo).iamax();
        order.select_nth_unstable_by(half, |&a, &b| centre(a)[axis].total_cmp(&centre(b)[axis]));
        let (first, second) = order.split_at_mut(half);
        split(first, half, centre);
        split(second, half, centre);
    }
    let mut order: Vec<usize> = (0..runs.len()).collect();
    let centre = |o: usize| (runs[o].lo + runs[o].hi) * 0.5;
    split(&mut order, runs.len().next_power_of_two(), &centre);
    order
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

/// Depth bound of the traversal stack: each step pops one node and pushes at most its two
/// children, the nearer on top, so the stack holds at most one waiting sibling per level
/// plus the node in hand; 64 levels would take 2⁶⁴ leaves.
const STACK: usize = 64 + 2;

impl PolylineIndex {
    /// Indexes `points` (at least one; all finite — the caller checks).
    pub fn new(points: Vec<Vector3<f64>>) -> Self {
        let n_seg = points.len().saturating_sub(1).max(1);
        let mut levels: Vec<Vec<Node>> = Vec::new();
        let mut leaf_order = Vec::new();
        if !points.is_empty() {
            let runs: Vec<Node> = (0..n_seg.div_ceil(LEAF))
                .map(|j| {
                    let first = j * LEAF;
                    let last = ((j + 1) * LEAF).min(points.len() - 1);
                    Node::leaf(&points[first..=last.max(first)])
                })
                .collect();
            leaf_order = spatial_order(&runs);
            levels.push(leaf_order.iter().map(|&o| runs[o]).collect());
            while let Some(below) = levels.last().filter(|l| l.len() > 1) {
                let up = below
                    .chunks(2)
                    .map(|c| Node::parent(&c[0], c.get(1)))
                    .collect();
                levels.push(up);
            }
        }
        let magnitude = points
            .iter()
            .map(|p| p.amax())
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut leaf_position = vec![0; leaf_order.len()];
        for (j, &o) in leaf_order.iter().enumerate() {
            leaf_position[o] = j;
        }
        let mut index = PolylineIndex {
            points,
            levels,
            leaf_order,
            leaf_position,
            slack: 1e-9 * magnitude,
            clearance: Vec::new(),
        };
        // the cap: the mean segment length (0 for a single point: no early exits)
        let length: f64 = index.points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        let cap = length / n_seg as f64;
        // independent per point: in parallel chunks (wall time only)
        let n = index.points.len();
        let threads = std::thread::available_parallelism()
            .map_or(1, |t| t.get())
            .min(MAX_THREADS)
            .min(n / MIN_POINTS_PER_THREAD)
            .max(1);
        let mut clearance = vec![0.0; n];
        let chunk = n.div_ceil(threads).max(1);
        let shared = &index;
        std::thread::scope(|scope| {
            for (c, out) in clearance.chunks_mut(chunk).enumerate() {
                scope.spawn(move || {
                    for (k, v) in out.iter_mut().enumerate() {
                        *v = shared.clearance_of(c * chunk + k, cap);
                    }
                });
            }
        });
        index.clearance = clearance;
        index
    }

    /// The indexed points.
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points
    }

    fn point_or_segment(&self, p: &Vector3<f64>, s: usize) -> (f64, f64) {
        if self.points.len() == 1 {
            ((self.points[0] - p).norm_squared(), 0.0)
        } else {
            segment_distance2(p, &self.points[s], &self.points[s + 1])
        }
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

    /// Exact nearest point of the polyline to `p`, searching first around point `hint`;
    /// equal to [`Self::nearest_brute_force`] (see the module doc). An empty polyline gives
    /// `None`.
    pub fn nearest(&self, p: &Vector3<f64>, hint: usize) -> Option<Nearest> {
        let h = hint.min(self.points.len().checked_sub(1)?);
        let mut search = self.search(p, None);
        // 1. window
        let (lo_s, hi_s) = self.window(h);
        for s in lo_s..=hi_s {
            search.consider(s);
        }
        // 1b. clearance: every segment outside the window is at least
        //     clearance − |p − P_hint| away; strictly farther than the window's best
        //     (slack included), none of them can be the answer, nor tie with it
        if search.limit < self.clearance[h] - (p - self.points[h]).norm() {
            return Some(search.nearest());
        }
        self.branch_and_bound(&mut search, h);
        Some(search.nearest())
    }

    fn search<'a>(&'a self, p: &'a Vector3<f64>, skip: Option<(usize, usize)>) -> Search<'a> {
        Search {
            index: self,
            p,
            // (d², segment, fraction): the brute force's first minimum
            best: (f64::INFINITY, usize::MAX, 0.0),
            slack: self.slack.max(1e-9 * p.amax()),
            limit: f64::INFINITY,
            limit2: f64::INFINITY,
            n_seg: self.points.len().saturating_sub(1).max(1),
            skip: skip.unwrap_or((usize::MAX, 0)),
        }
    }

    /// Step 2 of the module doc for a query hinted at point `h`.
    fn branch_and_bound(&self, search: &mut Search<'_>, h: usize) {
        let Some(top) = self.levels.len().checked_sub(1) else {
            return;
        };
        // the leaf of the hint's segment, then, on the way up to the root, the other child
        // of each ancestor: together every segment, each once
        let mut i = self.leaf_position[h.min(search.n_seg - 1) / LEAF];
        search.leaf(i);
        let mut stack = [(0usize, 0usize, 0.0f64); STACK];
        let hint_leaf = &self.levels[0][i];
        if search.limit > (hint_leaf.hi - hint_leaf.lo).norm() {
            // far from the hint's leaf: from the root instead, nearer child first, which
            // finds a close bound sooner (the hint's leaf, met again, changes nothing)
            search.descend(&mut stack, (top, 0, 0.0));
            return;
        }
        for level in 0..top {
            if let Some(node) = self.levels[level].get(i ^ 1) {
                if let Some(d2) = node.within(search.p, search.limit, search.limit2) {
                    search.descend(&mut stack, (level, i ^ 1, d2));
                }
            }
            i /= 2;
        }
    }

    /// Distance from point `i` to the segments outside `window(i)`, or `cap` when that is
    /// less (a query that skips the window and looks no farther than `cap`; `cap` when the
    /// window holds every segment).
    fn clearance_of(&self, i: usize, cap: f64) -> f64 {
        let p = self.points[i];
        let mut search = self.search(&p, Some(self.window(i)));
        // only segments within the cap are looked for: every other one is farther
        search.limit = cap + search.slack;
        search.limit2 = search.limit * search.limit;
        self.branch_and_bound(&mut search, i);
        search.best.0.sqrt().min(cap)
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

/// The state of one [`PolylineIndex::nearest`] query.
struct Search<'a> {
    index: &'a PolylineIndex,
    p: &'a Vector3<f64>,
    best: (f64, usize, f64),
    slack: f64,
    /// Nodes farther than this hold no segment as near as the best: `√best + slack`.
    limit: f64,
    limit2: f64,
    n_seg: usize,
    /// Segments `skip.0..=skip.1` are not measured (for the clearances).
    skip: (usize, usize),
}

impl Search<'_> {
    fn nearest(&self) -> Nearest {
        Nearest {
            distance: self.best.0.sqrt(),
            segment: self.best.1,
            fraction: self.best.2,
        }
    }

    #[inline]
    fn consider(&mut self, s: usize) {
        if s >= self.skip.0 && s <= self.skip.1 {
            return;
        }
        let (d2, t) = self.index.point_or_segment(self.p, s);
        if d2 < self.best.0 || (d2 == self.best.0 && s < self.best.1) {
            self.best = (d2, s, t);
            // (never above a limit set beforehand: see `clearance_of`)
            self.limit = self.limit.min(d2.sqrt() + self.slack);
            self.limit2 = self.limit * self.limit;
        }
    }

    fn leaf(&mut self, j: usize) {
        let run = self.index.leaf_order[j];
        for s in run * LEAF..((run + 1) * LEAF).min(self.n_seg) {
            self.consider(s);
        }
    }

    /// Depth first from `start` (level, node, its bound), nearer child first, skipping
    /// the nodes beyond the limit.
    fn descend(&mut self, stack: &mut [(usize, usize, f64); STACK], start: (usize, usize, f64)) {
        stack[0] = start;
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let (level, i, d2) = stack[len];
            if d2 > self.limit2 {
                continue;
            }
            if level == 0 {
                self.leaf(i);
                continue;
            }
            let below = &self.index.levels[level - 1];
            let (p, limit, limit2) = (self.p, self.limit, self.limit2);
            let a = below[2 * i].within(p, limit, limit2).map(|d| (2 * i, d));
            let b = below
                .get(2 * i + 1)
                .and_then(|n| n.within(p, limit, limit2))
                .map(|d| (2 * i + 1, d));
            let (near, far) = match (a, b) {
                (Some(a), Some(b)) if b.1 < a.1 => (Some(b), Some(a)),
                (a, None) | (None, a) => (a, None),
                (a, b) => (a, b),
            };
            // the farther one first, so that the nearer one is taken next
            for (j, dj) in far.into_iter().chain(near) {
                stack[len] = (level - 1, j, dj);
                len += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Uniform in [0, 1) from the project's generator, its state kept in `state`.
    fn lcg(state: &mut u64) -> f64 {
        let mut rng = uv_core::SplitMix64::new(*state);
        let v = rng.uniform();
        *state = rng.state();
        v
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
            assert_eq!(a, b, "{k}");
        }
    }

    /// The polylines of the property tests: a random walk, a dense curved raster with
    /// one-way links far above it, repeated points and zero-length segments, a closed
    /// circle (every point of its centre equidistant), and the smallest cases.
    fn polylines(seed: &mut u64) -> Vec<Vec<Vector3<f64>>> {
        let mut walk = vec![Vector3::new(1.5, -0.2, 0.9)];
        for _ in 0..3000 {
            let last = walk[walk.len() - 1];
            walk.push(
                last + Vector3::new(lcg(seed) - 0.5, lcg(seed) - 0.5, lcg(seed) - 0.5) * 0.01,
            );
        }
        let mut raster = Vec::new();
        for line in 0..30 {
            let y = line as f64 * 2.6e-3;
            for i in 0..120 {
                let x = i as f64 * 2.5e-3;
                raster.push(Vector3::new(x, y, 0.3 * (x * x + y * y)));
            }
            raster.push(Vector3::new(0.3, y, 0.05));
            raster.push(Vector3::new(0.0, y + 1.3e-3, 0.05));
        }
        let mut repeated = Vec::new();
        for i in 0..400 {
            let p = Vector3::new((i / 3) as f64 * 1e-3, ((i / 7) % 5) as f64 * 1e-3, 0.0);
            repeated.push(p);
            if i % 5 == 0 {
                repeated.push(p);
            }
        }
        let circle = (0..=720)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 720.0;
                Vector3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        vec![
            walk,
            raster,
            repeated,
            circle,
            vec![Vector3::new(0.1, 0.2, 0.3)],
            vec![Vector3::new(0.1, 0.2, 0.3), Vector3::new(0.1, 0.2, 0.3)],
            vec![Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0)],
            (0..9).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect(),
        ]
    }

    /// Property: on random polylines and random queries (on the path, near it, far from it,
    /// on a vertex, at the centre of the circle) with random hints, the hierarchy gives the
    /// brute force's answer bit for bit: distance, segment and fraction.
    #[test]
    fn equals_brute_force_bit_for_bit_on_random_inputs() {
        let mut seed = 19u64;
        for (n, pts) in polylines(&mut seed).into_iter().enumerate() {
            let idx = PolylineIndex::new(pts.clone());
            let lo = pts
                .iter()
                .fold(Vector3::repeat(f64::INFINITY), |a, p| a.inf(p));
            let hi = pts
                .iter()
                .fold(Vector3::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
            let size = (hi - lo).amax().max(1e-3);
            for k in 0..4000 {
                let base = pts[(lcg(&mut seed) * pts.len() as f64) as usize % pts.len()];
                let scale = [0.0, 1e-6, 1e-3, 0.05, 1.0, 30.0][k % 6] * size;
                let p = match k % 50 {
                    0 => Vector3::zeros(),
                    1 => base,
                    _ => {
                        base + Vector3::new(
                            lcg(&mut seed) - 0.5,
                            lcg(&mut seed) - 0.5,
                            lcg(&mut seed) - 0.5,
                        ) * scale
                    }
                };
                let hint = (lcg(&mut seed) * (pts.len() + 3) as f64) as usize;
                let a = idx.nearest(&p, hint).unwrap();
                let b = idx.nearest_brute_force(&p).unwrap();
                assert_eq!(a, b, "polyline {n}, query {k}: {p:?} hint {hint}");
            }
        }
    }

    /// The hierarchy: leaves of `LEAF` segments, each level half the one below, one root,
    /// and every node's bounds holding its segments' points.
    #[test]
    fn hierarchy_shape_and_boxes() {
        let pts: Vec<_> = (0..1001)
            .map(|i| Vector3::new(i as f64, (i as f64 * 0.1).sin(), 0.0))
            .collect();
        let idx = PolylineIndex::new(pts.clone());
        assert_eq!(idx.levels[0].len(), 1000usize.div_ceil(LEAF));
        for w in idx.levels.windows(2) {
            assert_eq!(w[1].len(), w[0].len().div_ceil(2));
        }
        assert_eq!(idx.levels.last().unwrap().len(), 1);
        let mut order = idx.leaf_order.clone();
        order.sort_unstable();
        assert_eq!(order, (0..idx.levels[0].len()).collect::<Vec<_>>());
        for (s, w) in pts.windows(2).enumerate() {
            let mut i = idx.leaf_position[s / LEAF];
            for level in &idx.levels {
                for p in w {
                    // 0 up to the rounding of the capsule's radius
                    assert!(level[i].distance2(p) < 1e-24, "segment {s}");
                }
                i /= 2;
            }
        }
    }
}
