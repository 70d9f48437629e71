//! Analytic forward and inverse kinematics of a UR-type 6R arm (the Elite EC series), from
//! standard DH parameters.
//!
//! Frames: `base` (the robot base, mm), `flange` (the tool flange), `tcp` (the pen tip, when a
//! tool offset is set with [`Kinematics::with_tool`]). Joints are radians in the controller's
//! convention (the angles the Elite controller reports, converted from degrees).
//!
//! The chain is the standard-DH one `A_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i)` with
//! `θ_i = q_i + offset_i`, `α = (90°, 0, 0, 90°, −90°, 0)`, `a_1 = a_4 = a_5 = a_6 = 0`,
//! `d_2 = d_3 = 0` (the UR structure: three parallel middle axes, a spherical-ish wrist with
//! offsets). The inverse has up to 8 closed-form solutions (shoulder left/right × wrist
//! flip × elbow up/down); [`Kinematics::ik`] returns the one nearest to the previous joints.
//!
//! Default parameters come from the vendor's URDFs, Elite-Robots/ROS
//! `src/elite_description/urdf/ec{63,66,612}_description.urdf` (commit 548d6e896a5f): the joint
//! origins there were converted to the DH form above and the two agree to 1e-15 for random joint
//! angles (converted by hand; the URDF and the DH chain differ by a half turn on joints 1 and 5,
//! which is [`Kinematics::theta_offset_rad`]).

#![allow(clippy::needless_range_loop)] // joint-indexed math reads better with indices

use nalgebra::{Isometry3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

use super::JointsRad;
use crate::profile::{DhConfig, RobotConfig, RobotModel};

/// DH structure that the analytic inverse needs, mm and degrees.
const UR_ALPHA_DEG: [f64; 6] = [90.0, 0.0, 0.0, 90.0, -90.0, 0.0];

/// Joint zero offsets of the Elite EC arms relative to the DH chain, rad (from the URDFs).
const ELITE_THETA_OFFSET_RAD: [f64; 6] = [PI, 0.0, 0.0, 0.0, PI, 0.0];

/// Standard DH parameters, mm and rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dh {
    /// Link offsets d_i, mm.
    pub d_mm: [f64; 6],
    /// Link lengths a_i, mm.
    pub a_mm: [f64; 6],
    /// Link twists α_i, rad.
    pub alpha_rad: [f64; 6],
}

impl Dh {
    /// The vendor's geometry of an Elite EC model (from its URDF, see the module doc).
    pub fn elite(model: RobotModel) -> Self {
        // d1, a2, a3, d4, d5, d6 in mm.
        let (d1, a2, a3, d4, d5, d6) = match model {
            RobotModel::Ec63 => (140.0, 270.0, 256.0, 103.0, 98.0, 89.0),
            RobotModel::Ec66 => (96.0, 418.0, 398.0, 122.0, 98.0, 89.0),
            RobotModel::Ec612 => (185.0, 615.0, 572.0, 174.0, 116.0, 103.0),
        };
        Self {
            d_mm: [d1, 0.0, 0.0, d4, d5, d6],
            a_mm: [0.0, -a2, -a3, 0.0, 0.0, 0.0],
            alpha_rad: UR_ALPHA_DEG.map(f64::to_radians),
        }
    }

    /// From a profile override (mm, degrees).
    pub fn from_config(c: &DhConfig) -> Self {
        Self { d_mm: c.d_mm, a_mm: c.a_mm, alpha_rad: c.alpha_deg.map(f64::to_radians) }
    }
}

/// Errors building a kinematic model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// The DH parameters are not of the UR type the analytic inverse needs.
    #[error("DH parameters are not a UR-type 6R arm: {0}")]
    NotUrType(String),
}

/// Which singularity an IK target is near.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Singularity {
    /// The wrist centre is near the shoulder axis plane (joint 1 undetermined).
    Shoulder,
    /// The arm is (nearly) stretched or folded (joint 3 near 0 or 180°).
    Elbow,
    /// Joints 4 and 6 are (nearly) aligned (joint 5 near 0 or 180°).
    Wrist,
}

