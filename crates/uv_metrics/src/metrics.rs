//! The metrics: the one place where "how good is this trajectory" is defined.
//!
//! Every metric below states the paper's equation (Zhang et al., §3.2 and §5.4), its unit
//! and, where the paper is ambiguous, the definition chosen here. All positions are
//! compared in `base_link`: reference points given in the workpiece frame are mapped
//! through `base_from_workpiece` first; the trajectory's TCP is `robot.fk(q, tcp)`.
//!
//! # Correspondence
//! A *compared point* pairs a trajectory sample with a reference point: the samples that
//! carry `ref_index` with that point, or, when no sample carries one, sample k with
//! reference point k (the counts must then match). Accuracy metrics use the compared points
//! only; smoothness, speed and feasibility metrics use every sample.
//!
//! # Accuracy (compared points i = 1..N)
//! * **Position error** (Eq. 29, `p_i − p_i^ref`): `e_i = p_i − p_i^ref`, mm, in base_link
//!   axes. `max_position_error_mm = max |e_i|`; `rms_position_error_mm = sqrt(mean |e_i|²)`.
//! * **Path deviation** (Eq. 11, `E_P = ‖P_p,t − P_near,t‖`): distance from `p_i` to the
//!   nearest point of the reference *polyline* (segments between consecutive reference
//!   points, link moves included), mm; see [`crate::polyline`] for the search.
//! * **Per-plane errors** (Table 4, Fig. 11): `mse_mm2.xz = mean(e_x² + e_z²)` and likewise
//!   for xy and yz (mm²); `max_error_mm.xz = max sqrt(e_x² + e_z²)` (mm).
//! * **Orientation error**: the error rotation `R_err = (R_i^ref)ᵀ R_i` (the actual TCP
//!   frame seen from the reference TCP frame; Eq. 29's `R_iᵀ R_i^ref` is its inverse).
//!   - *geodesic* angle of `R_err` (= `‖log(R_err)‖`, the angle of Eq. 29's log term), deg;
//!     `max_orientation_error_deg` is its maximum.
//!   - *Eq. 12* `E_e = sqrt((φ_err² + θ_err² + ψ_err²)/3)`, deg, with the Euler-angle errors
//!     taken as the KUKA A, B, C angles (Z-Y'-X'', `R = Rz(A)·Ry(B)·Rx(C)`) **of `R_err`**.
//!     Differencing the absolute A, B, C of the two frames instead would jump by 360° and
//!     blow up near B = ±90°; for small errors both agree to first order.
//!     `max_orientation_error_eq12_deg` is its maximum.
//! * **Completion** (Eq. 13–15): `C_t = len(L_t) / len(L_m)`, with `len(L_t)` the length of
//!   the polyline through the TCP positions of the compared points up to point t (Eq. 14) and
//!   `len(L_m)` the length of the reference polyline (Eq. 15). `completion` is `C` at the
//!   last compared point: 1 for a trajectory that follows the whole path, < 1 when it stops
//!   short or cuts corners, > 1 when it wanders (jitter lengthens the path).
//! * **Path accuracy** (Eq. 10, 16): `AC_t = E_P,t [mm] + E_e,t [deg] + C_t`, i.e. the
//!   Eq. 11 deviation in mm plus the Eq. 12 error in degrees plus the completion so far.
//!   The paper does not give units; mm and degrees weigh 1 mm like 1°, the scale of a
//!   print-head tolerance. `ac_mean`, `ac_max` over the compared points. Note that an exact
//!   trajectory has `AC_t = C_t`, so `ac_max = 1` and `ac_mean ≈ 0.5` for it.
//!
//! # Smoothness (all samples k = 1..M)
//! * **Eq. 30** `joint_smoothness = Σ_{k=2}^{M−1} Σ_j (q_{k+1,j} − 2q_{k,j} + q_{k−1,j})²`,
//!   rad², on the samples as given (it depends on the sampling: compare trajectories of
//!   one sampling).
//! * **Joint velocity** `v_k,j`, rad/s: the given `velocities_rad_s` when the trajectory has
//!   them (M values at `t_k`), else forward differences `(q_{k+1} − q_k)/(t_{k+1} − t_k)`
//!   (M − 1 values at the interval midpoints). `joint_velocity_std[j]` = population standard
//!   deviation of `v_·,j` (Fig. 12).
//! * **Joint velocity change** (Fig. 13, "standard deviation of velocity fluctuations"):
//!   `Δv_k,j = v_{k+1,j} − v_k,j`, rad/s per sample (not divided by time);
//!   `joint_velocity_change_std[j]` its population standard deviation.
//! * **TCP velocity** `u_k = (p_{k+1} − p_k)/(t_{k+1} − t_k)`, mm/s, per base_link axis, at
//!   interval midpoints (always from FK positions, so it is what the head does).
//! * **Velocity variation rate** (Fig. 16–17; the paper's word, chosen as the TCP
//!   acceleration): `a_k = (u_{k+1} − u_k)/(t_mid,k+1 − t_mid,k)`, mm/s², per axis;
//!   `cartesian_velocity_variation_std.{x,y,z}` its population standard deviation.
//! * **Speed uniformity**: `tcp_speed_cv = std(|u_k|)/mean(|u_k|)` over the *print*
//!   intervals, dimensionless (ink density follows speed). An interval k→k+1 prints when it
//!   lies between two compared points and the reference point of the later one has
//!   `print: true` (ref.json: "the move arriving here prints"). `null` without print
//!   intervals or with zero mean speed.
//!
//! # Feasibility (all samples)
//! * `joint_limit_violations`: number of (sample, joint) pairs outside the URDF limits.
//! * `max_joint_speed_ratio = max |v_k,j| / v_max,j` (URDF velocity limit).
//! * `max_joint_accel_ratio = max |a_k,j| / a_max,j` with `a_k,j = Δv_k,j / Δt` (Δt between
//!   the velocity samples) and `a_max` from params/robot.yaml; `null` when no joint has an
//!   acceleration limit, 0 with fewer than two velocity samples.

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;
use uv_core::reference::ReferencePath;
use uv_kinematics::{FrameId, Robot, N_JOINTS};

