//! The robot model: a serial chain of six revolute joints read from a URDF.
//!
//! Nothing about a particular robot lives in this code: joint origins, axes, limits and
//! frames all come from the URDF (via `urdf-rs`, confined to [`Robot::from_urdf`]), the TCP
//! and the acceleration limits from the robot parameter file ([`crate::params`]).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{
    Isometry3, Matrix3, Matrix6, Quaternion, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};

use crate::error::KinematicsError;
use crate::sincos::sin_cos_batch;

pub use uv_core::{Joints, N_JOINTS};

/// One actuated joint with its limits.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// URDF joint name, e.g. `joint_3`.
    pub name: String,
    pub lower_rad: f64,
    pub upper_rad: f64,
    pub max_velocity_rad_s: f64,
    pub max_effort: f64,
    /// Not part of URDF; set from the robot parameter file.
    pub max_acceleration_rad_s2: Option<f64>,
}

impl JointSpec {
    /// Whether `q_rad` lies within the position limits (inclusive, with `tol_rad` slack).
    pub fn contains(&self, q_rad: f64, tol_rad: f64) -> bool {
        q_rad >= self.lower_rad - tol_rad && q_rad <= self.upper_rad + tol_rad
    }

    /// `Ok` if within limits, else the typed error naming this joint and its limits.
    pub fn check(&self, q_rad: f64) -> Result<(), KinematicsError> {
        if !q_rad.is_finite() {
            return Err(KinematicsError::NonFinite {
                what: format!("joint {}", self.name),
                value: q_rad,
            });
        }
        if self.contains(q_rad, 0.0) {
            Ok(())
        } else {
            Err(KinematicsError::JointLimit {
                joint: self.name.clone(),
                value_deg: q_rad.to_degrees(),
                min_deg: self.lower_rad.to_degrees(),
                max_deg: self.upper_rad.to_degrees(),
            })
        }
    }
}

/// Handle of a named frame of the robot (a URDF link, or a frame added from parameters).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FrameId(usize);

#[derive(Debug, Clone)]
struct Frame {
    name: String,
    /// How many actuated joints lie between `base_link` and this frame (0..=6).
    after_joints: usize,
    /// Pose of this frame in the child link of joint `after_joints` (or the root link).
    link_from_frame: Isometry3<f64>,
    /// Its inverse, kept for the IK (which turns a target of this frame into one of link 6
    /// on every call).
    frame_from_link: Isometry3<f64>,
}

impl Frame {
    /// A frame at `link_from_frame` (with its inverse); name and joints to be set.
    fn at(link_from_frame: Isometry3<f64>) -> Frame {
        Frame {
            name: String::new(),
            after_joints: 0,
            link_from_frame,
            frame_from_link: link_from_frame.inverse(),
        }
    }
}

/// A serial 6R robot: forward kinematics for every frame, geometric Jacobian and, for
/// ortho-parallel arms with a spherical wrist, closed-form IK ([`crate::Kinematics`], which
/// pairs a robot with its [`crate::OpwSolver`]).
#[derive(Debug, Clone)]
pub struct Robot {
    name: String,
    root: String,
    joints: Vec<JointSpec>,
    /// Origin of joint i in the frame of its parent link (URDF `<origin>`).
    parent_from_joint: [Isometry3<f64>; N_JOINTS],
    /// Joint axis in the joint frame (URDF `<axis>`), unit length.
    axis_in_joint: [Unit<Vector3<f64>>; N_JOINTS],
    /// Rotation of joint i's motion `parent_from_joint[i].rotation ⊗ (cos(q/2), a sin(q/2))`
    /// is linear in cos(q/2) and sin(q/2): these are the two coefficient quaternions,
    /// `parent_from_joint[i].rotation` and `parent_from_joint[i].rotation ⊗ (0, a)`.
    joint_rot_cos: [Quaternion<f64>; N_JOINTS],
    joint_rot_sin: [Quaternion<f64>; N_JOINTS],
    frames: Vec<Frame>,
}

fn isometry_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    // URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z,
    // i.e. R = Rz(yaw) Ry(pitch) Rx(roll) — nalgebra's from_euler_angles convention.
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// Build an isometry from a translation and URDF-style roll/pitch/yaw (radians).
pub fn isometry_from_xyz_rpy_m(xyz_m: [f64; 3], rpy_rad: [f64; 3]) -> Isometry3<f64> {
    isometry_from_xyz_rpy(xyz_m, rpy_rad)
}