/// Why a pose has no usable inverse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The pose or the reference joints are not finite.
    #[error("inverse kinematics: pose or reference joints are not finite")]
    NonFinite,
    /// No joint angles reach the pose.
    #[error("pose unreachable: {0}")]
    Unreachable(String),
    /// The nearest solution is too close to a singularity.
    #[error("pose too close to the {kind:?} singularity (margin {margin:.4}, need ≥ {min:.4})")]
    Singular {
        /// Which singularity.
        kind: Singularity,
        /// How far from it: sin of the angle (wrist, elbow) or mm (shoulder).
        margin: f64,
        /// The smallest margin accepted.
        min: f64,
    },
}

/// How close to a singularity an IK solution may be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularityMargins {
    /// Smallest distance of the wrist centre from the shoulder plane, mm.
    pub shoulder_mm: f64,
    /// Smallest |sin θ3|.
    pub elbow_sin: f64,
    /// Smallest |sin θ5|.
    pub wrist_sin: f64,
}

impl Default for SingularityMargins {
    fn default() -> Self {
        // ~2° at the elbow and wrist; 10 mm at the shoulder.
        Self { shoulder_mm: 10.0, elbow_sin: 0.035, wrist_sin: 0.035 }
    }
}

/// One IK solution with its distance from each singularity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint angles, rad (controller convention, wrapped into (−π, π]).
    pub joints: JointsRad,
    /// Distance of the wrist centre from the shoulder plane, mm.
    pub shoulder_mm: f64,
    /// |sin θ3|.
    pub elbow_sin: f64,
    /// |sin θ5|.
    pub wrist_sin: f64,
}

/// Up to eight inverse solutions of one pose, held inline (no allocation: the control loop
/// solves one pose every tick). Dereferences to a slice of the solutions found.
#[derive(Debug, Clone, Copy)]
pub struct IkSolutions {
    sols: [IkSolution; 8],
    len: usize,
}

impl IkSolutions {
    fn push(&mut self, s: IkSolution) {
        debug_assert!(self.len < self.sols.len(), "more than eight IK solutions");
        if let Some(slot) = self.sols.get_mut(self.len) {
            *slot = s;
            self.len += 1;
        }
    }
}

impl std::ops::Deref for IkSolutions {
    type Target = [IkSolution];
    fn deref(&self) -> &[IkSolution] {
        &self.sols[..self.len]
    }
}

impl<'a> IntoIterator for &'a IkSolutions {
    type Item = &'a IkSolution;
    type IntoIter = std::slice::Iter<'a, IkSolution>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// Forward and inverse kinematics of one arm, optionally with a tool (TCP) offset.
#[derive(Debug, Clone, PartialEq)]
pub struct Kinematics {
    dh: Dh,
    /// Joint zero offsets: θ_dh = q + offset, rad.
    pub theta_offset_rad: [f64; 6],
    /// The TCP in the flange frame (identity: the flange itself).
    pub flange_from_tcp: Isometry3<f64>,
    /// Singularity margins used by [`Kinematics::ik`].
    pub margins: SingularityMargins,
}

fn dh_matrix(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct,
        st,
        ct * ca,
        -ct * sa,
        a * st,
        0.0,
        sa,
        ca,
        d,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

fn to_isometry(m: &Matrix4<f64>) -> Isometry3<f64> {
    let r = Rotation3::from_matrix_unchecked(m.fixed_view::<3, 3>(0, 0).into_owned());
    Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

fn inverse_rigid(m: &Matrix4<f64>) -> Matrix4<f64> {
    let r = m.fixed_view::<3, 3>(0, 0).transpose();
    let t = -(r * Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]));
    let mut out = Matrix4::identity();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    out[(0, 3)] = t.x;
    out[(1, 3)] = t.y;
    out[(2, 3)] = t.z;
    out
}

/// Wraps an angle into (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI { w + 2.0 * PI } else { w }
}

