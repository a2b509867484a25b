//! The global branch choice of the print-grade planner: the IK candidates of every
//! reference pose (all branches, whole-turn variants, head rotations δ) as the layers of a
//! graph, and the dynamic programme over them that picks one candidate per point (fewest
//! flips, then cheapest); points without one hold their neighbour's joints.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use uv_core::reference::ReferencePath;
use uv_kinematics::{
    Config, FrameId, IkOptions, IkSolution, Joints, Kinematics, KinematicsError,
    SingularityMeasures, N_JOINTS,
};

use super::OptimalParams;
use crate::{PlannerParams, PointIssue, NEAR_SINGULAR_WARNING};

/// One IK solution of a point at one head rotation δ: what the DP and the smoothing
/// read of it (88 bytes; the whole `IkSolution` repeated the joints, and at 400k points
/// the layers are most of the planner's memory).
#[derive(Debug, Clone, Copy)]
pub(super) struct Candidate {
    pub(super) q: Joints,
    pub(super) delta_rad: f64,
    pub(super) singularity: SingularityMeasures,
    pub(super) config: Config,
}

impl Candidate {
    pub(super) fn new(s: &IkSolution, delta_rad: f64) -> Self {
        Candidate {
            q: s.q_rad,
            delta_rad,
            singularity: s.singularity,
            config: s.config,
        }
    }
}

pub(super) fn head_rotation(delta_rad: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Default::default(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), delta_rad),
    )
}

/// A joint moving more than this between two consecutive points (degrees) where no edge
/// could be followed at the nominal speed is a branch jump (a flip of the wrist or arm).
pub(super) const BRANCH_JUMP_DEG: f64 = 20.0;
/// What a flip costs in the branch graph: more than any number of slow continuous edges
/// along a path (each at most 1e3·(1 + 1e6), in practice 1e3–1e4; a path has at most
/// 2,000,000 points), so that a node half a flip above the best is one flip worse.
const FLIP_COST: f64 = 1e16;

/// Every IK solution (all branches, whole-turn variants) of every reference pose turned by
/// each sampled head rotation δ within the tolerance; a pose with none gets its reason
/// (joint limit or out of reach) as a diagnostic.
pub(super) fn candidate_layers(
    kin: &Kinematics,
    tcp: FrameId,
    targets: &[Isometry3<f64>],
    opt: &OptimalParams,
    ik_opts: &IkOptions,
) -> (Vec<Vec<Candidate>>, Vec<Vec<PointIssue>>) {
    let n = targets.len();
    let ns = opt.rotation_samples.max(1) | 1;
    let deltas: Vec<f64> = (0..ns)
        .map(|i| {
            let half = (ns / 2) as f64;
            if half == 0.0 {
                0.0
            } else {
                opt.rotation_tolerance_deg.to_radians() * (i as f64 - half) / half
            }
        })
        .collect();
    let mut layers: Vec<Vec<Candidate>> = Vec::with_capacity(n);
    let mut diag: Vec<Vec<PointIssue>> = vec![Vec::new(); n];
    // where the head's axis is joint 6's (the TCP along tool0's z), a head turned by δ is
    // joint 6 turned by ±δ: one solve per point serves every δ
    let turn_is_joint6 = kin.z_turn_is_last_joint(tcp);
    for (i, target) in targets.iter().enumerate() {
        let mut cands = Vec::new();
        let mut last_err: Option<KinematicsError> = None;
        let mut take = |d: f64, sols: Result<Vec<IkSolution>, KinematicsError>| match sols {
            Ok(sols) => cands.extend(sols.iter().map(|s| Candidate::new(s, d))),
            Err(e) => last_err = Some(e),
        };
        match turn_is_joint6 {
            Some(sign) => match kin.solve(tcp, target, ik_opts) {
                Ok(sols) => {
                    for &d in &deltas {
                        take(d, kin.within_limits_turned(&sols, sign * d));
                    }
                }
                // the wrist centre, and so reach and singularity, are the same for every δ
                Err(e) => take(0.0, Err(e)),
            },
            None => {
                for &d in &deltas {
                    take(
                        d,
                        kin.solve_within_limits(tcp, &(target * head_rotation(d)), ik_opts),
                    );
                }
            }
        }
        if cands.is_empty() {
            let reason = last_err.map(|e| e.to_string()).unwrap_or_default();
            diag[i].push(if reason.contains("joint limits") {
                PointIssue::JointLimit { reason }
            } else {
                PointIssue::OutOfReach { reason }
            });
        }
        layers.push(cands);
    }
    (layers, diag)
}

