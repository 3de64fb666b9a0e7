//! Geometric Jacobian (eq. 2.12–2.13) against central finite differences of FK.
//!
//! Column i of `J` must equal `[ω; v]` of the EE frame in G when θi moves at unit rate: `v`
//! is the rate of the EE point, `ω` the vee of `Ṙ Rᵀ`. With h = 1e-5 the central difference is
//! accurate to O(h²) ≈ 1e-10 plus roundoff ≈ 1e-16/h, so 1e-6 relative is a strict check.

mod common;

use common::*;
use gp12_kin::nalgebra::{Matrix3, Matrix6, Vector3};
use gp12_kin::*;

fn fd_jacobian(robot: &Gp12, q: &Joints, h: f64) -> Matrix6<f64> {
    let mut j = Matrix6::zeros();
    let r0 = fk(robot, q)
        .unwrap()
        .t_g_ee
        .rotation
        .to_rotation_matrix()
        .into_inner();
    for i in 0..6 {
        let (mut qp, mut qm) = (*q, *q);
        qp[i] += h;
        qm[i] -= h;
        let fp = fk(robot, &qp).unwrap().t_g_ee;
        let fm = fk(robot, &qm).unwrap().t_g_ee;
        let v = (fp.translation.vector - fm.translation.vector) / (2.0 * h);
        let rp = fp.rotation.to_rotation_matrix().into_inner();
        let rm = fm.rotation.to_rotation_matrix().into_inner();
        let w: Matrix3<f64> = (rp - rm) / (2.0 * h) * r0.transpose();
        let omega = Vector3::new(
            w[(2, 1)] - w[(1, 2)],
            w[(0, 2)] - w[(2, 0)],
            w[(1, 0)] - w[(0, 1)],
        ) * 0.5;
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&omega);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&v);
    }
    j
}

fn check(robot: &Gp12, seed: u64, n: usize) {
    let mut rng = rng(seed);
    let mut worst = 0.0f64;
    for _ in 0..n {
        let q = random_joints(robot, &mut rng);
        let j = jacobian(robot, &q).unwrap();
        let jf = fd_jacobian(robot, &q, 1e-5);
        let rel = (j - jf).abs().max() / j.abs().max();
        worst = worst.max(rel);
        assert!(rel <= 1e-6, "{q:?}: relative error {rel:e}\n{j}\n{jf}");
    }
    eprintln!("worst relative error {worst:e}");
}

#[test]
fn jacobian_matches_central_differences() {
    check(&Gp12::datasheet(), 41, 5_000);
}

#[test]
fn jacobian_matches_central_differences_with_base_and_tool() {
    check(&mounted(Gp12::raffaello_1()), 42, 5_000);
}

#[test]
fn jacobian_structure_at_home() {
    // At q = 0 (no tool): ω columns are z, y, −y, −x, −y, −x of B, and the EE point lies on
    // the T axis, so column 6 has no linear part; column 1 moves the EE point along +y at
    // 0.895 m/rad.
    let j = jacobian(&Gp12::datasheet(), &[0.0; 6]).unwrap();
    let w = [
        [0., 0., 1.],
        [0., 1., 0.],
        [0., -1., 0.],
        [-1., 0., 0.],
        [0., -1., 0.],
        [-1., 0., 0.],
    ];
    for (i, wi) in w.iter().enumerate() {
        for k in 0..3 {
            assert!((j[(k, i)] - wi[k]).abs() < 1e-15);
        }
    }
    assert!(j.fixed_view::<3, 1>(3, 5).norm() < 1e-15);
    assert!((j[(4, 0)] - 0.895).abs() < 1e-15);
    // The home pose is wrist-singular: columns 4 and 6 are parallel, so J is rank-deficient.
    assert!(j.determinant().abs() < 1e-12);
}

#[test]
fn jacobian_rejects_non_finite() {
    let r = Gp12::datasheet();
    assert_eq!(
        jacobian(&r, &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]),
        Err(KinError::NonFiniteInput)
    );
    assert_eq!(
        jacobian(&r, &[f64::INFINITY; 6]),
        Err(KinError::NonFiniteInput)
    );
}