impl Kinematics {
    /// A model from DH parameters with Elite's joint offsets; fails if they are not UR-type.
    pub fn new(dh: Dh) -> Result<Self, KinematicsError> {
        let tol = 1e-9;
        for (i, (&al, &want)) in dh.alpha_rad.iter().zip(UR_ALPHA_DEG.iter()).enumerate() {
            if (al - want.to_radians()).abs() > 1e-6 {
                return Err(KinematicsError::NotUrType(format!(
                    "alpha_{} must be {want}°, got {:.4}°",
                    i + 1,
                    al.to_degrees()
                )));
            }
        }
        for i in [0usize, 3, 4, 5] {
            if dh.a_mm[i].abs() > tol {
                return Err(KinematicsError::NotUrType(format!("a_{} must be 0, got {}", i + 1, dh.a_mm[i])));
            }
        }
        for i in [1usize, 2] {
            if dh.d_mm[i].abs() > tol {
                return Err(KinematicsError::NotUrType(format!("d_{} must be 0, got {}", i + 1, dh.d_mm[i])));
            }
        }
        if dh.a_mm[1].abs() < 1.0 || dh.a_mm[2].abs() < 1.0 || dh.d_mm[5].abs() < 1e-6 {
            return Err(KinematicsError::NotUrType("a_2, a_3 and d_6 must be non-zero".into()));
        }
        if dh.d_mm.iter().chain(dh.a_mm.iter()).any(|v| !v.is_finite()) {
            return Err(KinematicsError::NotUrType("parameters must be finite".into()));
        }
        Ok(Self {
            dh,
            theta_offset_rad: ELITE_THETA_OFFSET_RAD,
            flange_from_tcp: Isometry3::identity(),
            margins: SingularityMargins::default(),
        })
    }

    /// The arm of a profile: `robot.dh` if given, else the model's defaults (joint offsets are
    /// always Elite's).
    pub fn for_robot(robot: &RobotConfig) -> Result<Self, KinematicsError> {
        let dh = match &robot.dh {
            Some(c) => Dh::from_config(c),
            None => Dh::elite(robot.model),
        };
        Self::new(dh)
    }

    /// The same arm with the TCP at `offset_mm` in the flange frame (no rotation): `fk` and `ik`
    /// then work on the TCP pose.
    pub fn with_tool(mut self, offset_mm: [f64; 3]) -> Self {
        self.flange_from_tcp = Isometry3::translation(offset_mm[0], offset_mm[1], offset_mm[2]);
        self
    }

    /// The DH parameters.
    pub fn dh(&self) -> &Dh {
        &self.dh
    }