/// The DP's totals at `cand` over the edges from every live node of the previous layer
/// (`pred`; `nc` is `cand`'s node cost) into `totals`, and whether any edge is within the
/// joint speeds at the nominal time. An edge costs its joints' travel over their speed
/// limits, the change of the rotation about the tool axis, and, when too fast, a penalty in
/// proportion to how much too fast (a flip, more than `BRANCH_JUMP_DEG` on one joint, far
/// more).
///
/// One pass over the predecessors without a branch (selects only), so that it runs as
/// vector code: the DP weighs ~10⁷ edges per windshield. Where the CPU has AVX2 the same
/// code is compiled for it (four lanes instead of SSE2's two); the operations, and so the
/// totals, are the same bit for bit (Rust fuses no multiply-add on its own).
fn edge_totals(
    pred: &Predecessors,
    nc: f64,
    cand: &Candidate,
    inv_vmax: &Joints,
    inv_reach: &Joints,
    opt: &OptimalParams,
    totals: &mut Vec<f64>,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        #[allow(unsafe_code)]
        // SAFETY: the check above has confirmed that this CPU executes AVX2, the one
        // requirement of `edge_totals_avx2`.
        return unsafe { edge_totals_avx2(pred, nc, cand, inv_vmax, inv_reach, opt, totals) };
    }
    edge_totals_body(pred, nc, cand, inv_vmax, inv_reach, opt, totals)
}

/// [`edge_totals_body`] compiled for AVX2.
///
/// # Safety
/// The CPU must execute AVX2.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx2")]
unsafe fn edge_totals_avx2(
    pred: &Predecessors,
    nc: f64,
    cand: &Candidate,
    inv_vmax: &Joints,
    inv_reach: &Joints,
    opt: &OptimalParams,
    totals: &mut Vec<f64>,
) -> bool {
    edge_totals_body(pred, nc, cand, inv_vmax, inv_reach, opt, totals)
}

/// The body of [`edge_totals`].
#[inline(always)]
fn edge_totals_body(
    pred: &Predecessors,
    nc: f64,
    cand: &Candidate,
    inv_vmax: &Joints,
    inv_reach: &Joints,
    opt: &OptimalParams,
    totals: &mut Vec<f64>,
) -> bool {
    let n = pred.base.len();
    totals.clear();
    totals.resize(n, 0.0);
    let jump_rad = BRANCH_JUMP_DEG.to_radians();
    let mut any_feasible = false;
    for (m, total) in totals.iter_mut().enumerate() {
        let mut edge = 0.0;
        // the most any joint is over its speed at the nominal time (plain comparisons:
        // the values are finite, and f64::max's NaN handling keeps it from vector code)
        let mut excess: f64 = 0.0;
        let mut largest: f64 = 0.0;
        for j in 0..N_JOINTS {
            let dq = (cand.q[j] - pred.q[j][m]).abs();
            edge += dq * inv_vmax[j];
            let over = dq * inv_reach[j] - 1.0;
            excess = if over > excess { over } else { excess };
            largest = if dq > largest { dq } else { largest };
        }
        let feasible = excess <= 0.0;
        // a flip is worse than any number of slow continuous edges
        let flip = if !feasible && largest > jump_rad {
            FLIP_COST
        } else {
            0.0
        };
        let capped = if excess < 1e6 { excess } else { 1e6 };
        *total = pred.base[m]
            + edge
            + opt.rotation_change_weight * (cand.delta_rad - pred.delta_rad[m]).abs()
            + nc
            // the timing slows a continuous branch down; a flip of the wrist or arm cannot
            // be slowed into anything printable
            + if feasible { 0.0 } else { 1e3 * (1.0 + capped) }
            + flip;
        any_feasible |= feasible;
    }
    any_feasible
}