/// A URDF seen as a tree: each link's parent joint and the one root, with the steps
/// [`Robot::from_urdf`] is made of.
struct UrdfTree<'u> {
    urdf: &'u urdf_rs::Robot,
    joint_by_child: HashMap<&'u str, &'u urdf_rs::Joint>,
    root: String,
}

fn is_actuated(j: &urdf_rs::Joint) -> bool {
    matches!(
        j.joint_type,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous
    )
}

impl<'u> UrdfTree<'u> {
    fn not_6r(&self, reason: String) -> KinematicsError {
        KinematicsError::NotSerial6R {
            robot: self.urdf.name.clone(),
            reason,
        }
    }

    /// Each link's parent joint, the one root link, and only revolute, continuous and fixed
    /// joints.
    fn new(urdf: &'u urdf_rs::Robot) -> Result<Self, KinematicsError> {
        let not_6r = |reason: String| KinematicsError::NotSerial6R {
            robot: urdf.name.clone(),
            reason,
        };
        let mut joint_by_child: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &urdf.joints {
            if joint_by_child.insert(j.child.link.as_str(), j).is_some() {
                return Err(not_6r(format!(
                    "link '{}' has two parent joints",
                    j.child.link
                )));
            }
        }
        let roots: Vec<&str> = urdf
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !joint_by_child.contains_key(n))
            .collect();
        let root = match roots.as_slice() {
            [r] => r.to_string(),
            _ => return Err(not_6r(format!("expected one root link, found {roots:?}"))),
        };
        for j in &urdf.joints {
            match j.joint_type {
                urdf_rs::JointType::Revolute
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Fixed => {}
                ref other => {
                    return Err(not_6r(format!(
                        "joint '{}' is of type {other:?}; only revolute, continuous and fixed are supported",
                        j.name
                    )))
                }
            }
        }
        Ok(UrdfTree {
            urdf,
            joint_by_child,
            root,
        })
    }

    /// The joints from the root to `link`.
    fn path_of(&self, link: &str) -> Result<Vec<&'u urdf_rs::Joint>, KinematicsError> {
        let mut path = Vec::new();
        let mut cur = link;
        while let Some(j) = self.joint_by_child.get(cur) {
            path.push(*j);
            cur = j.parent.link.as_str();
            if path.len() > self.urdf.joints.len() {
                return Err(self.not_6r(format!("kinematic loop through link '{link}'")));
            }
        }
        path.reverse();
        Ok(path)
    }

    /// The arm: the longest actuated path. All actuated joints must lie on it, six of them.
    fn arm(&self) -> Result<Vec<&'u urdf_rs::Joint>, KinematicsError> {
        let mut arm: Vec<&urdf_rs::Joint> = Vec::new();
        for l in &self.urdf.links {
            let p: Vec<&urdf_rs::Joint> = self
                .path_of(&l.name)?
                .into_iter()
                .filter(|j| is_actuated(j))
                .collect();
            if p.len() > arm.len() {
                arm = p;
            }
        }
        let n_actuated = self.urdf.joints.iter().filter(|j| is_actuated(j)).count();
        if arm.len() != N_JOINTS || n_actuated != N_JOINTS {
            return Err(self.not_6r(format!(
                "found {n_actuated} actuated joints, {} of them in series; need exactly {N_JOINTS} in series",
                arm.len()
            )));
        }
        Ok(arm)
    }

    /// Each arm joint's origin in its parent (the fixed joints before it folded in), its
    /// axis and its limits.
    #[allow(clippy::type_complexity)]
    fn arm_joints(
        &self,
        arm: &[&urdf_rs::Joint],
    ) -> Result<
        (
            [Isometry3<f64>; N_JOINTS],
            [Unit<Vector3<f64>>; N_JOINTS],
            Vec<JointSpec>,
        ),
        KinematicsError,
    > {
        let mut parent_from_joint = [Isometry3::identity(); N_JOINTS];
        let mut axis_in_joint = [Vector3::z_axis(); N_JOINTS];
        let mut joints = Vec::with_capacity(N_JOINTS);
        for (i, j) in arm.iter().enumerate() {
            let full = self.path_of(&j.child.link)?;
            // joints on the path strictly after the previous actuated joint
            let start = if i == 0 {
                0
            } else {
                full.iter()
                    .position(|x| x.name == arm[i - 1].name)
                    .map(|p| p + 1)
                    .ok_or_else(|| {
                        self.not_6r(format!(
                            "joint '{}' does not follow '{}'",
                            j.name,
                            arm[i - 1].name
                        ))
                    })?
            };
            let mut t = Isometry3::identity();
            for x in &full[start..] {
                t *= isometry_from_xyz_rpy(*x.origin.xyz, *x.origin.rpy);
            }
            parent_from_joint[i] = t;
            let a = Vector3::from(*j.axis.xyz);
            if a.norm().is_nan() || a.norm() <= 1e-12 {
                return Err(self.not_6r(format!("joint '{}' has a zero axis", j.name)));
            }
            axis_in_joint[i] = Unit::new_normalize(a);
            let (lower, upper) = match j.joint_type {
                urdf_rs::JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                _ => (j.limit.lower, j.limit.upper),
            };
            if lower.is_nan() || upper.is_nan() || lower > upper {
                return Err(self.not_6r(format!(
                    "joint '{}' has lower limit {lower} above upper {upper}",
                    j.name
                )));
            }
            joints.push(JointSpec {
                name: j.name.clone(),
                lower_rad: lower,
                upper_rad: upper,
                max_velocity_rad_s: j.limit.velocity,
                max_effort: j.limit.effort,
                max_acceleration_rad_s2: None,
            });
        }
        Ok((parent_from_joint, axis_in_joint, joints))
    }

    /// Every link as a frame: the number of arm joints before it and its pose after the
    /// last of them.
    fn frames(&self, arm: &[&urdf_rs::Joint]) -> Result<Vec<Frame>, KinematicsError> {
        let mut frames = Vec::with_capacity(self.urdf.links.len());
        for l in &self.urdf.links {
            let path = self.path_of(&l.name)?;
            let mut after = 0;
            let mut t = Isometry3::identity();
            for x in &path {
                if is_actuated(x) {
                    after += 1;
                    t = Isometry3::identity();
                } else {
                    t *= isometry_from_xyz_rpy(*x.origin.xyz, *x.origin.rpy);
                }
            }
            // Actuated joints on this path must be a prefix of the arm.
            let on_arm = path
                .iter()
                .filter(|x| is_actuated(x))
                .zip(arm.iter())
                .all(|(a, b)| a.name == b.name);
            if !on_arm {
                return Err(self.not_6r(format!(
                    "link '{}' hangs off a joint that is not on the arm",
                    l.name
                )));
            }
            frames.push(Frame {
                name: l.name.clone(),
                after_joints: after,
                ..Frame::at(t)
            });
        }
        Ok(frames)
    }
}