    fn chain(&self, q: &JointsRad) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        for i in 0..6 {
            m *= dh_matrix(
                q[i] + self.theta_offset_rad[i],
                self.dh.d_mm[i],
                self.dh.a_mm[i],
                self.dh.alpha_rad[i],
            );
        }
        m
    }

    /// Flange pose in the base frame, mm.
    pub fn base_from_flange(&self, q: &JointsRad) -> Isometry3<f64> {
        to_isometry(&self.chain(q))
    }

    /// TCP pose in the base frame (the flange if no tool is set), mm.
    pub fn fk(&self, q: &JointsRad) -> Isometry3<f64> {
        self.base_from_flange(q) * self.flange_from_tcp
    }

    /// TCP position in the base frame, mm.
    pub fn tcp_point(&self, q: &JointsRad) -> Point3<f64> {
        self.fk(q) * Point3::origin()
    }

    /// All inverse solutions (up to 8) of a TCP pose in the base frame, unfiltered by
    /// singularity margins; joints wrapped into (−π, π]. Allocation-free unless it fails.
    pub fn ik_all(&self, base_from_tcp: &Isometry3<f64>) -> Result<IkSolutions, IkError> {
        let m = base_from_tcp.to_homogeneous();
        if m.iter().any(|v| !v.is_finite()) {
            return Err(IkError::NonFinite);
        }
        let t06 = (base_from_tcp * self.flange_from_tcp.inverse()).to_homogeneous();
        let Dh { d_mm: d, a_mm: a, alpha_rad: al } = self.dh;
        let (d1, d4, d6) = (d[0], d[3], d[5]);
        let (a2, a3) = (a[1], a[2]);
        let z6 = Vector3::new(t06[(0, 2)], t06[(1, 2)], t06[(2, 2)]);
        let x6 = Vector3::new(t06[(0, 0)], t06[(1, 0)], t06[(2, 0)]);
        let y6 = Vector3::new(t06[(0, 1)], t06[(1, 1)], t06[(2, 1)]);
        let p06 = Vector3::new(t06[(0, 3)], t06[(1, 3)], t06[(2, 3)]);
        let p05 = p06 - d6 * z6;
        let r = p05.x.hypot(p05.y);
        if r < d4.abs() {
            return Err(IkError::Unreachable(format!(
                "wrist centre {:.1} mm from the base axis, less than the shoulder offset {:.1} mm",
                r,
                d4.abs()
            )));
        }
        let shoulder_mm = (r * r - d4 * d4).max(0.0).sqrt();
        let phi = p05.y.atan2(p05.x);
        let beta = (d4 / r).clamp(-1.0, 1.0).asin();
        let empty = IkSolution { joints: [0.0; 6], shoulder_mm, elbow_sin: 0.0, wrist_sin: 0.0 };
        let mut out = IkSolutions { sols: [empty; 8], len: 0 };
        // The wrist-to-shoulder distance of the last branch out of reach (mm), for the message.
        let mut out_of_reach_mm: Option<f64> = None;
        for th1 in [phi + beta, phi + PI - beta] {
            let (s1, c1) = th1.sin_cos();
            // z1 in base: (sin θ1, −cos θ1, 0); z6·z1 = cos θ5.
            let c5 = (z6.x * s1 - z6.y * c1).clamp(-1.0, 1.0);
            let a5 = c5.acos();
            for th5 in [a5, -a5] {
                let s5 = th5.sin();
                let th6 = if s5.abs() < 1e-12 {
                    0.0 // wrist singular: θ6 free; pick 0 (flagged by the margin)
                } else {
                    let xz = x6.x * s1 - x6.y * c1;
                    let yz = y6.x * s1 - y6.y * c1;
                    (-yz / s5).atan2(xz / s5)
                };
                let a1 = dh_matrix(th1, d1, a[0], al[0]);
                let a5m = dh_matrix(th5, d[4], a[4], al[4]);
                let a6m = dh_matrix(th6, d[5], a[5], al[5]);
                let t14 = inverse_rigid(&a1) * t06 * inverse_rigid(&a6m) * inverse_rigid(&a5m);
                let th234 = t14[(1, 0)].atan2(t14[(0, 0)]);
                // Frame-4 origin = frame-3 origin + d4·z1; its x, y in frame 1 are the planar arm's.
                let (px, py) = (t14[(0, 3)], t14[(1, 3)]);
                let c3 = (px * px + py * py - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
                if c3.abs() > 1.0 + 1e-9 {
                    out_of_reach_mm = Some(px.hypot(py));
                    continue;
                }
                let a3a = c3.clamp(-1.0, 1.0).acos();
                for th3 in [a3a, -a3a] {
                    let (s3, c3v) = th3.sin_cos();
                    let th2 = py.atan2(px) - (a3 * s3).atan2(a2 + a3 * c3v);
                    let th4 = th234 - th2 - th3;
                    let dh_theta = [th1, th2, th3, th4, th5, th6];
                    let mut q = [0.0; 6];
                    for i in 0..6 {
                        q[i] = wrap_pi(dh_theta[i] - self.theta_offset_rad[i]);
                    }
                    out.push(IkSolution { joints: q, shoulder_mm, elbow_sin: s3.abs(), wrist_sin: s5.abs() });
                }
            }
        }
        if out.is_empty() {
            return Err(IkError::Unreachable(match out_of_reach_mm {
                Some(r_mm) => format!(
                    "wrist {:.1} mm from the shoulder, the arm reaches {:.1}..{:.1} mm",
                    r_mm,
                    (a2.abs() - a3.abs()).abs(),
                    a2.abs() + a3.abs()
                ),
                None => "no branch solves the pose".into(),
            }));
        }
        Ok(out)
    }

    /// The inverse solution nearest to `near` (each joint moved by whole turns to the angle
    /// closest to `near`), or why there is none. Near-singular solutions are rejected.
    pub fn ik(&self, base_from_tcp: &Isometry3<f64>, near: &JointsRad) -> Result<JointsRad, IkError> {
        if near.iter().any(|v| !v.is_finite()) {
            return Err(IkError::NonFinite);
        }
        let sols = self.ik_all(base_from_tcp)?;
        let mut best: Option<(f64, JointsRad, IkSolution)> = None;
        for &s in &sols {
            let mut q = s.joints;
            for i in 0..6 {
                q[i] = near[i] + wrap_pi(q[i] - near[i]);
            }
            let dist: f64 = q.iter().zip(near.iter()).map(|(a, b)| (a - b).powi(2)).sum();
            if best.as_ref().is_none_or(|(bd, _, _)| dist < *bd) {
                best = Some((dist, q, s));
            }
        }
        let Some((_, q, s)) = best else {
            return Err(IkError::Unreachable("no solution".into()));
        };
        let m = &self.margins;
        if s.shoulder_mm < m.shoulder_mm {
            return Err(IkError::Singular {
                kind: Singularity::Shoulder,
                margin: s.shoulder_mm,
                min: m.shoulder_mm,
            });
        }
        if s.elbow_sin < m.elbow_sin {
            return Err(IkError::Singular {
                kind: Singularity::Elbow,
                margin: s.elbow_sin,
                min: m.elbow_sin,
            });
        }
        if s.wrist_sin < m.wrist_sin {
            return Err(IkError::Singular {
                kind: Singularity::Wrist,
                margin: s.wrist_sin,
                min: m.wrist_sin,
            });
        }
        Ok(q)
    }
}