use crate::error::{MetricsError, Result};
use crate::polyline::PolylineIndex;
use crate::trajectory::JointTrajectory;

/// A value per Cartesian plane.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PerPlane {
    pub xz: f64,
    pub xy: f64,
    pub yz: f64,
}

/// A value per base_link axis.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PerAxis {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// The evaluator's summary: see the module doc for each definition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// max |p_i − p_i^ref| (Eq. 29), mm.
    pub max_position_error_mm: f64,
    /// max ‖p_i − P_near‖ (Eq. 11), mm.
    pub max_path_deviation_mm: f64,
    /// Mean squared error per plane (Table 4), mm².
    pub mse_mm2: PerPlane,
    /// Max error per plane (Fig. 11), mm.
    pub max_error_mm: PerPlane,
    /// Max geodesic orientation error, deg.
    pub max_orientation_error_deg: f64,
    /// Completion C at the last compared point (Eq. 13–15).
    pub completion: f64,
    /// Mean of AC_t (Eq. 16).
    pub ac_mean: f64,
    /// Max of AC_t (Eq. 16).
    pub ac_max: f64,
    /// Eq. 30, rad².
    pub joint_smoothness: f64,
    /// Per-joint std of joint velocity, rad/s.
    pub joint_velocity_std: [f64; N_JOINTS],
    /// Per-joint std of the joint-velocity change between samples, rad/s.
    pub joint_velocity_change_std: [f64; N_JOINTS],
    /// Per-axis std of the TCP velocity variation rate, mm/s².
    pub cartesian_velocity_variation_std: PerAxis,
    /// Coefficient of variation of the TCP speed on print intervals.
    pub tcp_speed_cv: Option<f64>,
    /// (sample, joint) pairs outside the position limits.
    pub joint_limit_violations: usize,
    /// max |v| / v_max over samples and joints.
    pub max_joint_speed_ratio: f64,
    /// max |a| / a_max over samples and joints (`None`: no acceleration limits).
    pub max_joint_accel_ratio: Option<f64>,
    // ---- extras ----
    /// sqrt(mean |e_i|²), mm.
    pub rms_position_error_mm: f64,
    /// Mean Eq. 11 deviation, mm.
    pub mean_path_deviation_mm: f64,
    /// Max Eq. 12 error (Euler ABC of the error rotation, RMS), deg.
    pub max_orientation_error_eq12_deg: f64,
    /// Mean geodesic orientation error, deg.
    pub mean_orientation_error_deg: f64,
    /// Mean TCP speed on print intervals, mm/s (`None` without print intervals).
    pub tcp_print_speed_mean_mm_s: Option<f64>,
    /// max |e_i| over the compared points whose reference point prints (the swaths, without
    /// lead-ins, lead-outs and links), mm (`None` without print points).
    pub max_print_position_error_mm: Option<f64>,
    /// Per-joint max |v| / v_max.
    pub joint_speed_ratio: [f64; N_JOINTS],
    /// Per-joint max |a| / a_max (`None` where the joint has no acceleration limit).
    pub joint_accel_ratio: [Option<f64>; N_JOINTS],
    /// len(L_t) at the end (Eq. 14), mm.
    pub path_length_mm: f64,
    /// len(L_m) (Eq. 15), mm.
    pub reference_length_mm: f64,
    /// Trajectory duration, s.
    pub duration_s: f64,
    /// Samples in the trajectory.
    pub trajectory_samples: usize,
    /// Points in the reference.
    pub reference_points: usize,
    /// Compared (trajectory, reference) pairs.
    pub compared_points: usize,
}

