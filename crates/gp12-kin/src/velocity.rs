//! Inverse velocity kinematics (eq. 2.10) and manipulability indices (eq. 2.14).

use nalgebra::{Matrix3, Matrix6, Vector6};

use crate::chain::joints_finite;
use crate::{Gp12, Ivk, Joints, KinError, Manipulability};

/// Smallest singular value ε of `J` below which [`ivk`](crate::ivk) switches to damped least
/// squares.
///
/// `J` mixes units (ω rows are rad/s per rad/s, v rows m/s per rad/s), so this is a plain
/// number. On the GP12, σ_min ≈ 0.43·|θ5| near the wrist singularity and ≈ 0.25·|Δθ3| near the
/// stretched elbow, so ε = 5e-3 is reached within about 0.7° of θ5 = 0 and about 1.1° of the
/// stretched elbow; the median σ_min over random in-limit configurations is about 0.14.
pub const IVK_SIGMA_THRESHOLD: f64 = 5e-3;

/// Maximum damping factor λ_max of the damped least-squares fallback.
///
/// The damping grows smoothly from 0 as the smallest singular value σ_min drops below
/// [`IVK_SIGMA_THRESHOLD`] ε: `λ² = λ_max² (1 − (σ_min/ε)²)`, and
/// `θ̇ = Σᵢ σᵢ / (σᵢ² + λ²) vᵢ uᵢᵀ ν` (variable-damping DLS, Nakamura–Hanafusa). At the
/// singularity itself the gain along the lost direction is at most `1/(2λ_max)` = 50.
pub const IVK_DAMPING_MAX: f64 = 1e-2;

pub(crate) fn ivk(robot: &Gp12, q: &Joints, twist: &Vector6<f64>) -> Result<Ivk, KinError> {
    if !twist.iter().all(|x| x.is_finite()) || !joints_finite(q) {
        return Err(KinError::NonFiniteInput);
    }
    let j = crate::chain::jacobian(robot, q)?;
    let svd = j.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(KinError::Overflow);
    };
    let s = svd.singular_values;
    let s_min = s.min();
    let damped = s_min < IVK_SIGMA_THRESHOLD;
    let lambda2 = if damped {
        let r = s_min / IVK_SIGMA_THRESHOLD;
        IVK_DAMPING_MAX * IVK_DAMPING_MAX * (1.0 - r * r)
    } else {
        0.0
    };
    let ut_nu = u.transpose() * twist;
    let mut y = Vector6::zeros();
    for i in 0..6 {
        let den = s[i] * s[i] + lambda2;
        y[i] = if den > 0.0 {
            s[i] / den * ut_nu[i]
        } else {
            0.0
        };
    }
    let x = v_t.transpose() * y;
    let mut qdot = [0.0; 6];
    for (d, v) in qdot.iter_mut().zip(x.iter()) {
        *d = *v;
    }
    if !joints_finite(&qdot) {
        return Err(KinError::Overflow);
    }
    Ok(Ivk { qdot, damped })
}

/// Eigenvalues of a symmetric 3×3 matrix by cyclic Jacobi rotations, unsorted.
pub(crate) fn sym_eigenvalues3(a: &Matrix3<f64>) -> [f64; 3] {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            // Symmetrise: use the mean of the two triangles.
            *v = 0.5 * (a[(i, j)] + a[(j, i)]);
        }
    }
    for _sweep in 0..16 {
        let off = m[0][1] * m[0][1] + m[0][2] * m[0][2] + m[1][2] * m[1][2];
        let diag = m[0][0] * m[0][0] + m[1][1] * m[1][1] + m[2][2] * m[2][2];
        if off <= 1e-36 * diag || off == 0.0 {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            let apq = m[p][q];
            if apq == 0.0 {
                continue;
            }
            let theta = (m[q][q] - m[p][p]) / (2.0 * apq);
            let t = if theta.abs() > 1e150 {
                0.5 / theta
            } else {
                theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
            };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            m[p][p] -= t * apq;
            m[q][q] += t * apq;
            m[p][q] = 0.0;
            m[q][p] = 0.0;
            let r = 3 - p - q;
            let (arp, arq) = (m[r][p], m[r][q]);
            m[r][p] = c * arp - s * arq;
            m[p][r] = m[r][p];
            m[r][q] = s * arp + c * arq;
            m[q][r] = m[r][q];
        }
    }
    [m[0][0], m[1][1], m[2][2]]
}

/// `[μ1, μ2, μ3]` of `A = B Bᵀ` for a 3×6 block `B`.
fn indices(a: &Matrix3<f64>) -> [f64; 3] {
    if !a.iter().all(|x| x.is_finite()) {
        return [f64::INFINITY, f64::INFINITY, 0.0];
    }
    let l = sym_eigenvalues3(a).map(|x| x.max(0.0));
    let lmax = l[0].max(l[1]).max(l[2]);
    let lmin = l[0].min(l[1]).min(l[2]);
    let mu3 = (l[0] * l[1] * l[2]).sqrt();
    if lmin > 0.0 {
        let ratio = lmax / lmin;
        [ratio.sqrt(), ratio, mu3]
    } else {
        [f64::INFINITY, f64::INFINITY, mu3]
    }
}

pub(crate) fn manipulability(j: &Matrix6<f64>) -> Manipulability {
    let jw = j.fixed_view::<3, 6>(0, 0);
    let jv = j.fixed_view::<3, 6>(3, 0);
    let a_w: Matrix3<f64> = jw * jw.transpose();
    let a_v: Matrix3<f64> = jv * jv.transpose();
    Manipulability {
        angular: indices(&a_w),
        linear: indices(&a_v),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_matches_known_spectrum() {
        // Q diag(3, 1, 1e-9) Qᵀ with a generic rotation Q.
        let q = nalgebra::Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner();
        let d = Matrix3::from_diagonal(&nalgebra::Vector3::new(3.0, 1.0, 1e-9));
        let a = q * d * q.transpose();
        let mut l = sym_eigenvalues3(&a);
        l.sort_by(|x, y| x.total_cmp(y));
        assert!((l[0] - 1e-9).abs() < 1e-15, "{l:?}");
        assert!((l[1] - 1.0).abs() < 1e-14);
        assert!((l[2] - 3.0).abs() < 1e-14);
    }

    #[test]
    fn zero_and_nonfinite_are_degenerate_not_nan() {
        let m = manipulability(&Matrix6::zeros());
        assert_eq!(m.angular, [f64::INFINITY, f64::INFINITY, 0.0]);
        let mut j = Matrix6::identity();
        j[(0, 0)] = f64::NAN;
        let m = manipulability(&j);
        assert_eq!(m.angular, [f64::INFINITY, f64::INFINITY, 0.0]);
        assert_eq!(m.linear, [1.0, 1.0, 1.0]);
    }
}