/// An Elite pose `[x, y, z, rx, ry, rz]` (mm, rad; R = Rz(rz)·Ry(ry)·Rx(rx)) as an isometry.
pub fn pose_to_isometry(p: &[f64; 6]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_euler_angles(p[3], p[4], p[5]),
    )
}

/// An isometry as an Elite pose `[x, y, z, rx, ry, rz]` (mm, rad).
pub fn isometry_to_pose(m: &Isometry3<f64>) -> [f64; 6] {
    let (r, p, y) = m.rotation.euler_angles();
    let t = m.translation.vector;
    [t.x, t.y, t.z, r, p, y]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn kin(model: RobotModel) -> Kinematics {
        Kinematics::new(Dh::elite(model)).unwrap()
    }

    fn pose_err(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
        ((a.translation.vector - b.translation.vector).norm(), a.rotation.angle_to(&b.rotation))
    }

    #[test]
    fn zero_pose_matches_urdf_geometry() {
        // EC66, values from the URDF chain evaluated by hand: at q = 0 the arm is stretched
        // along +x; at (0, -90°, 0, -90°, 90°, 0) it stands upright with the flange at
        // z = d1 + a2 + a3 + d5 = 1010 mm.
        let k = kin(RobotModel::Ec66);
        let p = k.base_from_flange(&[0.0; 6]).translation.vector;
        assert!((p - Vector3::new(816.0, 33.0, -2.0)).norm() < 1e-9, "{p}");
        let up = [0.0, -90.0, 0.0, -90.0, 90.0, 0.0].map(f64::to_radians);
        let p = k.base_from_flange(&up).translation.vector;
        assert!((p - Vector3::new(89.0, 122.0, 1010.0)).norm() < 1e-9, "{p}");
    }

    #[test]
    fn fk_ik_round_trip_all_models_all_branches() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        for model in [RobotModel::Ec63, RobotModel::Ec66, RobotModel::Ec612] {
            let k = kin(model).with_tool([0.0, 0.0, 150.0]);
            let mut tested = 0;
            let mut branches_seen = 0;
            for _ in 0..500 {
                let q: JointsRad = std::array::from_fn(|_| rng.gen_range(-PI..PI));
                let target = k.fk(&q);
                let Ok(all) = k.ik_all(&target) else { continue };
                // Every branch reaches the pose.
                for s in &all {
                    let (dp, dr) = pose_err(&k.fk(&s.joints), &target);
                    assert!(dp < 1e-6 && dr < 1e-9, "{model:?} branch off by {dp} mm {dr} rad");
                }
                branches_seen = branches_seen.max(all.len());
                // The nearest branch from q itself is q (when not singular).
                match k.ik(&target, &q) {
                    Ok(sol) => {
                        for i in 0..6 {
                            assert!((sol[i] - q[i]).abs() < 1e-6, "{model:?} joint {i}: {sol:?} vs {q:?}");
                        }
                        tested += 1;
                    }
                    Err(IkError::Singular { .. }) => {}
                    Err(e) => panic!("{model:?}: {e}"),
                }
            }
            assert!(tested > 400, "{model:?}: only {tested} poses tested");
            assert_eq!(branches_seen, 8);
        }
    }

    #[test]
    fn picks_branch_near_reference_with_turns() {
        let k = kin(RobotModel::Ec66);
        let q = [0.3, -1.2, 1.4, -1.7, -1.5, 0.2];
        let target = k.fk(&q);
        // A reference one turn away on joint 6 gets the solution one turn away.
        let mut near = q;
        near[5] += 2.0 * PI;
        let sol = k.ik(&target, &near).unwrap();
        assert!((sol[5] - near[5]).abs() < 1e-6);
        // Flipping the elbow reference picks the other elbow branch.
        let all = k.ik_all(&target).unwrap();
        for s in &all {
            let sol = k.ik(&target, &s.joints);
            if let Ok(sol) = sol {
                for i in 0..6 {
                    assert!((wrap_pi(sol[i] - s.joints[i])).abs() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn unreachable_rejected() {
        let k = kin(RobotModel::Ec66);
        let far = Isometry3::translation(2000.0, 0.0, 300.0);
        assert!(matches!(k.ik(&far, &[0.0; 6]), Err(IkError::Unreachable(_))));
        // Wrist centre inside the shoulder-offset cylinder.
        let inside =
            Isometry3::from_parts(Translation3::new(10.0, 0.0, 500.0 + 89.0), UnitQuaternion::identity());
        assert!(matches!(k.ik(&inside, &[0.0; 6]), Err(IkError::Unreachable(_))));
        let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
        assert!(matches!(k.ik(&nan, &[0.0; 6]), Err(IkError::NonFinite)));
    }

    #[test]
    fn singular_rejected() {
        let k = kin(RobotModel::Ec66);
        // Wrist: joint 5 at 180° in DH terms, i.e. q5 = 0 (offset π).
        let q = [0.2, -1.0, 1.2, -1.5, 0.0, 0.3];
        let e = k.ik(&k.fk(&q), &q).unwrap_err();
        assert!(matches!(e, IkError::Singular { kind: Singularity::Wrist, .. }), "{e}");
        // Elbow: stretched arm.
        let q = [0.2, -1.0, 0.0, -1.5, -1.4, 0.3];
        let e = k.ik(&k.fk(&q), &q).unwrap_err();
        assert!(matches!(e, IkError::Singular { kind: Singularity::Elbow, .. }), "{e}");
    }

    #[test]
    fn rejects_non_ur_dh() {
        let mut dh = Dh::elite(RobotModel::Ec66);
        dh.alpha_rad[4] = 0.0;
        assert!(Kinematics::new(dh).is_err());
        let mut dh = Dh::elite(RobotModel::Ec66);
        dh.a_mm[0] = 5.0;
        assert!(Kinematics::new(dh).is_err());
    }

    #[test]
    fn pose_conversion_round_trip() {
        let p = [-116.4, -445.8, 330.0, -2.5287, -0.2333, 2.9722];
        let back = isometry_to_pose(&pose_to_isometry(&p));
        let (dp, dr) = pose_err(&pose_to_isometry(&back), &pose_to_isometry(&p));
        assert!(dp < 1e-9 && dr < 1e-9);
    }
}