/// The per-point and per-sample series behind [`Metrics`] (for plots and reports).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Sample index of each compared point.
    pub compared_sample: Vec<usize>,
    /// Reference index of each compared point.
    pub compared_ref: Vec<usize>,
    /// Reference arc length of each compared point, mm.
    pub s_ref_mm: Vec<f64>,
    /// e_i = p_i − p_i^ref per compared point, mm, base_link axes.
    pub error_in_base_mm: Vec<Vector3<f64>>,
    /// |e_i|, mm.
    pub position_error_mm: Vec<f64>,
    /// Eq. 11 distance, mm.
    pub path_deviation_mm: Vec<f64>,
    /// Geodesic angle, deg.
    pub orientation_error_deg: Vec<f64>,
    /// Eq. 12, deg.
    pub orientation_error_eq12_deg: Vec<f64>,
    /// C_t.
    pub completion: Vec<f64>,
    /// AC_t.
    pub ac: Vec<f64>,
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// TCP position per sample, base_link, mm.
    pub tcp_in_base_mm: Vec<Vector3<f64>>,
    /// Times of the joint velocity samples, s.
    pub joint_velocity_t_s: Vec<f64>,
    /// Joint velocities, rad/s.
    pub joint_velocity_rad_s: Vec<[f64; N_JOINTS]>,
    /// Interval midpoint times, s.
    pub tcp_velocity_t_s: Vec<f64>,
    /// TCP velocity per interval, base_link, mm/s.
    pub tcp_velocity_mm_s: Vec<Vector3<f64>>,
    /// Whether each interval prints.
    pub interval_prints: Vec<bool>,
}

/// Metrics and their series.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub metrics: Metrics,
    pub series: Series,
}

/// Accuracy of one compared point (see the module doc).
#[derive(Debug, Clone, Copy, Default)]
struct PointAccuracy {
    error_in_base_mm: Vector3<f64>,
    path_deviation_mm: f64,
    orientation_error_deg: f64,
    orientation_error_eq12_deg: f64,
}

/// Threads for FK and per-point accuracy (wall time only).
const MAX_THREADS: usize = 8;
/// Below this many samples per thread, spawning costs more than it saves.
const MIN_SAMPLES_PER_THREAD: usize = 2048;

/// Evaluates trajectories against one reference with one robot (the reference is prepared
/// once: mapped to base_link and indexed for nearest-point queries).
#[derive(Debug, Clone)]
pub struct Evaluator<'a> {
    robot: &'a Robot,
    tcp: FrameId,
    reference: &'a ReferencePath,
    ref_in_base_m: PolylineIndex,
    ref_rotation_in_base: Vec<UnitQuaternion<f64>>,
    /// Cumulative reference arc length in base_link, mm.
    ref_s_mm: Vec<f64>,
}

/// Population mean and standard deviation (0, 0 for no values).
pub fn mean_std(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let (n, sum) = values
        .clone()
        .fold((0usize, 0.0), |(n, s), v| (n + 1, s + v));
    if n == 0 {
        return (0.0, 0.0);
    }
    let mean = sum / n as f64;
    let var = values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
    (mean, var.sqrt())
}

