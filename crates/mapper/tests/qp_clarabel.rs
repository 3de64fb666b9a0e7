//! The QP layer over Clarabel: known solutions, multipliers, and every non-solved status
//! reaching the caller explicitly.

use mapper::qp::{DenseQp, ElasticQp, QpFailure, QpOutcome};

fn eye() -> [[f64; 3]; 3] {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

#[test]
fn dense_qp_known_solution_and_multiplier() {
    // min ½(x² + y²) − x − y  s.t. x + y ≤ 1  →  x = y = ½, λ = ½.
    let qp = DenseQp {
        n: 2,
        p: vec![1.0, 0.0, 0.0, 1.0],
        q: vec![-1.0, -1.0],
        a: vec![1.0, 1.0],
        b: vec![1.0],
    };
    let out = qp.solve();
    let QpOutcome::Solved(s) = out else {
        panic!("{out:?}")
    };
    assert!(
        (s.z[0] - 0.5).abs() < 1e-7 && (s.z[1] - 0.5).abs() < 1e-7,
        "{:?}",
        s.z
    );
    assert!((s.multipliers[0] - 0.5).abs() < 1e-6);
    assert!((s.objective - (-0.75)).abs() < 1e-7);
}

#[test]
fn dense_qp_infeasible_is_reported() {
    // x ≤ −1 and −x ≤ −1 (x ≥ 1).
    let qp = DenseQp {
        n: 1,
        p: vec![1.0],
        q: vec![0.0],
        a: vec![1.0, -1.0],
        b: vec![-1.0, -1.0],
    };
    assert_eq!(qp.solve(), QpOutcome::Infeasible);
}

#[test]
fn dense_qp_unbounded_is_reported() {
    // min −x with x free below only... x ≥ 0 only: unbounded above.
    let qp = DenseQp {
        n: 1,
        p: vec![0.0],
        q: vec![-1.0],
        a: vec![-1.0],
        b: vec![0.0],
    };
    assert_eq!(qp.solve(), QpOutcome::Unbounded);
}

#[test]
fn dense_qp_bad_data() {
    let qp = DenseQp {
        n: 2,
        p: vec![1.0],
        q: vec![0.0],
        a: vec![],
        b: vec![],
    };
    assert_eq!(qp.solve(), QpOutcome::Failed(QpFailure::BadData));
    let qp = DenseQp {
        n: 1,
        p: vec![f64::NAN],
        q: vec![0.0],
        a: vec![1.0],
        b: vec![1.0],
    };
    assert_eq!(qp.solve(), QpOutcome::Failed(QpFailure::BadData));
}

#[test]
fn elastic_qp_feasible_linearisation_has_zero_slack() {
    // min ½|d|² − d₀ s.t. 0.2 + d₀ ≤ 0 → d₀ = −0.2, λ = 1.2.
    let h = eye();
    let g = [-1.0, 0.0, 0.0];
    let rows = [[1.0, 0.0, 0.0]];
    let vals = [0.2];
    let qp = ElasticQp {
        hessian: &h,
        gradient: &g,
        rows: &rows,
        values: &vals,
        penalty: 100.0,
        lower: [-1.0; 3],
        upper: [1.0; 3],
    };
    let QpOutcome::Solved(s) = qp.solve() else {
        panic!()
    };
    assert!((s.d[0] + 0.2).abs() < 1e-7, "{:?}", s.d);
    assert!(s.slacks[0] < 1e-7);
    assert!((s.multipliers[0] - 1.2).abs() < 1e-5, "{:?}", s.multipliers);
    // Stationarity B d + g + Σ λ a + μ = 0.
    let r = s.d[0] + g[0] + s.multipliers[0] + s.box_multipliers[0];
    assert!(r.abs() < 1e-6);
}

#[test]
fn elastic_qp_infeasible_linearisation_still_steps() {
    // 2 + d₀ ≤ 0 cannot hold inside |d| ≤ 0.5: the slack takes 1.5, d₀ = −0.5 on the box.
    let h = eye();
    let g = [0.0; 3];
    let rows = [[1.0, 0.0, 0.0]];
    let vals = [2.0];
    let qp = ElasticQp {
        hessian: &h,
        gradient: &g,
        rows: &rows,
        values: &vals,
        penalty: 10.0,
        lower: [-0.5; 3],
        upper: [0.5; 3],
    };
    let QpOutcome::Solved(s) = qp.solve() else {
        panic!()
    };
    assert!((s.d[0] + 0.5).abs() < 1e-6, "{:?}", s.d);
    assert!((s.slacks[0] - 1.5).abs() < 1e-6);
    assert!(
        (s.multipliers[0] - 10.0).abs() < 1e-4,
        "λ = ρ on an elastic row"
    );
    assert!(s.box_multipliers[0] < 0.0, "lower box active");
}

#[test]
fn elastic_qp_rejects_bad_box() {
    let h = eye();
    let qp = ElasticQp {
        hessian: &h,
        gradient: &[0.0; 3],
        rows: &[],
        values: &[],
        penalty: 1.0,
        lower: [1.0, 0.0, 0.0],
        upper: [0.0; 3],
    };
    assert_eq!(qp.solve(), QpOutcome::Failed(QpFailure::BadData));
}
