//! The print-grade planner (`optimal`).
//!
//! 1. **Global branch choice.** Every reference pose gets all closed-form IK solutions
//!    inside the joint limits (with whole-turn variants of A1/A4/A6), for the pose itself
//!    and for small rotations δ of the head about its own z axis (the nozzle row stays
//!    across the feed: |δ| ≤ `rotation_tolerance_deg`). These candidates form a layered
//!    graph; an edge between consecutive points costs Σ_j |Δq_j| / v_max,j (the time the
//!    slowest joint needs) plus penalties for δ and for changing δ; an edge on which a
//!    joint would have to move faster than its limit over the time the segment takes at
//!    the nominal speed costs extra in proportion to how much faster (the timing slows it
//!    down), and one that also moves a joint by more than 20° (a flip of the wrist or arm)
//!    costs more than any number of those. No edge is pruned: pruning the too-fast ones per
//!    layer dropped the continuous branch wherever another branch was slower there, and the
//!    path flipped later (issue 17). The cheapest path (dynamic programming over the
//!    layers) is the joint path, as ROS-Industrial's Descartes does for process paths.
//! 2. **Smoothing of the free rotation.** Where δ ≠ 0 was needed, the δ sequence of the
//!    chosen branch is low-pass filtered inside each swath and every point is solved again
//!    on the same branch; the TCP position stays exact at every reference point (the
//!    evaluator measures it), the orientation deviates from the reference only by δ.
//!    Optionally (`link_orientation_smoothing_mm` > 0, off by default) the head orientation
//!    of the link moves is smoothed too and their points re-solved the same way.
//! 3. **Time parameterization** under the joint speed and acceleration limits with a
//!    constant TCP speed on each print swath ([`crate::timing`]): each swath at the
//!    requested speed or the most its joints allow, the binding joint, limit and point
//!    named in the notes (`uniform_print_speed: true`: one speed for all).
//!
//! Every point that cannot be served, or only badly, is reported in the diagnostics.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use uv_core::reference::ReferencePath;
use uv_core::trajectory::{JointTrajectory, TrajectoryPoint};
use uv_kinematics::{
    Config, FrameId, IkOptions, IkSolution, Joints, Kinematics, KinematicsError, Robot,
    SingularityMeasures, N_JOINTS,
};

pub use crate::params::OptimalParams;
use crate::timing::{
    enforce_discrete_limits_detailed, parameterize_scaled, print_runs, sampled_over_limits,
    swath_ranges, OverLimit, TimingLimits, TimingParams,
};
use crate::{Plan, PlanError, PlannerParams, PointDiagnostic, PointIssue, NEAR_SINGULAR_WARNING};

/// One IK solution of a point at one head rotation δ: what the DP and the smoothing
/// read of it (88 bytes; the whole `IkSolution` repeated the joints, and at 400k points
/// the layers are most of the planner's memory).
#[derive(Debug, Clone, Copy)]
struct Candidate {
    q: Joints,
    delta_rad: f64,
    singularity: SingularityMeasures,
    config: Config,
}

impl Candidate {
    fn new(s: &IkSolution, delta_rad: f64) -> Self {
        Candidate {
            q: s.q_rad,
            delta_rad,
            singularity: s.singularity,
            config: s.config,
        }
    }
}

fn head_rotation(delta_rad: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Default::default(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), delta_rad),
    )
}

/// A joint moving more than this between two consecutive points (degrees) where no edge
/// could be followed at the nominal speed is a branch jump (a flip of the wrist or arm).
const BRANCH_JUMP_DEG: f64 = 20.0;
/// What a flip costs in the branch graph: more than any number of slow continuous edges
/// along a path (each at most 1e3·(1 + 1e6), in practice 1e3–1e4; a path has at most
/// 2,000,000 points), so that a node half a flip above the best is one flip worse.
const FLIP_COST: f64 = 1e16;

/// Plan with the print-grade planner.
pub fn plan_optimal(
    robot: &Robot,
    tcp: FrameId,
    reference: &ReferencePath,
    params: &PlannerParams,
    opt: &OptimalParams,
) -> Result<Plan, PlanError> {
    if reference.points.is_empty() {
        return Err(PlanError::EmptyReference);
    }
    let kin = Kinematics::new(robot)?;
    let ik_opts = IkOptions::default();
    let targets = reference.poses_in_base();
    let (vmax, amax) = joint_limits(robot)?;

    // --- 1. candidates per layer
    let (layers, mut diag) = candidate_layers(&kin, tcp, &targets, opt, &ik_opts);
    if layers.iter().all(|l| l.is_empty()) {
        return Err(PlanError::NothingReachable {
            index: 0,
            reason: "no reference pose has an IK solution inside the joint limits".into(),
        });
    }

    // --- the branch graph: one candidate per layer, fewest flips, then cheapest
    let seed: Joints = params.seed_joints_deg.map(f64::to_radians);
    let (mut chosen, speed_issue) = branch_search(&layers, reference, params, opt, &vmax, &seed);

    // --- 2. smooth δ inside swaths, re-solve on the same branch
    smooth_rotation(&kin, tcp, &targets, reference, &mut chosen, &ik_opts);
    // --- 2b. smooth the head orientation on the link moves, re-solve on the same branch
    let link = smooth_link_orientation(
        &kin,
        tcp,
        &targets,
        reference,
        params,
        &mut chosen,
        &ik_opts,
        opt.link_orientation_smoothing_mm,
    );

    let q_path = hold_unreachable(&chosen, &seed, &mut diag);

    // --- 3. time parameterization
    let (timing, mut extra_notes) = time_path(&q_path, &reference.points, vmax, amax, params, opt);
    if link.smoothed + link.kept > 0 {
        extra_notes.push(format!(
            "link moves: head orientation smoothed on {} points (at most {:.2}° from the reference), {} kept (no solution on their branch)",
            link.smoothed, link.max_deviation_deg, link.kept
        ));
    }
    timing_diagnostics(&timing, &mut diag);
    branch_jump_diagnostics(speed_issue, &q_path, &mut diag);
    let points = trajectory_points(&q_path, &timing);
    let diagnostics = diag
        .into_iter()
        .enumerate()
        .filter(|(_, v)| !v.is_empty())
        .map(|(ref_index, issues)| PointDiagnostic { ref_index, issues })
        .collect();
    Ok(Plan {
        trajectory: JointTrajectory {
            joint_names: robot.joint_names(),
            points,
        },
        diagnostics,
        notes: extra_notes,
        policy: None,
    })
}

