//! Inverse velocity kinematics (eq. 2.10) against differentiated IK along smooth paths, and
//! the damped least-squares fallback near singularities.

mod common;

use common::*;
use gp12_kin::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use gp12_kin::*;

/// A smooth pose path with an analytic twist: `p(t) = p0 + a(t)`, `R(t) = exp([ω0] t) R0`.
struct Path {
    p0: Vector3<f64>,
    r0: UnitQuaternion<f64>,
    w0: Vector3<f64>,
}

impl Path {
    fn pose(&self, t: f64) -> Isometry3<f64> {
        let a = Vector3::new(
            0.10 * t.sin(),
            0.05 * (2.0 * t).cos() - 0.05,
            0.08 * (1.5 * t).sin(),
        );
        let r = UnitQuaternion::from_scaled_axis(self.w0 * t) * self.r0;
        Isometry3::from_parts(Translation3::from(self.p0 + a), r)
    }
    /// `[ω; v]` in G.
    fn twist(&self, t: f64) -> Vector6<f64> {
        let v = Vector3::new(
            0.10 * t.cos(),
            -0.10 * (2.0 * t).sin(),
            0.12 * (1.5 * t).cos(),
        );
        Vector6::new(self.w0.x, self.w0.y, self.w0.z, v.x, v.y, v.z)
    }
}

#[test]
fn ivk_matches_differentiated_ik() {
    let robot = mounted(Gp12::raffaello_1());
    let mut rng = rng(61);
    let mut paths = 0;
    while paths < 40 {
        let q0 = random_joints(&robot, &mut rng);
        if q0[4].abs() < 0.3 || q0[4] < 0.0 {
            continue; // the B+ branch, well away from the wrist singularity
        }
        let start = fk(&robot, &q0).unwrap().t_g_ee;
        let path = Path {
            p0: start.translation.vector,
            r0: start.rotation,
            w0: Vector3::new(0.2, -0.1, 0.15),
        };
        // Skip paths that leave the workspace or pass near a singularity.
        let ok = (0..=20).all(|k| {
            let t = k as f64 * 0.05;
            let s = ik(&robot, &path.pose(t), &IkRequest::Nearest { previous: q0 }).unwrap();
            let j = jacobian(&robot, &s.q).unwrap();
            s.reach_margin < -0.05 && j.svd(false, false).singular_values.min() > 0.05
        });
        if !ok {
            continue;
        }
        paths += 1;
        let mut prev = ik(
            &robot,
            &path.pose(0.0),
            &IkRequest::Nearest { previous: q0 },
        )
        .unwrap()
        .q;
        let req = |p: Joints| IkRequest::Continuous {
            branch: Branch::BPlusTMinus,
            previous: Some(p),
        };
        let h = 1e-6;
        for k in 0..=20 {
            let t = k as f64 * 0.05;
            let q = ik(&robot, &path.pose(t), &req(prev)).unwrap().q;
            let qp = ik(&robot, &path.pose(t + h), &req(q)).unwrap().q;
            let qm = ik(&robot, &path.pose(t - h), &req(q)).unwrap().q;
            let fd: Vec<f64> = (0..6).map(|i| (qp[i] - qm[i]) / (2.0 * h)).collect();
            let r = ivk(&robot, &q, &path.twist(t)).unwrap();
            assert!(!r.damped);
            let scale = fd.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-3);
            for (i, (a, b)) in r.qdot.iter().zip(&fd).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-6 * scale,
                    "t {t} joint {i}: ivk {a} vs d(ik)/dt {b}"
                );
            }
            prev = q;
        }
    }
}

#[test]
fn ivk_inverts_the_jacobian_exactly_when_regular() {
    let robot = Gp12::datasheet();
    let mut rng = rng(62);
    for _ in 0..5_000 {
        let q = random_joints(&robot, &mut rng);
        let j = jacobian(&robot, &q).unwrap();
        if j.svd(false, false).singular_values.min() < 2.0 * IVK_SIGMA_THRESHOLD {
            continue;
        }
        let qd0 = random_joints(&robot, &mut rng).map(|x| x * 0.3);
        let nu = j * Vector6::from_row_slice(&qd0);
        let r = ivk(&robot, &q, &nu).unwrap();
        assert!(!r.damped);
        assert!(
            joint_dist(&r.qdot, &qd0) < 1e-9 * (1.0 + nu.norm()),
            "{:?} {qd0:?}",
            r.qdot
        );
    }
}

#[test]
fn damped_fallback_at_the_wrist_singularity() {
    let robot = Gp12::datasheet();
    let q = [0.3, 0.2, 0.1, 0.5, 0.0, -0.4];
    let j = jacobian(&robot, &q).unwrap();
    // A twist along the lost direction (the left singular vector of σ_min) cannot be met;
    // the damped answer stays bounded (|θ̇| ≤ |ν| / (2 λ_max)) instead of blowing up.
    let svd = j.svd(true, true);
    let (i_min, _) = svd.singular_values.argmin();
    let u_min = svd.u.unwrap().column(i_min).into_owned();
    let r = ivk(&robot, &q, &u_min).unwrap();
    assert!(r.damped);
    let n = r.qdot.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(
        n.is_finite() && n <= 1.0 / (2.0 * IVK_DAMPING_MAX) + 1e-9,
        "{n}"
    );
    // A feasible twist is still followed closely.
    let qd0 = [0.1, -0.2, 0.05, 0.3, 0.2, -0.1];
    let nu = j * Vector6::from_row_slice(&qd0);
    let r = ivk(&robot, &q, &nu).unwrap();
    assert!(r.damped);
    let qd = Vector6::from_row_slice(&r.qdot);
    assert!(
        (j * qd - nu).norm() < 1e-3 * nu.norm(),
        "{}",
        (j * qd - nu).norm()
    );
    // Just past the threshold the damping is off, and the answer is continuous across it.
    let mut q_reg = q;
    q_reg[4] = 0.2;
    assert!(!ivk(&robot, &q_reg, &nu).unwrap().damped);
}

#[test]
fn ivk_rejects_non_finite() {
    let robot = Gp12::datasheet();
    let mut nu = Vector6::zeros();
    nu[3] = f64::NAN;
    assert_eq!(ivk(&robot, &[0.1; 6], &nu), Err(KinError::NonFiniteInput));
    assert_eq!(
        ivk(&robot, &[f64::NAN; 6], &Vector6::zeros()),
        Err(KinError::NonFiniteInput)
    );
}