impl<'a> Evaluator<'a> {
    /// Prepares `reference` (non-empty, finite; ref.json's own checks) for `robot`'s `tcp`.
    pub fn new(robot: &'a Robot, tcp: FrameId, reference: &'a ReferencePath) -> Result<Self> {
        if reference.points.is_empty() {
            return Err(MetricsError::Reference {
                why: "has no points".into(),
            });
        }
        reference
            .check("reference")
            .map_err(MetricsError::ReferenceContract)?;
        // the one reference → pose conversion (uv_core): the same poses as the planners'
        let (positions, rotations): (Vec<Vector3<f64>>, Vec<UnitQuaternion<f64>>) = reference
            .poses_in_base()
            .into_iter()
            .map(|x| (x.translation.vector, x.rotation))
            .unzip();
        let mut ref_s_mm = Vec::with_capacity(positions.len());
        let mut s = 0.0;
        for (i, p) in positions.iter().enumerate() {
            if i > 0 {
                s += (p - positions[i - 1]).norm() * 1e3;
            }
            ref_s_mm.push(s);
        }
        Ok(Evaluator {
            robot,
            tcp,
            reference,
            ref_in_base_m: PolylineIndex::new(positions),
            ref_rotation_in_base: rotations,
            ref_s_mm,
        })
    }

    /// Reference positions in base_link, m.
    pub fn reference_in_base_m(&self) -> &[Vector3<f64>] {
        self.ref_in_base_m.points()
    }

    /// Reference arc length per point (base_link), mm.
    pub fn reference_s_mm(&self) -> &[f64] {
        &self.ref_s_mm
    }

    /// (sample, reference index) pairs; see the module doc.
    fn correspondence(&self, traj: &JointTrajectory, file: &str) -> Result<Vec<(usize, usize)>> {
        let n_ref = self.reference.points.len();
        if !traj.has_ref_index() {
            if traj.points.len() != n_ref {
                return Err(MetricsError::LengthMismatch {
                    file: file.to_owned(),
                    trajectory_points: traj.points.len(),
                    reference_points: n_ref,
                });
            }
            return Ok((0..n_ref).map(|k| (k, k)).collect());
        }
        let mut pairs = Vec::new();
        for (k, p) in traj.points.iter().enumerate() {
            if let Some(r) = p.ref_index {
                if r >= n_ref {
                    return Err(uv_core::CoreError::RefIndex {
                        file: file.to_owned(),
                        point: k,
                        ref_index: r,
                        why: format!("the reference has {n_ref} points (0..={})", n_ref - 1),
                    }
                    .into());
                }
                pairs.push((k, r));
            }
        }
        Ok(pairs)
    }

    /// FK of samples `first..first + tcp_in_base_mm.len()` into `tcp_in_base_mm` (mm) and
    /// the accuracy of `pairs` (all within those samples, in order) into `accuracy`.
    fn fk_and_accuracy(
        &self,
        traj: &JointTrajectory,
        first: usize,
        pairs: &[(usize, usize)],
        tcp_in_base_mm: &mut [Vector3<f64>],
        accuracy: &mut [PointAccuracy],
    ) -> Result<()> {
        let mut next_pair = pairs.iter().zip(accuracy.iter_mut()).peekable();
        for (i, out) in tcp_in_base_mm.iter_mut().enumerate() {
            let k = first + i;
            let pose = self.robot.fk(&traj.points[k].positions_rad, self.tcp);
            if !(pose.translation.vector.iter().all(|v| v.is_finite())
                && pose.rotation.coords.iter().all(|v| v.is_finite()))
            {
                return Err(MetricsError::NonFiniteFk { point: k });
            }
            *out = pose.translation.vector * 1e3;
            let Some((&(_, r), pa)) = next_pair.next_if(|(p, _)| p.0 == k) else {
                continue;
            };
            let p_m = pose.translation.vector;
            let path_deviation_mm = self
                .ref_in_base_m
                .nearest(&p_m, r)
                .map_or(f64::NAN, |n| n.distance * 1e3);
            let r_err = self.ref_rotation_in_base[r].inverse() * pose.rotation;
            let (c, b, a) = r_err.euler_angles();
            *pa = PointAccuracy {
                error_in_base_mm: (p_m - self.ref_in_base_m.points()[r]) * 1e3,
                path_deviation_mm,
                orientation_error_deg: r_err.angle().to_degrees(),
                orientation_error_eq12_deg: ((a * a + b * b + c * c) / 3.0).sqrt().to_degrees(),
            };
        }
        Ok(())
    }