/// Every IK solution (all branches, whole-turn variants) of every reference pose turned by
/// each sampled head rotation δ within the tolerance; a pose with none gets its reason
/// (joint limit or out of reach) as a diagnostic.
fn candidate_layers(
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
fn branch_search(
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
fn hold_unreachable(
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

/// The timing's findings as point diagnostics: swaths printed slower than asked (on their
/// first point) and points where the swath speed is not held.
fn timing_diagnostics(timing: &crate::timing::Timing, diag: &mut [Vec<PointIssue>]) {
    for sw in &timing.lowered_swaths {
        diag[sw.first].push(PointIssue::SpeedLowered {
            swath_first: sw.first,
            swath_last: sw.last,
            speed_mm_s: sw.speed_mm_s,
            requested_mm_s: sw.requested_mm_s,
        });
    }
    for &k in &timing.not_held {
        diag[k].push(PointIssue::SpeedNotHeld {
            speed_mm_s: timing.speed_mm_s[k],
        });
    }
}

/// A branch jump: an edge no feasible one could replace that moves a joint by more than
/// [`BRANCH_JUMP_DEG`] between two points (a flip); slower continuous edges are left to
/// the time parameterization, which names the binding joint.
fn branch_jump_diagnostics(
    mut speed_issue: Vec<bool>,
    q_path: &[Joints],
    diag: &mut [Vec<PointIssue>],
) {
    let n = q_path.len();
    for i in 1..n {
        if speed_issue[i] {
            let jump = (0..N_JOINTS)
                .map(|j| (q_path[i][j] - q_path[i - 1][j]).abs())
                .fold(0.0, f64::max);
            speed_issue[i] = jump > BRANCH_JUMP_DEG.to_radians();
        }
    }
    for (i, bad) in speed_issue.iter().enumerate() {
        if *bad {
            diag[i].push(PointIssue::BranchJump {
                reason:
                    "no IK branch reachable from the previous point within the joint speed limits"
                        .into(),
            });
        }
    }
}

/// Joint speed and acceleration limits of `robot`. The time parameterization needs a real
/// acceleration limit per joint, never a guess: a joint without one is an error naming it.
fn joint_limits(robot: &Robot) -> Result<(Joints, Joints), PlanError> {
    let vmax: Joints = std::array::from_fn(|j| robot.joints()[j].max_velocity_rad_s);
    let mut amax: Joints = [0.0; N_JOINTS];
    for (j, a) in amax.iter_mut().enumerate() {
        let spec = &robot.joints()[j];
        *a = spec
            .max_acceleration_rad_s2
            .ok_or_else(|| PlanError::MissingAccelLimit {
                joint: spec.name.clone(),
            })?;
    }
    Ok((vmax, amax))
}

/// The print-grade planner's time parameterization of `q_path` (one joint vector per point of
/// `pts`): from rest to rest, each swath at one print speed (lowered where a joint limit
/// requires it), link moves at up to the link speed, every joint within `velocity_factor` /
/// `acceleration_factor` of its limits as sampled. Returns the timing and its notes (lowered
/// swaths, segments still over a limit).
fn time_path(
    q_path: &[Joints],
    pts: &[uv_core::reference::ReferencePoint],
    vmax: Joints,
    amax: Joints,
    params: &PlannerParams,
    opt: &OptimalParams,
) -> (crate::timing::Timing, Vec<String>) {
    let s_mm: Vec<f64> = pts.iter().map(|p| p.s_m * 1000.0).collect();
    let print: Vec<bool> = pts.iter().map(|p| p.print).collect();
    let (limits, tparams) = timing_inputs(vmax, amax, params, opt);
    let n = q_path.len();
    // the print points of each swath (notes) and its moves (speeds, segments): from the
    // point before its first print point, whose move arriving there prints
    let swaths = swath_ranges(&print);
    // what each swath is asked for: the requested speed, or the lowest any swath holds
    let mut asked: Vec<f64> = vec![params.print_speed_mm_s; swaths.len()];
    // per point, the share of its speed cap (on ṡ²) the samples allow (below)
    let mut x_scale = vec![1.0; n];
    let profile = |asked: &[f64], x_scale: &[f64]| {
        parameterize_scaled(
            q_path,
            &s_mm,
            &print,
            &limits,
            &tparams,
            Some(asked),
            x_scale,
        )
    };
    let mut timing = profile(&asked, &x_scale);
    if opt.uniform_print_speed && !timing.lowered_swaths.is_empty() {
        let slowest = timing
            .lowered_swaths
            .iter()
            .map(|sw| sw.speed_mm_s)
            .fold(params.print_speed_mm_s, f64::min);
        asked = vec![slowest; swaths.len()];
        timing = profile(&asked, &x_scale);
    }
    // fit the samples as a bridge interpolates them; what is left is stretched (below)
    let sampled_binding = reprofile_to_samples(
        q_path,
        &print,
        &limits,
        &tparams,
        opt.uniform_print_speed,
        &mut timing,
        &mut asked,
        &mut x_scale,
        &profile,
    );
    // the profile's own velocities (q′·ṡ) are the tangents the bridge interpolates with
    // (`uv_rsi::interp`), so the cubic it streams has the profile's accelerations
    let over = enforce_discrete_limits_detailed(
        q_path,
        &mut timing.t_s,
        &mut timing.velocities_rad_s,
        &print,
        &limits,
        &tparams,
        400,
    );
    let notes = speed_notes(
        &timing,
        &print,
        &sampled_binding,
        &asked,
        over.len(),
        params,
        opt,
    );
    (timing, notes)
}

/// The timing's limits (the joints' own speed and acceleration limits, `vmax` / `amax`) and
/// parameters (the planner's speeds, the print-grade planner's factors and tolerances).
fn timing_inputs(
    vmax: Joints,
    amax: Joints,
    params: &PlannerParams,
    opt: &OptimalParams,
) -> (TimingLimits, TimingParams) {
    let limits = TimingLimits {
        max_velocity_rad_s: vmax,
        max_acceleration_rad_s2: amax,
    };
    let tparams = TimingParams {
        print_speed_mm_s: params.print_speed_mm_s,
        link_speed_mm_s: params.link_speed_mm_s,
        velocity_factor: opt.velocity_factor,
        acceleration_factor: opt.acceleration_factor,
        hold_tolerance: opt.speed_hold_tolerance,
        tangential_acceleration_share: opt.tangential_acceleration_share,
    };
    (limits, tparams)
}

/// Rounds of re-profiling to fit the samples (see [`reprofile_to_samples`]).
const SAMPLED_ROUNDS: usize = 40;
/// Points on either side of a link segment over a limit whose caps are lowered.
const SAMPLED_WINDOW: usize = 3;
/// A lowered cap aims at this share of the limit.
const SAMPLED_MARGIN: f64 = 0.9;

/// The profile is exact for the continuous path; the samples are what the robot gets:
/// check them as a bridge interpolates them (before: differences of central-difference
/// velocities, which the bridge's cubic exceeded by up to 3× on the windshield, so it
/// refused every plan). Where a link segment is over a limit, the speed caps of the
/// points around it are lowered (by the ratio, tapered over `SAMPLED_WINDOW` points on
/// either side) and the whole profile is redone, so that the speed stays a profile of
/// the joint limits rather than a patchwork of stretched segments. (Before session 11
/// each offending segment's duration was stretched by up to 1.5× per pass; the
/// stretches cascaded into their neighbours, and the windshield's links, 9.6 m, took
/// 198 s of its 226 s job, at 1–140 mm/s; now 99.9 s.) A swath whose print segments are
/// over a limit is slowed by the square root of its worst ratio (accelerations scale with
/// the speed squared) — every swath with `uniform_print_speed`. Whatever is left after
/// `SAMPLED_ROUNDS` rounds is stretched as before.
///
/// Returns, per swath, the worst print segment over a limit in the last round that had one.
#[allow(clippy::too_many_arguments)]
fn reprofile_to_samples(
    q_path: &[Joints],
    print: &[bool],
    limits: &TimingLimits,
    tparams: &TimingParams,
    uniform_print_speed: bool,
    timing: &mut crate::timing::Timing,
    asked: &mut Vec<f64>,
    x_scale: &mut [f64],
    profile: &impl Fn(&[f64], &[f64]) -> crate::timing::Timing,
) -> Vec<Option<OverLimit>> {
    let n = q_path.len();
    let runs = print_runs(print);
    let mut in_run = vec![false; n];
    for &(a, b) in &runs {
        in_run[a..=b].fill(true);
    }
    let n_swaths = runs.len();
    // per swath: the worst segment over a limit as sampled, in the last round that had one
    let mut sampled_binding: Vec<Option<OverLimit>> = vec![None; n_swaths];
    for _ in 0..SAMPLED_ROUNDS {
        let all = sampled_over_limits(
            q_path,
            &timing.t_s,
            Some(&timing.velocities_rad_s),
            limits,
            tparams,
        );
        if all.is_empty() {
            break;
        }
        let mut worst: Vec<Option<OverLimit>> = vec![None; n_swaths];
        let mut lowered_caps = false;
        for o in &all {
            if print[o.segment + 1] {
                note_worst_print_segment(&runs, o, &mut worst);
                continue;
            }
            lowered_caps |= lower_caps_around(o, &in_run, x_scale);
        }
        let any_print = worst.iter().any(Option::is_some);
        if !any_print && !lowered_caps {
            break;
        }
        if any_print {
            lower_print_speeds(
                &timing.speed_mm_s,
                &runs,
                &worst,
                uniform_print_speed,
                asked,
            );
            for (w, o) in worst.into_iter().enumerate() {
                if o.is_some() {
                    sampled_binding[w] = o;
                }
            }
        }
        *timing = profile(asked, x_scale);
    }
    sampled_binding
}

/// Records `o`, a print segment over a limit as sampled, in `worst` (per swath of `runs`)
/// where it is the first or the farthest over of its swath.
#[inline]
fn note_worst_print_segment(
    runs: &[(usize, usize)],
    o: &OverLimit,
    worst: &mut [Option<OverLimit>],
) {
    if let Some(w) = runs
        .iter()
        .position(|&(a, b)| a <= o.segment && o.segment < b)
    {
        if worst[w].is_none_or(|x| o.ratio > x.ratio) {
            worst[w] = Some(*o);
        }
    }
}

/// Lowers the speed caps (`x_scale`, on ṡ²) of the points around `o`, a link segment over a
/// limit as sampled, towards [`SAMPLED_MARGIN`] of the limit: by its ratio at the segment,
/// tapered (Hann) over [`SAMPLED_WINDOW`] points on either side, print-run points
/// (`in_run`) untouched. Returns whether any cap was lowered.
#[inline]
fn lower_caps_around(o: &OverLimit, in_run: &[bool], x_scale: &mut [f64]) -> bool {
    let n = in_run.len();
    let mut lowered_caps = false;
    // a speed scales with √x, an acceleration with x
    let target = if o.acceleration {
        SAMPLED_MARGIN / o.ratio
    } else {
        (SAMPLED_MARGIN / o.ratio).powi(2)
    };
    let (k, last) = (o.segment, o.segment + 1);
    for m in k.saturating_sub(SAMPLED_WINDOW)..(last + SAMPLED_WINDOW + 1).min(n) {
        if in_run[m] {
            continue;
        }
        let dist = if m <= k { k - m } else { m - last } as f64;
        let w = hann(dist / (SAMPLED_WINDOW as f64 + 1.0));
        x_scale[m] = (x_scale[m] * (1.0 - w * (1.0 - target))).max(1e-6);
        lowered_caps = true;
    }
    lowered_caps
}

/// The speeds `asked` of the swaths (`runs`) after a round whose `worst` print segments (per
/// swath) were over a limit as sampled: each such swath at its held speed (`speed_mm_s`
/// over its interior; what it was asked, if less) slowed by 2 % and the square root of its
/// ratio (accelerations scale with the speed squared); with `uniform_print_speed` every
/// swath at the slowest held speed, slowed the same way by the worst ratio.
fn lower_print_speeds(
    speed_mm_s: &[f64],
    runs: &[(usize, usize)],
    worst: &[Option<OverLimit>],
    uniform_print_speed: bool,
    asked: &mut Vec<f64>,
) {
    let held: Vec<f64> = runs
        .iter()
        .map(|&(first, last)| held_mm_s(speed_mm_s, first, last))
        .collect();
    if uniform_print_speed {
        let r = worst.iter().flatten().map(|o| o.ratio).fold(1.0, f64::max);
        let slowest = held.iter().copied().fold(asked[0], f64::min);
        *asked = vec![slowest * 0.98 / r.sqrt(); runs.len()];
    } else {
        for (w, o) in worst.iter().enumerate() {
            if let Some(o) = o {
                asked[w] = held[w].min(asked[w]) * 0.98 / o.ratio.sqrt();
            }
        }
    }
}

/// One note per swath printed below the requested speed, naming what binds; with
/// `uniform_print_speed` the speed every swath got; and how many print segments are still
/// over a limit as sampled (`over`).
fn speed_notes(
    timing: &crate::timing::Timing,
    print: &[bool],
    sampled_binding: &[Option<OverLimit>],
    asked: &[f64],
    over: usize,
    params: &PlannerParams,
    opt: &OptimalParams,
) -> Vec<String> {
    let swaths = swath_ranges(print);
    let runs = print_runs(print);
    let joint_name = |j: usize| format!("A{}", j + 1);
    let mut notes: Vec<String> = Vec::new();
    // one note per swath printed below the requested speed, naming what binds
    for (w, &(first, last)) in swaths.iter().enumerate() {
        let speed = held_mm_s(&timing.speed_mm_s, runs[w].0, runs[w].1);
        // (a NaN speed, no interior point, counts as held)
        if speed.is_nan() || speed >= params.print_speed_mm_s * (1.0 - opt.speed_hold_tolerance) {
            continue;
        }
        let lowered = timing
            .lowered_swaths
            .iter()
            .find(|sw| sw.first == first)
            .and_then(|sw| sw.binding.clone());
        if opt.uniform_print_speed && sampled_binding[w].is_none() && lowered.is_none() {
            continue; // held back by another swath: the uniform note says so
        }
        let why = match (&sampled_binding[w], lowered) {
            (Some(o), _) => format!(
                "{} {} as sampled at point {}",
                joint_name(o.joint),
                if o.acceleration { "acceleration" } else { "speed" },
                o.segment
            ),
            (None, Some(bd)) if bd.allows_mm_s > speed * 1.05 => format!(
                "the acceleration into and along the swath (the least static limit, {} {} at point {}, allows {:.1} mm/s)",
                joint_name(bd.joint),
                bd.limit,
                bd.point,
                bd.allows_mm_s
            ),
            (None, Some(bd)) => format!(
                "{} {} at point {} (allows {:.1} mm/s)",
                joint_name(bd.joint),
                bd.limit,
                bd.point,
                bd.allows_mm_s
            ),
            (None, None) => {
                "the acceleration along its lead-in / lead-out (too short for the requested speed)"
                    .into()
            }
        };
        notes.push(format!(
            "swath at points {first}..{last}: printed at {speed:.1} mm/s (requested {:.1}), limited by {why}",
            params.print_speed_mm_s
        ));
    }
    if opt.uniform_print_speed && !notes.is_empty() {
        let speed = asked.first().copied().unwrap_or(params.print_speed_mm_s);
        notes.push(format!(
            "uniform_print_speed: every swath printed at {:.1} mm/s (requested {:.1})",
            speed.min(params.print_speed_mm_s),
            params.print_speed_mm_s
        ));
    }
    if over > 0 {
        notes.push(format!(
            "{over} print segments exceed a joint limit as sampled (as a bridge interpolates them)"
        ));
    }
    notes
}

/// The speed the profile holds swath `first..=last` at: the least over its interior points.
fn held_mm_s(speed_mm_s: &[f64], first: usize, last: usize) -> f64 {
    let (ia, ib) = crate::timing::interior(first, last);
    speed_mm_s[ia..=ib]
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
}

/// The samples of `q_path` at `timing`'s times and velocities, point k carrying
/// `ref_index = k`.
fn trajectory_points(q_path: &[Joints], timing: &crate::timing::Timing) -> Vec<TrajectoryPoint> {
    q_path
        .iter()
        .enumerate()
        .map(|(k, q)| TrajectoryPoint {
            t_s: timing.t_s[k],
            positions_rad: *q,
            velocities_rad_s: Some(timing.velocities_rad_s[k]),
            ref_index: Some(k),
        })
        .collect()
}

/// Time any planner's joint path (one vector per reference point: MOVE, GA, PSO, a policy's
/// rollout) the way the print-grade planner times its own, so that it starts and ends at rest
/// and keeps every joint within the speed and acceleration limits as the RSI bridge will
/// interpolate it ([`crate::TimingMode::WithinLimits`]). A jittery path is slowed down where its
/// joint accelerations demand it (the notes say by how much). The nominal timing
/// ([`crate::arc_length_times`]) instead moves at the print/link speeds from the first point
/// on, as the paper's comparisons do.
pub fn time_within_limits(
    robot: &Robot,
    reference: &ReferencePath,
    q_path: &[Joints],
    params: &PlannerParams,
    opt: &OptimalParams,
) -> Result<(JointTrajectory, Vec<String>), PlanError> {
    let pts = &reference.points;
    if pts.is_empty() {
        return Err(PlanError::EmptyReference);
    }
    if q_path.len() != pts.len() {
        return Err(PlanError::Params {
            path: "trajectory".into(),
            reason: format!(
                "{} joint vectors for {} reference points",
                q_path.len(),
                pts.len()
            ),
        });
    }
    let (vmax, amax) = joint_limits(robot)?;
    let (timing, notes) = time_path(q_path, pts, vmax, amax, params, opt);
    let points = trajectory_points(q_path, &timing);
    Ok((
        JointTrajectory {
            joint_names: robot.joint_names(),
            points,
        },
        notes,
    ))
}

/// Low-pass filter the free head rotation δ inside each swath (5-point moving average,
/// three passes) and re-solve each point on the branch and turns it had.
fn smooth_rotation(
    kin: &Kinematics,
    tcp: FrameId,
    targets: &[Isometry3<f64>],
    reference: &ReferencePath,
    chosen: &mut [Option<Candidate>],
    ik_opts: &IkOptions,
) {
    let n = chosen.len();
    if chosen.iter().flatten().all(|c| c.delta_rad == 0.0) {
        return;
    }
    let mut delta: Vec<f64> = chosen
        .iter()
        .map(|c| c.map(|c| c.delta_rad).unwrap_or(0.0))
        .collect();
    for _ in 0..3 {
        let src = delta.clone();
        for k in 0..n {
            if !reference.points[k].print || chosen[k].is_none() {
                continue;
            }
            let (mut sum, mut cnt) = (0.0, 0.0);
            for m in k.saturating_sub(2)..=(k + 2).min(n - 1) {
                if reference.points[m].print && chosen[m].is_some() {
                    sum += src[m];
                    cnt += 1.0;
                }
            }
            delta[k] = sum / cnt;
        }
    }
    for k in 0..n {
        let Some(c) = chosen[k] else { continue };
        if (delta[k] - c.delta_rad).abs() < 1e-12 {
            continue;
        }
        let pose = targets[k] * head_rotation(delta[k]);
        if let Some(s) = resolve_on_branch(kin, tcp, &pose, ik_opts, &c) {
            chosen[k] = Some(Candidate::new(&s, delta[k]));
        }
    }
}

/// `pose` solved again on the configuration branch of `c`, nearest to its joint values,
/// if that solution is within 0.2 rad (summed over the joints) of them: how both smoothing
/// steps move a point without leaving its branch.
fn resolve_on_branch(
    kin: &Kinematics,
    tcp: FrameId,
    pose: &Isometry3<f64>,
    ik_opts: &IkOptions,
    c: &Candidate,
) -> Option<IkSolution> {
    let sols = kin.solve_within_limits(tcp, pose, ik_opts).ok()?;
    sols.iter()
        .filter(|s| s.config == c.config)
        .min_by(|a, b| l1(&a.q_rad, &c.q).total_cmp(&l1(&b.q_rad, &c.q)))
        .filter(|s| l1(&s.q_rad, &c.q) < 0.2)
        .copied()
}

/// Points on either side of a print run (from the point before its first drop to its last)
/// whose orientation the link smoothing leaves as the reference has it.
const LINK_SMOOTHING_MARGIN_POINTS: usize = 3;

/// What [`smooth_link_orientation`] did.
#[derive(Debug, Clone, Copy, Default)]
struct LinkSmoothing {
    /// Link points re-solved with a smoothed orientation.
    smoothed: usize,
    /// Link points whose smoothed pose had no solution on their branch (kept as they were).
    kept: usize,
    /// Largest angle between a re-solved point's head orientation and its reference
    /// orientation (free rotation δ included), degrees.
    max_deviation_deg: f64,
}

/// Hann window on [−1, 1]: 1 at 0, falling smoothly (C¹) to 0 at ±1.
fn hann(x: f64) -> f64 {
    if x.abs() >= 1.0 {
        0.0
    } else {
        0.5 * (1.0 + (std::f64::consts::PI * x).cos())
    }
}

/// Smooth the head orientation on the link moves (retract / return / approach) and re-solve
/// each of their points on the branch and turns it had; the TCP positions stay exact.
///
/// The importer slerps the orientation uniformly within each G-code block, so its rate per
/// mm steps at every block boundary; the joints kink there, and at link speeds the bridge's
/// cubic through the samples sees an acceleration that slows the links down. Each link
/// point's orientation `R_k` (free rotation δ included) becomes `R_k · exp(α_k · r̄_k)`,
/// `r̄_k` the Hann-weighted mean (half-width `half_width_mm` of link-equivalent length) of
/// the rotation vectors `log(R_kᵀ R_m)` of its neighbours; `α_k` ramps from 0 to 1 (raised
/// cosine) over `half_width_mm` away from the protected points: every print run and
/// [`LINK_SMOOTHING_MARGIN_POINTS`] points on either side keep their orientation.
///
/// The length along the path, mm, is the TCP arc length, or for a turn on the spot the turn
/// at the link rotation speed (degrees · `link_speed_mm_s` / `link_rotation_speed_deg_s`),
/// whichever is more, so that a reorientation without travel is smoothed too.
#[allow(clippy::too_many_arguments)]
fn smooth_link_orientation(
    kin: &Kinematics,
    tcp: FrameId,
    targets: &[Isometry3<f64>],
    reference: &ReferencePath,
    params: &PlannerParams,
    chosen: &mut [Option<Candidate>],
    ik_opts: &IkOptions,
    half_width_mm: f64,
) -> LinkSmoothing {
    let mut out = LinkSmoothing::default();
    let n = chosen.len();
    if half_width_mm.is_nan() || half_width_mm <= 0.0 || n < 3 || targets.len() != n {
        return out;
    }
    let pts = &reference.points;
    let protected = link_protected_points(pts, n);
    if protected.iter().all(|&p| p) {
        return out;
    }
    let window = LinkWindow::new(targets, pts, chosen, &protected, params, half_width_mm);
    for k in 0..n {
        if protected[k] {
            continue;
        }
        let Some(c) = chosen[k] else { continue };
        let Some(correction_rad) = window.correction_rad(k) else {
            continue;
        };
        let head = window.head_in_base[k] * UnitQuaternion::from_scaled_axis(correction_rad);
        let pose = Isometry3::from_parts(targets[k].translation, head);
        match resolve_on_branch(kin, tcp, &pose, ik_opts, &c) {
            Some(s) => {
                chosen[k] = Some(Candidate::new(&s, c.delta_rad));
                out.smoothed += 1;
                out.max_deviation_deg = out
                    .max_deviation_deg
                    .max(targets[k].rotation.angle_to(&head).to_degrees());
            }
            _ => out.kept += 1,
        }
    }
    out
}

/// Per point of the `n`, whether the link smoothing leaves its orientation as it is: the
/// print runs of `pts` and [`LINK_SMOOTHING_MARGIN_POINTS`] points on either side.
fn link_protected_points(pts: &[uv_core::reference::ReferencePoint], n: usize) -> Vec<bool> {
    let print: Vec<bool> = pts.iter().map(|p| p.print).collect();
    let mut protected = vec![false; n];
    for (first, last) in print_runs(&print) {
        let a = first.saturating_sub(LINK_SMOOTHING_MARGIN_POINTS);
        let b = (last + LINK_SMOOTHING_MARGIN_POINTS).min(n - 1);
        protected[a..=b].iter_mut().for_each(|p| *p = true);
    }
    protected
}

/// What [`smooth_link_orientation`] weighs each point's neighbours with, per point: its head
/// orientation now, its place along the path, the length it stands for and its distance to
/// the nearest protected point.
struct LinkWindow {
    /// The head orientation each point has now (in base_link): reference · Rz(δ).
    head_in_base: Vec<UnitQuaternion<f64>>,
    /// Link-equivalent length along the path, mm.
    u_mm: Vec<f64>,
    /// The length each sample stands for, mm (the weights integrate over the path).
    spacing_mm: Vec<f64>,
    /// Distance to the nearest protected point, mm (none: unbounded).
    to_protected_mm: Vec<f64>,
    /// Half-width of the Hann window and of the ramp from the protected points, mm.
    half_width_mm: f64,
}

impl LinkWindow {
    /// The window over `chosen`'s points (`targets` their reference poses in base_link,
    /// `pts` the reference points, `protected` from [`link_protected_points`]).
    fn new(
        targets: &[Isometry3<f64>],
        pts: &[uv_core::reference::ReferencePoint],
        chosen: &[Option<Candidate>],
        protected: &[bool],
        params: &PlannerParams,
        half_width_mm: f64,
    ) -> Self {
        let n = chosen.len();
        // the head orientation each point has now (in base_link): reference · Rz(δ)
        let head_in_base: Vec<UnitQuaternion<f64>> = (0..n)
            .map(|k| {
                let delta_rad = chosen[k].map(|c| c.delta_rad).unwrap_or(0.0);
                (targets[k] * head_rotation(delta_rad)).rotation
            })
            .collect();
        let u_mm = link_equivalent_length_mm(pts, &head_in_base, params);
        // the length each sample stands for (the weights integrate over the path)
        let spacing_mm: Vec<f64> = (0..n)
            .map(|k| 0.5 * (u_mm[(k + 1).min(n - 1)] - u_mm[k.saturating_sub(1)]))
            .collect();
        let to_protected_mm = distance_to_protected_mm(&u_mm, protected);
        LinkWindow {
            head_in_base,
            u_mm,
            spacing_mm,
            to_protected_mm,
            half_width_mm,
        }
    }

    /// The smoothing's rotation vector at point `k` (in its head frame, rad): the
    /// Hann-weighted mean of its neighbours' rotation vectors seen from it, times the ramp
    /// from the nearest protected point; `None` where there is nothing to turn.
    #[inline]
    fn correction_rad(&self, k: usize) -> Option<Vector3<f64>> {
        let (u_mm, head_in_base) = (&self.u_mm, &self.head_in_base);
        let (n, half_width_mm) = (u_mm.len(), self.half_width_mm);
        // Hann-weighted mean of the neighbours' rotation vectors seen from this point
        let (mut sum_rad, mut sum_w) = (Vector3::zeros(), 0.0);
        let mut m = k;
        while m > 0 && u_mm[k] - u_mm[m - 1] < half_width_mm {
            m -= 1;
        }
        while m < n && u_mm[m] - u_mm[k] < half_width_mm {
            let w = hann((u_mm[m] - u_mm[k]) / half_width_mm) * self.spacing_mm[m];
            sum_rad += (head_in_base[k].inverse() * head_in_base[m]).scaled_axis() * w;
            sum_w += w;
            m += 1;
        }
        if sum_w <= 0.0 {
            return None;
        }
        let ramp = 0.5
            * (1.0
                - (std::f64::consts::PI * (self.to_protected_mm[k] / half_width_mm).min(1.0))
                    .cos());
        let correction_rad = sum_rad * (ramp / sum_w);
        if correction_rad.norm() < 1e-12 {
            return None;
        }
        Some(correction_rad)
    }
}

/// Link-equivalent length along the path at each point, mm: per step the TCP travel or the
/// turn of the head (`head_in_base`) at the link rotation speed, whichever is more.
fn link_equivalent_length_mm(
    pts: &[uv_core::reference::ReferencePoint],
    head_in_base: &[UnitQuaternion<f64>],
    params: &PlannerParams,
) -> Vec<f64> {
    let n = head_in_base.len();
    let mm_per_deg = params.link_speed_mm_s / params.link_rotation_speed_deg_s;
    let mut u_mm = vec![0.0; n];
    for k in 1..n {
        let ds_mm = ((pts[k].s_m - pts[k - 1].s_m) * 1000.0).max(0.0);
        let turn_deg = head_in_base[k - 1].angle_to(&head_in_base[k]).to_degrees();
        u_mm[k] = u_mm[k - 1] + ds_mm.max(turn_deg * mm_per_deg);
    }
    u_mm
}

/// Per point at `u_mm` along the path, the distance to the nearest `protected` point, mm
/// (none: unbounded).
fn distance_to_protected_mm(u_mm: &[f64], protected: &[bool]) -> Vec<f64> {
    let n = u_mm.len();
    let mut to_protected_mm = vec![f64::INFINITY; n];
    let mut last_protected: Option<f64> = None;
    for k in 0..n {
        if protected[k] {
            last_protected = Some(u_mm[k]);
        }
        if let Some(u) = last_protected {
            to_protected_mm[k] = u_mm[k] - u;
        }
    }
    let mut next_protected: Option<f64> = None;
    for k in (0..n).rev() {
        if protected[k] {
            next_protected = Some(u_mm[k]);
        }
        if let Some(u) = next_protected {
            to_protected_mm[k] = to_protected_mm[k].min(u - u_mm[k]);
        }
    }
    to_protected_mm
}

fn l1(a: &Joints, b: &Joints) -> f64 {
    (0..N_JOINTS).map(|j| (a[j] - b[j]).abs()).sum()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use nalgebra::Matrix3;
    use uv_core::reference::{Placement, RefFrame, ReferencePoint};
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

    /// Two swaths joined by a link (retract, return, approach) whose head tilt is slerped
    /// per block of 4 points at alternating rates, as the importer does: the rate of turn
    /// steps at every block boundary. The turn per mm is small enough (as on the
    /// windshield's links) that the TCP travel, not the turn, sets the smoothing length.
    fn blocky_link_reference() -> ReferencePath {
        let down = Matrix3::from_columns(&[Vector3::y(), Vector3::x(), -Vector3::z()]);
        let down = UnitQuaternion::from_matrix(&down);
        let tilt =
            |deg: f64| down * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), deg.to_radians());
        // (position in base_link, m; tilt, degrees; print)
        let mut pts: Vec<(Vector3<f64>, f64, bool)> = Vec::new();
        let block_rate_deg_per_mm = |k: usize| if (k / 4) % 2 == 0 { 0.02 } else { 0.06 };
        for (swath, x) in [1.70, 1.75].iter().enumerate() {
            for k in 0..=260 {
                let y = -0.13 + k as f64 * 0.001;
                pts.push((Vector3::new(*x, y, 0.9), 0.0, (30..=230).contains(&k)));
            }
            if swath == 0 {
                let mut tilt_deg = 0.0;
                for k in 0..48 {
                    tilt_deg += block_rate_deg_per_mm(k);
                    let z = 0.9 + (k + 1) as f64 * 0.001;
                    pts.push((Vector3::new(1.70, 0.13, z), tilt_deg, false));
                }
                for k in 0..48 {
                    tilt_deg -= block_rate_deg_per_mm(k);
                    let f = (k + 1) as f64 / 48.0;
                    let p = Vector3::new(1.70 + 0.05 * f, 0.13 - 0.26 * f, 0.948);
                    pts.push((p, tilt_deg, false));
                }
                for k in 1..48 {
                    let z = 0.948 - k as f64 * 0.001;
                    pts.push((Vector3::new(1.75, -0.13, z), 0.0, false));
                }
            }
        }
        let mut s = 0.0;
        let mut prev: Option<Vector3<f64>> = None;
        let points = pts
            .iter()
            .enumerate()
            .map(|(i, (p, tilt_deg, print))| {
                if let Some(q) = prev {
                    s += (p - q).norm();
                }
                prev = Some(*p);
                ReferencePoint {
                    position_m: *p,
                    frame_from_tcp: tilt(*tilt_deg).to_rotation_matrix().into_inner(),
                    s_m: s,
                    print: *print,
                    source_line: i as u32 + 1,
                }
            })
            .collect();
        ReferencePath {
            frame_id: RefFrame::BaseLink,
            base_from_workpiece: Placement::identity(),
            points,
        }
    }

    #[test]
    fn link_orientation_smoothing_keeps_positions_and_swaths_and_smooths_the_joints() {
        let robot = load_robot(default_robot_params_path()).unwrap();
        let tcp = robot.frame("tcp").unwrap();
        let reference = blocky_link_reference();
        let targets = reference.poses_in_base();
        let params = PlannerParams::default();
        let off = OptimalParams {
            link_orientation_smoothing_mm: 0.0,
            ..OptimalParams::default()
        };
        let on = OptimalParams {
            link_orientation_smoothing_mm: 10.0,
            ..OptimalParams::default()
        };
        let plan_off = plan_optimal(&robot, tcp, &reference, &params, &off).unwrap();
        let plan_on = plan_optimal(&robot, tcp, &reference, &params, &on).unwrap();
        let (a, b) = (&plan_off.trajectory.points, &plan_on.trajectory.points);
        let print: Vec<bool> = reference.points.iter().map(|p| p.print).collect();
        let mut protected = vec![false; print.len()];
        for (first, last) in print_runs(&print) {
            let lo = first.saturating_sub(LINK_SMOOTHING_MARGIN_POINTS);
            let hi = (last + LINK_SMOOTHING_MARGIN_POINTS).min(print.len() - 1);
            protected[lo..=hi].iter_mut().for_each(|p| *p = true);
        }
        let mut max_err_mm: f64 = 0.0;
        let mut max_dev_deg: f64 = 0.0;
        for k in 0..b.len() {
            let pose = robot.fk(&b[k].positions_rad, tcp);
            max_err_mm = max_err_mm
                .max((pose.translation.vector - targets[k].translation.vector).norm() * 1e3);
            max_dev_deg =
                max_dev_deg.max(pose.rotation.angle_to(&targets[k].rotation).to_degrees());
            if protected[k] {
                assert_eq!(a[k].positions_rad, b[k].positions_rad, "point {k} moved");
            }
        }
        assert!(max_err_mm < 1e-6, "{max_err_mm} mm");
        assert!(max_dev_deg < 5.0, "{max_dev_deg}°");
        assert!(plan_on.notes.iter().any(|n| n.contains("link moves")));
        // the largest second difference of a joint over the link points on straight legs
        // (a corner of the TCP path, which the smoothing keeps, and its neighbours aside)
        let corner = |k: usize| -> bool {
            k == 0
                || k + 1 >= targets.len()
                || (targets[k + 1].translation.vector - 2.0 * targets[k].translation.vector
                    + targets[k - 1].translation.vector)
                    .norm()
                    > 1e-9
        };
        let kink = |p: &[TrajectoryPoint]| -> f64 {
            (2..p.len() - 2)
                .filter(|&k| !protected[k - 1] && !protected[k] && !protected[k + 1])
                .filter(|&k| !corner(k - 1) && !corner(k) && !corner(k + 1))
                .flat_map(|k| {
                    (0..N_JOINTS).map(move |j| {
                        (p[k + 1].positions_rad[j] - 2.0 * p[k].positions_rad[j]
                            + p[k - 1].positions_rad[j])
                            .abs()
                    })
                })
                .fold(0.0, f64::max)
        };
        assert!(kink(b) < 0.7 * kink(a), "{} vs {}", kink(b), kink(a));
        // (the job time is not asserted: the sampled-limit check of the timing, not only the
        // kinks, sets the link speeds)
    }
}