/// The live nodes of the previous layer as [`edge_totals`] reads them, one array per
/// field (joint by joint), in the order of their best totals.
#[derive(Default)]
struct Predecessors {
    q: [Vec<f64>; N_JOINTS],
    delta_rad: Vec<f64>,
    base: Vec<f64>,
    /// Index in its layer.
    index: Vec<usize>,
}

impl Predecessors {
    /// The finite-cost nodes of `layer` (with their DP totals `cost`), least total first
    /// (ties by index).
    fn refill(&mut self, layer: &[Candidate], cost: &[f64]) {
        let mut order: Vec<(usize, f64)> = cost
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, base)| base.is_finite())
            .collect();
        order.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        for q in self.q.iter_mut() {
            q.clear();
        }
        self.delta_rad.clear();
        self.base.clear();
        self.index.clear();
        for (m, base) in order {
            let pc = &layer[m];
            for (q, &qj) in self.q.iter_mut().zip(&pc.q) {
                q.push(qj);
            }
            self.delta_rad.push(pc.delta_rad);
            self.base.push(base);
            self.index.push(m);
        }
    }
}

/// The dynamic programme over the layers of candidates (unreachable layers are skipped:
/// the path bridges them): each edge costs its joint travel, the change of δ and the
/// node's own cost, an edge too fast for the nominal segment time a penalty in proportion,
/// a flip ([`BRANCH_JUMP_DEG`]) [`FLIP_COST`]. Returns the chosen candidate per point
/// (None where unreachable) and, per point, whether no feasible edge led into it.
pub(super) fn branch_search(
    layers: &[Vec<Candidate>],
    reference: &ReferencePath,
    params: &PlannerParams,
    opt: &OptimalParams,
    vmax: &Joints,
    seed: &Joints,
) -> (Vec<Option<Candidate>>, Vec<bool>) {
    let n = layers.len();
    // nominal segment times for pruning
    let seg_time = |i: usize| -> f64 { crate::step_time_s(reference, i, params) };

    // --- DP over layers (unreachable layers are skipped: the path bridges them)
    let mut cost: Vec<Vec<f64>> = Vec::with_capacity(n);
    let mut back: Vec<Vec<(usize, usize)>> = Vec::with_capacity(n); // (layer, index)
    let mut prev_layer: Option<usize> = None;
    let mut speed_issue = vec![false; n];
    let mut dp = BranchDp {
        opt,
        vmax,
        // reciprocals: twelve divisions per edge were once the DP's largest cost
        inv_vmax: std::array::from_fn(|j| 1.0 / vmax[j]),
        alive: Predecessors::default(),
        totals: Vec::new(),
    };
    for i in 0..n {
        let l = &layers[i];
        let mut c = vec![f64::INFINITY; l.len()];
        let mut b = vec![(usize::MAX, usize::MAX); l.len()];
        match prev_layer {
            None => dp.first_layer(l, seed, &mut c),
            Some(p) => {
                let dt_s: f64 = (p + 1..=i).map(seg_time).sum();
                // per layer: the live predecessors
                dp.alive.refill(&layers[p], &cost[p]);
                let any_feasible = dp.relax(l, p, dt_s, &mut c, &mut b);
                // no feasible edge into this layer: reported below if the path flips here
                speed_issue[i] = !any_feasible;
            }
        }
        drop_nodes_a_flip_behind(&mut c);
        cost.push(c);
        back.push(b);
        if !layers[i].is_empty() {
            prev_layer = Some(i);
        }
    }
    // backtrack from the best node of the last non-empty layer
    let chosen = backtrack(layers, &cost, &back, prev_layer.unwrap_or(0));
    (chosen, speed_issue)
}

/// A node's own cost in the branch graph: its rotation |δ| about the tool axis and its
/// nearness to the wrist singularity.
#[inline]
fn node_cost(c: &Candidate, opt: &OptimalParams) -> f64 {
    opt.rotation_weight * c.delta_rad.abs()
        + opt.singularity_weight * (0.1 - c.singularity.wrist).max(0.0)
}

