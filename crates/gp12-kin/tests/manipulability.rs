//! Manipulability indices (eq. 2.14) against the singular values of the Jacobian blocks.
//!
//! The eigenvalues of `A = B Bᵀ` are the squared singular values of `B` (B = `J_ω` or `J_v`),
//! which nalgebra's SVD computes independently of the crate's Jacobi eigen-solver.

mod common;

use common::*;
use gp12_kin::nalgebra::{Matrix3x6, Matrix6};
use gp12_kin::*;

fn reference(b: &Matrix3x6<f64>) -> [f64; 3] {
    let s = b.singular_values();
    let l = s.map(|x| x * x);
    let (lmax, lmin) = (l.max(), l.min());
    [
        (lmax / lmin).sqrt(),
        lmax / lmin,
        (l[0] * l[1] * l[2]).sqrt(),
    ]
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

#[test]
fn indices_match_svd_reference() {
    let robot = Gp12::datasheet();
    let mut rng = rng(51);
    for _ in 0..5_000 {
        let q = random_joints(&robot, &mut rng);
        if q[4].sin().abs() < 0.05 {
            continue; // conditioning of μ1, μ2 explodes there; covered below
        }
        let j = jacobian(&robot, &q).unwrap();
        let m = manipulability(&j);
        let rw = reference(&j.fixed_view::<3, 6>(0, 0).into_owned());
        let rv = reference(&j.fixed_view::<3, 6>(3, 0).into_owned());
        for k in 0..3 {
            assert!(
                close(m.angular[k], rw[k], 1e-9),
                "{q:?} ω {k}: {} vs {}",
                m.angular[k],
                rw[k]
            );
            assert!(
                close(m.linear[k], rv[k], 1e-9),
                "{q:?} v {k}: {} vs {}",
                m.linear[k],
                rv[k]
            );
        }
        assert!(m.angular[0] >= 1.0 && m.linear[0] >= 1.0);
        assert!(close(m.angular[1], m.angular[0] * m.angular[0], 1e-12));
    }
}

#[test]
fn degenerate_blocks_are_infinite_not_nan() {
    // θ5 = 0: the ω axes z, y, −y, −x, −y, −x (turned by S, L, U) still span 3-D, so both
    // blocks stay finite; the singular direction of J mixes ω and v.
    let robot = Gp12::datasheet();
    let m = manipulability(&jacobian(&robot, &[0.3, 0.2, 0.1, 0.5, 0.0, -0.4]).unwrap());
    assert!(m.angular.iter().chain(&m.linear).all(|x| !x.is_nan()));
    // A rank-deficient block: λmin = 0 → μ1 = μ2 = +∞, μ3 = 0.
    let mut j = Matrix6::identity();
    j[(2, 2)] = 0.0;
    let m = manipulability(&j);
    assert_eq!(m.angular, [f64::INFINITY, f64::INFINITY, 0.0]);
    assert_eq!(m.linear, [1.0, 1.0, 1.0]);
}

#[test]
fn scaling_laws() {
    // μ1, μ2 are scale-invariant; μ3 scales with the cube of a uniform scale of the block.
    let j = jacobian(&Gp12::datasheet(), &[0.1, 0.4, -0.2, 0.9, 0.7, 0.3]).unwrap();
    let m1 = manipulability(&j);
    let m2 = manipulability(&(j * 2.0));
    for k in 0..2 {
        assert!(close(m1.linear[k], m2.linear[k], 1e-12));
    }
    assert!(close(m2.linear[2], 8.0 * m1.linear[2], 1e-12));
}