impl Robot {
    /// Read a robot from a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self, KinematicsError> {
        let path = path.as_ref();
        let urdf = urdf_rs::read_file(path).map_err(|e| KinematicsError::Urdf {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_urdf(&urdf)
    }

    /// Read a robot from URDF text (`origin` names the source in errors).
    pub fn from_urdf_str(text: &str, origin: &str) -> Result<Self, KinematicsError> {
        let urdf = urdf_rs::read_from_string(text).map_err(|e| KinematicsError::Urdf {
            path: origin.to_string(),
            reason: e.to_string(),
        })?;
        Self::from_urdf(&urdf)
    }

    /// Build the model from a parsed URDF. The chain must be a tree whose actuated joints
    /// (revolute; continuous ones get ±∞ limits) form one serial path of exactly six.
    pub fn from_urdf(urdf: &urdf_rs::Robot) -> Result<Self, KinematicsError> {
        let tree = UrdfTree::new(urdf)?;
        let arm = tree.arm()?;
        let (parent_from_joint, axis_in_joint, joints) = tree.arm_joints(&arm)?;
        let frames = tree.frames(&arm)?;
        let root = tree.root;

        let joint_rot_cos = parent_from_joint.map(|t| t.rotation.into_inner());
        let joint_rot_sin = std::array::from_fn(|i| {
            joint_rot_cos[i] * Quaternion::from_parts(0.0, axis_in_joint[i].into_inner())
        });
        Ok(Robot {
            name: urdf.name.clone(),
            root,
            joints,
            parent_from_joint,
            axis_in_joint,
            joint_rot_cos,
            joint_rot_sin,
            frames,
        })
    }

    /// The URDF robot name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The root link (`base_link` for the KUKA descriptions).
    pub fn root_frame(&self) -> &str {
        &self.root
    }

    /// The six actuated joints in chain order.
    pub fn joints(&self) -> &[JointSpec] {
        &self.joints
    }

    /// Joint names in chain order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Names of all frames.
    pub fn frame_names(&self) -> Vec<&str> {
        self.frames.iter().map(|f| f.name.as_str()).collect()
    }

    /// Look a frame up by name.
    pub fn frame(&self, name: &str) -> Result<FrameId, KinematicsError> {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .map(FrameId)
            .ok_or_else(|| KinematicsError::UnknownFrame {
                frame: name.to_string(),
                known: self.frame_names().join(", "),
            })
    }

    /// Name of a frame.
    pub fn frame_name(&self, id: FrameId) -> &str {
        &self.frames[id.0].name
    }

    /// Number of actuated joints between the root and `frame`.
    pub fn joints_before(&self, frame: FrameId) -> usize {
        self.frames[frame.0].after_joints
    }

    /// Link 6's pose in `frame` (a frame after all six joints), kept from load; an error
    /// for a frame before joint 6.
    #[inline]
    pub(crate) fn frame_from_link6(
        &self,
        frame: FrameId,
    ) -> Result<&Isometry3<f64>, KinematicsError> {
        let f = &self.frames[frame.0];
        if f.after_joints != N_JOINTS {
            return Err(KinematicsError::FrameNotOnFlange {
                frame: f.name.clone(),
            });
        }
        Ok(&f.frame_from_link)
    }

    /// Whether turning `frame` about its own z axis by δ is turning the last joint by
    /// `sign`·δ: the frame's z axis is the last joint's axis itself (the same line, to
    /// 1e-12), as for a print head whose TCP lies along tool0's z. Then the frame's pose
    /// turned by δ has the IK solutions of the pose with joint 6 turned by `sign`·δ.
    pub fn z_turn_is_last_joint(&self, frame: FrameId) -> Option<f64> {
        let f = &self.frames[frame.0];
        if f.after_joints != N_JOINTS {
            return None;
        }
        let axis = self.axis_in_joint[N_JOINTS - 1].into_inner();
        let z = f.link_from_frame.rotation * Vector3::z();
        let p = f.link_from_frame.translation.vector;
        let sign = z.dot(&axis);
        let on_axis = (p - axis * axis.dot(&p)).norm() < 1e-12;
        (on_axis && z.cross(&axis).norm() < 1e-12).then_some(sign.signum())
    }

    /// Set (or add) frame `name` as `parent_from_frame` relative to frame `parent`.
    /// Used for the print-head TCP, whose calibration lives in params/.
    pub fn set_frame(
        &mut self,
        name: &str,
        parent: &str,
        parent_from_frame: Isometry3<f64>,
    ) -> Result<FrameId, KinematicsError> {
        let p = self.frame(parent)?;
        let pf = self.frames[p.0].clone();
        let frame = Frame {
            name: name.to_string(),
            after_joints: pf.after_joints,
            ..Frame::at(pf.link_from_frame * parent_from_frame)
        };
        match self.frames.iter().position(|f| f.name == name) {
            Some(i) => {
                self.frames[i] = frame;
                Ok(FrameId(i))
            }
            None => {
                self.frames.push(frame);
                Ok(FrameId(self.frames.len() - 1))
            }
        }
    }

    /// Set the acceleration limit of joint `name`.
    pub fn set_acceleration_limit(
        &mut self,
        name: &str,
        max_rad_s2: f64,
    ) -> Result<(), KinematicsError> {
        let known = self.joint_names().join(", ");
        let j = self
            .joints
            .iter_mut()
            .find(|j| j.name == name)
            .ok_or_else(|| KinematicsError::Params {
                path: "acceleration_limits_rad_s2".into(),
                reason: format!("unknown joint '{name}' (known: {known})"),
            })?;
        if !(max_rad_s2.is_finite() && max_rad_s2 > 0.0) {
            return Err(KinematicsError::Params {
                path: "acceleration_limits_rad_s2".into(),
                reason: format!(
                    "joint {name}: acceleration limit {max_rad_s2} must be a positive number"
                ),
            });
        }
        j.max_acceleration_rad_s2 = Some(max_rad_s2);
        Ok(())
    }

    /// Check every joint value against the position limits.
    pub fn check_limits(&self, q_rad: &Joints) -> Result<(), KinematicsError> {
        self.joints
            .iter()
            .zip(q_rad)
            .try_for_each(|(j, &q)| j.check(q))
    }

    /// Rotation of joint i's frame in its parent link at joint value q:
    /// `parent_from_joint[i].rotation ⊗ from_axis_angle(axis, q)`, from the sine and cosine
    /// of q/2 as a linear combination of two precomputed quaternions.
    #[inline]
    fn joint_rotation(&self, i: usize, sin_half: f64, cos_half: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::new_unchecked(
            self.joint_rot_cos[i] * cos_half + self.joint_rot_sin[i] * sin_half,
        )
    }

    /// The motion of every joint at `q_rad`, from one batch of sines and cosines.
    #[inline]
    fn joint_motions(&self, q_rad: &Joints) -> [Isometry3<f64>; N_JOINTS] {
        let (sin_half, cos_half) = sin_cos_batch(&q_rad.map(|q| 0.5 * q));
        std::array::from_fn(|i| {
            Isometry3::from_parts(
                self.parent_from_joint[i].translation,
                self.joint_rotation(i, sin_half[i], cos_half[i]),
            )
        })
    }

    /// Pose of `frame` in the root frame (`base_link`) at joint values `q_rad`.
    pub fn fk(&self, q_rad: &Joints, frame: FrameId) -> Isometry3<f64> {
        let f = &self.frames[frame.0];
        let n = f.after_joints.min(N_JOINTS);
        if n == 0 {
            return f.link_from_frame;
        }
        let motion = self.joint_motions(q_rad);
        // the first joint's motion is the pose itself (no product with the identity)
        let mut link_in_base = motion[0];
        for m in &motion[1..n] {
            link_in_base *= m;
        }
        link_in_base * f.link_from_frame
    }

    /// Poses of the six joint frames (after each joint's rotation) in the root frame.
    pub fn joint_frames(&self, q_rad: &Joints) -> [Isometry3<f64>; N_JOINTS] {
        let motion = self.joint_motions(q_rad);
        let mut out = [Isometry3::identity(); N_JOINTS];
        let mut t = Isometry3::identity();
        for (o, m) in out.iter_mut().zip(&motion) {
            t *= m;
            *o = t;
        }
        out
    }

    /// Geometric Jacobian of `frame`'s origin, expressed in the root frame:
    /// rows 0..3 map joint rates (rad/s) to linear velocity (m/s), rows 3..6 to angular
    /// velocity (rad/s). Joints after the frame contribute zero columns.
    pub fn jacobian(&self, q_rad: &Joints, frame: FrameId) -> Matrix6<f64> {
        let f = &self.frames[frame.0];
        let jf = self.joint_frames(q_rad);
        let p = if f.after_joints == 0 {
            f.link_from_frame.translation.vector
        } else {
            (jf[f.after_joints - 1] * f.link_from_frame)
                .translation
                .vector
        };
        let mut jac = Matrix6::zeros();
        for i in 0..f.after_joints {
            let z: Vector3<f64> = jf[i].rotation * self.axis_in_joint[i].into_inner();
            let o = jf[i].translation.vector;
            let v = z.cross(&(p - o));
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
        }
        jac
    }

    /// Joint axes (unit, root frame) and a point on each axis at the zero configuration.
    pub fn axes_at_zero(&self) -> ([Vector3<f64>; N_JOINTS], [Vector3<f64>; N_JOINTS]) {
        let jf = self.joint_frames(&[0.0; N_JOINTS]);
        let mut w = [Vector3::zeros(); N_JOINTS];
        let mut p = [Vector3::zeros(); N_JOINTS];
        for i in 0..N_JOINTS {
            w[i] = jf[i].rotation * self.axis_in_joint[i].into_inner();
            p[i] = jf[i].translation.vector;
        }
        (w, p)
    }
}

/// Check that a row-major 3×3 matrix is a rotation (orthonormal, det +1) within `tol`,
/// and return it re-orthonormalised. Errors name the deviation found.
pub fn rotation_from_rows(
    rows: [[f64; 3]; 3],
    tol: f64,
) -> Result<Rotation3<f64>, KinematicsError> {
    for (r, row) in rows.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(KinematicsError::NonFinite {
                    what: format!("rotation element r{r}{c}"),
                    value: *v,
                });
            }
        }
    }
    let m = uv_core::reference::matrix(&rows);
    let deviation = (m.transpose() * m - Matrix3::identity()).abs().max();
    let determinant = m.determinant();
    if deviation > tol || (determinant - 1.0).abs() > tol {
        return Err(KinematicsError::NotOrthonormal {
            deviation,
            determinant,
            tolerance: tol,
        });
    }
    Ok(Rotation3::from_matrix_eps(
        &m,
        1e-15,
        100,
        Rotation3::identity(),
    ))
}

/// Row-major rows of a rotation.
pub fn rotation_rows(r: &UnitQuaternion<f64>) -> [[f64; 3]; 3] {
    uv_core::reference::rows(r.to_rotation_matrix().matrix())
}