/// What [`branch_search`]'s layers are relaxed with: the weights and limits, and the
/// buffers reused from layer to layer (no allocation per candidate or edge).
struct BranchDp<'a> {
    opt: &'a OptimalParams,
    vmax: &'a Joints,
    /// 1 / `vmax` per joint, rad⁻¹·s.
    inv_vmax: Joints,
    /// The live nodes of the previous non-empty layer (refilled per layer).
    alive: Predecessors,
    /// The totals over the edges into one candidate ([`edge_totals`]).
    totals: Vec<f64>,
}

impl BranchDp<'_> {
    /// The DP totals `c` of the first reachable layer `l`: each node's own cost plus a
    /// small cost for its joints' travel (over their speed limits) from `seed`.
    fn first_layer(&self, l: &[Candidate], seed: &Joints, c: &mut [f64]) {
        let (opt, vmax) = (self.opt, self.vmax);
        for (k, cand) in l.iter().enumerate() {
            c[k] = node_cost(cand, opt)
                + (0..N_JOINTS)
                    .map(|j| (cand.q[j] - seed[j]).abs() / vmax[j])
                    .sum::<f64>()
                    * 1e-3;
        }
    }

    /// The DP totals `c` and back pointers `b` (layer, index) of layer `l` over the edges
    /// from [`Self::alive`] (the live nodes of layer `p`, `dt_s` before `l` at the nominal
    /// speeds). Returns whether any edge into `l` is within the joint speeds.
    fn relax(
        &mut self,
        l: &[Candidate],
        p: usize,
        dt_s: f64,
        c: &mut [f64],
        b: &mut [(usize, usize)],
    ) -> bool {
        let (opt, vmax) = (self.opt, self.vmax);
        // Every edge is weighed, too fast ones with a penalty in proportion to
        // how much too fast (and flips far more): pruning them per layer as soon as
        // any candidate had a feasible edge dropped the continuous branch wherever
        // another branch happened to be slower there, and the path flipped later.
        let mut any_feasible = false;
        // the reciprocal of each joint's distance allowed in dt_s
        let inv_reach: Joints =
            std::array::from_fn(|j| 1.0 / (vmax[j] * dt_s * opt.velocity_factor));
        for (k, cand) in l.iter().enumerate() {
            let nc = node_cost(cand, opt);
            any_feasible |= edge_totals(
                &self.alive,
                nc,
                cand,
                &self.inv_vmax,
                &inv_reach,
                opt,
                &mut self.totals,
            );
            // the first least total, in the order of the predecessors' own totals
            for (&total, &m) in self.totals.iter().zip(&self.alive.index) {
                if total < c[k] {
                    c[k] = total;
                    b[k] = (p, m);
                }
            }
        }
        any_feasible
    }
}

/// A node whose cost is half a flip above the layer's best has been reached through one
/// flip more than the best node: any path through it has at least as many flips as the
/// best path through the best node, so it is dropped (its cost set to ∞), which keeps the
/// later layers' edge loops short (the optimum and its flip count are unchanged).
fn drop_nodes_a_flip_behind(c: &mut [f64]) {
    let best = c.iter().copied().fold(f64::INFINITY, f64::min);
    for v in c.iter_mut() {
        if *v > best + 0.5 * FLIP_COST {
            *v = f64::INFINITY;
        }
    }
}

/// The chosen candidate per layer: from the least-cost node of layer `last` back along the
/// DP's back pointers (None on the layers the path bridges).
fn backtrack(
    layers: &[Vec<Candidate>],
    cost: &[Vec<f64>],
    back: &[Vec<(usize, usize)>],
    last: usize,
) -> Vec<Option<Candidate>> {
    let mut chosen: Vec<Option<Candidate>> = vec![None; layers.len()];
    let mut cur = cost[last]
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(k, _)| (last, k));
    while let Some((li, k)) = cur {
        chosen[li] = Some(layers[li][k]);
        let (pl, pk) = back[li][k];
        cur = if pl == usize::MAX {
            None
        } else {
            Some((pl, pk))
        };
    }
    chosen
}