    /// Evaluates `traj` (named `file` in errors): the accuracy of the compared points, then
    /// the smoothness, speed and feasibility of the whole trajectory, each in a step of its
    /// own below.
    pub fn evaluate(&self, traj: &JointTrajectory, file: &str) -> Result<Evaluation> {
        traj.check(file)?;
        traj.check_joint_names(file, &self.robot.joint_names())?;
        let pairs = self.correspondence(traj, file)?;
        let mut s = Series::with_capacity(pairs.len());
        let accuracy = self.fk_and_accuracy_parallel(traj, &pairs, &mut s.tcp_in_base_mm)?;
        s.t_s = traj.points.iter().map(|p| p.t_s).collect();
        let sums = self.compared_series(&pairs, &accuracy, &mut s);
        let whole = self.whole_trajectory(traj, &pairs, &mut s);
        let metrics = self.metrics(traj, &pairs, &s, &sums, whole);
        Ok(Evaluation { metrics, series: s })
    }

    /// The steps over every sample: the joint and TCP velocity series (into `s`) with their
    /// spreads, the print intervals and the TCP speed on them, and the feasibility.
    fn whole_trajectory(
        &self,
        traj: &JointTrajectory,
        pairs: &[(usize, usize)],
        s: &mut Series,
    ) -> WholeTrajectory {
        joint_velocity_series(traj, s);
        let jv = &s.joint_velocity_rad_s;
        let joint_velocity_std = std::array::from_fn(|j| mean_std(jv.iter().map(|v| v[j])).1);
        let joint_velocity_change_std =
            std::array::from_fn(|j| mean_std(jv.windows(2).map(|w| w[1][j] - w[0][j])).1);
        let cartesian_velocity_variation_std = tcp_velocity_series(s);
        self.mark_print_intervals(pairs, s);
        let print_speeds = s
            .tcp_velocity_mm_s
            .iter()
            .zip(&s.interval_prints)
            .filter(|(_, &p)| p)
            .map(|(u, _)| u.norm());
        let any_print = s.interval_prints.iter().any(|&p| p);
        let (speed_mean, speed_std) = mean_std(print_speeds);
        let tcp_speed_cv = (any_print && speed_mean > 0.0).then(|| speed_std / speed_mean);
        let feasible = self.feasibility(traj, s);
        WholeTrajectory {
            joint_smoothness: joint_smoothness(traj),
            joint_velocity_std,
            joint_velocity_change_std,
            cartesian_velocity_variation_std,
            tcp_speed_cv,
            tcp_print_speed_mean_mm_s: any_print.then_some(speed_mean),
            feasible,
        }
    }

    /// The summary of `traj`'s compared `pairs`: the maxima and means of the series `s`,
    /// the per-plane errors and path lengths of `sums`, and the figures of `whole`.
    fn metrics(
        &self,
        traj: &JointTrajectory,
        pairs: &[(usize, usize)],
        s: &Series,
        sums: &AccuracySums,
        whole: WholeTrajectory,
    ) -> Metrics {
        let n_cmp = pairs.len().max(1) as f64;
        let max_of = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        let mean_of = |v: &[f64]| v.iter().sum::<f64>() / n_cmp;
        let feasible = whole.feasible;
        Metrics {
            max_position_error_mm: max_of(&s.position_error_mm),
            max_path_deviation_mm: max_of(&s.path_deviation_mm),
            mse_mm2: PerPlane {
                xz: sums.sq.xz / n_cmp,
                xy: sums.sq.xy / n_cmp,
                yz: sums.sq.yz / n_cmp,
            },
            max_error_mm: sums.max_plane,
            max_orientation_error_deg: max_of(&s.orientation_error_deg),
            completion: s.completion.last().copied().unwrap_or(0.0),
            ac_mean: mean_of(&s.ac),
            ac_max: max_of(&s.ac),
            joint_smoothness: whole.joint_smoothness,
            joint_velocity_std: whole.joint_velocity_std,
            joint_velocity_change_std: whole.joint_velocity_change_std,
            cartesian_velocity_variation_std: whole.cartesian_velocity_variation_std,
            tcp_speed_cv: whole.tcp_speed_cv,
            joint_limit_violations: feasible.joint_limit_violations,
            max_joint_speed_ratio: feasible
                .joint_speed_ratio
                .iter()
                .copied()
                .fold(0.0, f64::max),
            max_joint_accel_ratio: feasible
                .joint_accel_ratio
                .iter()
                .flatten()
                .copied()
                .reduce(f64::max),
            rms_position_error_mm: (s.position_error_mm.iter().map(|e| e * e).sum::<f64>() / n_cmp)
                .sqrt(),
            mean_path_deviation_mm: mean_of(&s.path_deviation_mm),
            max_orientation_error_eq12_deg: max_of(&s.orientation_error_eq12_deg),
            mean_orientation_error_deg: mean_of(&s.orientation_error_deg),
            tcp_print_speed_mean_mm_s: whole.tcp_print_speed_mean_mm_s,
            max_print_position_error_mm: s
                .compared_ref
                .iter()
                .zip(&s.position_error_mm)
                .filter(|(r, _)| self.reference.points[**r].print)
                .map(|(_, e)| *e)
                .reduce(f64::max),
            joint_speed_ratio: feasible.joint_speed_ratio,
            joint_accel_ratio: feasible.joint_accel_ratio,
            path_length_mm: sums.traversed_mm,
            reference_length_mm: sums.ref_len_mm,
            duration_s: s.t_s.last().copied().unwrap_or(0.0)
                - s.t_s.first().copied().unwrap_or(0.0),
            trajectory_samples: traj.points.len(),
            reference_points: self.reference.points.len(),
            compared_points: pairs.len(),
        }
    }

    /// FK of every sample (into `tcp_in_base_mm`) and the accuracy of the compared ones:
    /// independent per sample, so done in parallel chunks (wall time only; the result does
    /// not depend on it). The first error in sample order wins.
    fn fk_and_accuracy_parallel(
        &self,
        traj: &JointTrajectory,
        pairs: &[(usize, usize)],
        tcp_in_base_mm: &mut Vec<Vector3<f64>>,
    ) -> Result<Vec<PointAccuracy>> {
        let m = traj.points.len();
        *tcp_in_base_mm = vec![Vector3::zeros(); m];
        let mut accuracy = vec![PointAccuracy::default(); pairs.len()];
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(MAX_THREADS)
            .min(m / MIN_SAMPLES_PER_THREAD)
            .max(1);
        if threads == 1 {
            self.fk_and_accuracy(traj, 0, pairs, tcp_in_base_mm, &mut accuracy)?;
            return Ok(accuracy);
        }
        let chunk = m.div_ceil(threads);
        std::thread::scope(|scope| {
            let mut handles = Vec::with_capacity(threads);
            let mut positions: &mut [Vector3<f64>] = tcp_in_base_mm;
            let mut acc: &mut [PointAccuracy] = &mut accuracy;
            let mut pair_start = 0;
            for start in (0..m).step_by(chunk) {
                let len = chunk.min(m - start);
                let pair_end =
                    pair_start + pairs[pair_start..].partition_point(|p| p.0 < start + len);
                let (pos_here, pos_rest) = std::mem::take(&mut positions).split_at_mut(len);
                let (acc_here, acc_rest) =
                    std::mem::take(&mut acc).split_at_mut(pair_end - pair_start);
                positions = pos_rest;
                acc = acc_rest;
                let pairs_here = &pairs[pair_start..pair_end];
                pair_start = pair_end;
                handles.push(scope.spawn(move || {
                    self.fk_and_accuracy(traj, start, pairs_here, pos_here, acc_here)
                }));
            }
            // the first error in sample order wins; a panic (a bug) goes on up
            handles
                .into_iter()
                .try_for_each(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
        })?;
        Ok(accuracy)
    }

    /// The per-compared-point series (errors, completion, AC) in order, and the sums the
    /// per-plane errors and the path length are made of.
    fn compared_series(
        &self,
        pairs: &[(usize, usize)],
        accuracy: &[PointAccuracy],
        s: &mut Series,
    ) -> AccuracySums {
        let mut sums = AccuracySums {
            ref_len_mm: self.ref_s_mm.last().copied().unwrap_or(0.0),
            ..AccuracySums::default()
        };
        let mut prev: Option<Vector3<f64>> = None;
        for (&(k, r), pa) in pairs.iter().zip(accuracy) {
            let e_mm = pa.error_in_base_mm;
            let (xz2, xy2, yz2) = (
                e_mm.x * e_mm.x + e_mm.z * e_mm.z,
                e_mm.x * e_mm.x + e_mm.y * e_mm.y,
                e_mm.y * e_mm.y + e_mm.z * e_mm.z,
            );
            sums.sq.xz += xz2;
            sums.sq.xy += xy2;
            sums.sq.yz += yz2;
            sums.max_plane.xz = sums.max_plane.xz.max(xz2.sqrt());
            sums.max_plane.xy = sums.max_plane.xy.max(xy2.sqrt());
            sums.max_plane.yz = sums.max_plane.yz.max(yz2.sqrt());
            let p_mm = s.tcp_in_base_mm[k];
            if let Some(q) = prev {
                sums.traversed_mm += (p_mm - q).norm();
            }
            prev = Some(p_mm);
            let completion = if sums.ref_len_mm > 0.0 {
                sums.traversed_mm / sums.ref_len_mm
            } else {
                1.0
            };
            s.compared_sample.push(k);
            s.compared_ref.push(r);
            s.s_ref_mm.push(self.ref_s_mm[r]);
            s.error_in_base_mm.push(e_mm);
            s.position_error_mm.push(e_mm.norm());
            s.path_deviation_mm.push(pa.path_deviation_mm);
            s.orientation_error_deg.push(pa.orientation_error_deg);
            s.orientation_error_eq12_deg
                .push(pa.orientation_error_eq12_deg);
            s.completion.push(completion);
            s.ac.push(pa.path_deviation_mm + pa.orientation_error_eq12_deg + completion);
        }
        sums
    }

    /// Interval k → k+1 prints when it lies between compared points (k0, r0), (k1, r1)
    /// (k0 ≤ k < k1) and reference point r1 prints.
    fn mark_print_intervals(&self, pairs: &[(usize, usize)], s: &mut Series) {
        s.interval_prints = vec![false; s.t_s.len().saturating_sub(1)];
        for w in pairs.windows(2) {
            if self.reference.points[w[1].1].print {
                s.interval_prints[w[0].0..w[1].0].fill(true);
            }
        }
    }

    /// Joint limit violations and the speed and acceleration ratios to the robot's limits,
    /// from the joint velocity series.
    fn feasibility(&self, traj: &JointTrajectory, s: &Series) -> Feasibility {
        let joints = self.robot.joints();
        let (jv, jt) = (&s.joint_velocity_rad_s, &s.joint_velocity_t_s);
        Feasibility {
            joint_limit_violations: traj
                .points
                .iter()
                .map(|p| {
                    joints
                        .iter()
                        .zip(&p.positions_rad)
                        .filter(|(spec, &q)| !spec.contains(q, 0.0))
                        .count()
                })
                .sum(),
            joint_speed_ratio: std::array::from_fn(|j| {
                let vmax = joints[j].max_velocity_rad_s;
                jv.iter().map(|v| v[j].abs() / vmax).fold(0.0, f64::max)
            }),
            joint_accel_ratio: std::array::from_fn(|j| {
                joints[j].max_acceleration_rad_s2.map(|amax| {
                    jv.windows(2)
                        .zip(jt.windows(2))
                        .map(|(v, t)| ((v[1][j] - v[0][j]) / (t[1] - t[0])).abs() / amax)
                        .fold(0.0, f64::max)
                })
            }),
        }
    }
}

/// Sums over the compared points that [`Evaluator::evaluate`] turns into metrics.
#[derive(Debug, Default)]
struct AccuracySums {
    /// Σ of the squared per-plane errors, mm².
    sq: PerPlane,
    /// Largest per-plane errors, mm.
    max_plane: PerPlane,
    /// Length of the TCP path through the compared points, mm.
    traversed_mm: f64,
    /// Length of the reference polyline, mm.
    ref_len_mm: f64,
}

/// What [`Evaluator::evaluate`] finds over every sample (smoothness, print speed,
/// feasibility), before it becomes part of [`Metrics`].
#[derive(Debug)]
struct WholeTrajectory {
    /// Eq. 30, rad².
    joint_smoothness: f64,
    /// Per-joint std of joint velocity, rad/s.
    joint_velocity_std: [f64; N_JOINTS],
    /// Per-joint std of the joint-velocity change between samples, rad/s.
    joint_velocity_change_std: [f64; N_JOINTS],
    /// Per-axis std of the TCP velocity variation rate, mm/s².
    cartesian_velocity_variation_std: PerAxis,
    /// Coefficient of variation of the TCP speed on print intervals.
    tcp_speed_cv: Option<f64>,
    /// Mean TCP speed on print intervals, mm/s.
    tcp_print_speed_mean_mm_s: Option<f64>,
    feasible: Feasibility,
}

/// What [`Evaluator::feasibility`] finds.
#[derive(Debug)]
struct Feasibility {
    joint_limit_violations: usize,
    joint_speed_ratio: [f64; N_JOINTS],
    joint_accel_ratio: [Option<f64>; N_JOINTS],
}

impl Series {
    /// An empty series with room for `n_compared` compared points.
    fn with_capacity(n_compared: usize) -> Self {
        Series {
            compared_sample: Vec::with_capacity(n_compared),
            compared_ref: Vec::with_capacity(n_compared),
            s_ref_mm: Vec::with_capacity(n_compared),
            error_in_base_mm: Vec::with_capacity(n_compared),
            position_error_mm: Vec::with_capacity(n_compared),
            path_deviation_mm: Vec::with_capacity(n_compared),
            orientation_error_deg: Vec::with_capacity(n_compared),
            orientation_error_eq12_deg: Vec::with_capacity(n_compared),
            completion: Vec::with_capacity(n_compared),
            ac: Vec::with_capacity(n_compared),
            ..Series::default()
        }
    }
}

/// The joint velocities: the given ones on every sample, or differences of the positions
/// at the interval midpoints (M − 1 values).
fn joint_velocity_series(traj: &JointTrajectory, s: &mut Series) {
    let m = traj.points.len();
    s.joint_velocity_t_s.reserve(m);
    s.joint_velocity_rad_s.reserve(m);
    if traj.has_velocities() {
        for p in &traj.points {
            s.joint_velocity_t_s.push(p.t_s);
            // has_velocities: every point has them
            s.joint_velocity_rad_s
                .push(p.velocities_rad_s.unwrap_or([0.0; N_JOINTS]));
        }
    } else {
        for w in traj.points.windows(2) {
            let dt = w[1].t_s - w[0].t_s;
            s.joint_velocity_t_s.push(0.5 * (w[0].t_s + w[1].t_s));
            s.joint_velocity_rad_s.push(std::array::from_fn(|j| {
                (w[1].positions_rad[j] - w[0].positions_rad[j]) / dt
            }));
        }
    }
}

/// Eq. 30: Σ over consecutive sample triples and joints of the squared second difference.
fn joint_smoothness(traj: &JointTrajectory) -> f64 {
    traj.points
        .windows(3)
        .map(|w| {
            (0..N_JOINTS)
                .map(|j| {
                    let d =
                        w[2].positions_rad[j] - 2.0 * w[1].positions_rad[j] + w[0].positions_rad[j];
                    d * d
                })
                .sum::<f64>()
        })
        .sum()
}

/// The TCP velocity at the interval midpoints (from `s.tcp_in_base_mm` and `s.t_s`) and
/// the per-axis standard deviation of its rate of change.
fn tcp_velocity_series(s: &mut Series) -> PerAxis {
    let m = s.t_s.len();
    s.tcp_velocity_t_s.reserve(m);
    s.tcp_velocity_mm_s.reserve(m);
    for k in 0..m.saturating_sub(1) {
        let dt = s.t_s[k + 1] - s.t_s[k];
        s.tcp_velocity_t_s.push(0.5 * (s.t_s[k] + s.t_s[k + 1]));
        s.tcp_velocity_mm_s
            .push((s.tcp_in_base_mm[k + 1] - s.tcp_in_base_mm[k]) / dt);
    }
    let axis_std = |a: usize| {
        let rates = s
            .tcp_velocity_mm_s
            .windows(2)
            .zip(s.tcp_velocity_t_s.windows(2))
            .map(move |(u, t)| (u[1][a] - u[0][a]) / (t[1] - t[0]));
        mean_std(rates).1
    };
    PerAxis {
        x: axis_std(0),
        y: axis_std(1),
        z: axis_std(2),
    }
}

/// One-shot [`Evaluator::new`] + [`Evaluator::evaluate`]; the trajectory is named
/// "trajectory" in errors.
pub fn evaluate(
    robot: &Robot,
    tcp: FrameId,
    reference: &ReferencePath,
    trajectory: &JointTrajectory,
) -> Result<Evaluation> {
    Evaluator::new(robot, tcp, reference)?.evaluate(trajectory, "trajectory")
}