/// The joint path: the chosen candidates, unreachable points holding the previous (or, before
/// the first reachable one, the next) joint values; a point near a singularity gets a
/// diagnostic.
pub(super) fn hold_unreachable(
    chosen: &[Option<Candidate>],
    seed: &Joints,
    diag: &mut [Vec<PointIssue>],
) -> Vec<Joints> {
    let n = chosen.len();
    let mut q_path: Vec<Joints> = Vec::with_capacity(n);
    let first_ok = chosen.iter().flatten().next().map(|c| c.q).unwrap_or(*seed);
    let mut hold = first_ok;
    for (i, c) in chosen.iter().enumerate() {
        if let Some(c) = c {
            hold = c.q;
            let (kind, measure) = c.singularity.closest(1.0);
            if measure < NEAR_SINGULAR_WARNING {
                diag[i].push(PointIssue::NearSingular {
                    kind: kind.to_string(),
                    measure,
                });
            }
        }
        q_path.push(hold);
    }

    q_path
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use uv_kinematics::{default_robot_params_path, load_robot};

    /// The DP's edge totals (vector code, AVX2 where the CPU has it) are the plain
    /// one-edge-at-a-time sum, bit for bit, on feasible, too fast and flipping edges.
    #[test]
    fn edge_totals_are_the_one_edge_at_a_time_sum() {
        let robot = load_robot(default_robot_params_path()).unwrap();
        let kin = Kinematics::new(&robot).unwrap();
        let tcp = robot.frame("tcp").unwrap();
        let q0 = [0.1, -1.2, 1.4, 0.3, 0.8, -0.2];
        let sol = kin
            .solve_within_limits(tcp, &robot.fk(&q0, tcp), &IkOptions::default())
            .unwrap()[0];
        let mut rng = uv_core::SplitMix64::new(3);
        let opt = OptimalParams::default();
        let inv_vmax: Joints = std::array::from_fn(|j| 1.0 / (1.0 + 0.3 * j as f64));
        let inv_reach: Joints = std::array::from_fn(|j| 1.0 / (0.02 + 0.01 * j as f64));
        let candidate = |rng: &mut uv_core::SplitMix64, spread: f64| Candidate {
            q: std::array::from_fn(|j| q0[j] + spread * rng.range(-1.0, 1.0)),
            delta_rad: rng.range(-0.03, 0.03),
            singularity: sol.singularity,
            config: sol.config,
        };
        let mut totals = Vec::new();
        for round in 0..200 {
            // 0–40 predecessors (vector tails included), near and far from the candidate
            let layer: Vec<Candidate> = (0..round % 41)
                .map(|m| candidate(&mut rng, [0.01, 0.1, 3.0][m % 3]))
                .collect();
            let cost: Vec<f64> = layer.iter().map(|_| rng.range(0.0, 50.0)).collect();
            let mut pred = Predecessors::default();
            pred.refill(&layer, &cost);
            let cand = candidate(&mut rng, 0.01);
            let nc = rng.range(0.0, 2.0);
            let any = edge_totals(&pred, nc, &cand, &inv_vmax, &inv_reach, &opt, &mut totals);
            let mut any_want = false;
            for (m, &got) in totals.iter().enumerate() {
                let pc = &layer[pred.index[m]];
                let (mut edge, mut excess, mut largest) = (0.0, 0.0f64, 0.0f64);
                for j in 0..N_JOINTS {
                    let dq = (cand.q[j] - pc.q[j]).abs();
                    edge += dq * inv_vmax[j];
                    excess = excess.max(dq * inv_reach[j] - 1.0);
                    largest = largest.max(dq);
                }
                let feasible = excess <= 0.0;
                let flip = if !feasible && largest > BRANCH_JUMP_DEG.to_radians() {
                    FLIP_COST
                } else {
                    0.0
                };
                let want = pred.base[m]
                    + edge
                    + opt.rotation_change_weight * (cand.delta_rad - pc.delta_rad).abs()
                    + nc
                    + if feasible {
                        0.0
                    } else {
                        1e3 * (1.0 + excess.min(1e6))
                    }
                    + flip;
                assert_eq!(got.to_bits(), want.to_bits(), "round {round}, edge {m}");
                any_want |= feasible;
            }
            assert_eq!(totals.len(), layer.len());
            assert_eq!(any, any_want, "round {round}");
            // least total first
            assert!(pred.base.windows(2).all(|w| w[0] <= w[1]));
        }
    }
}
