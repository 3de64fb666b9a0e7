//! Fixtures shared by the integration tests (each test binary uses a subset).
#![allow(dead_code, unreachable_pub)]

use gp12_kin::nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use gp12_kin::{Gp12, Joints};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Deterministic RNG for a test, keyed by a per-test seed.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Rotation distance `2·asin(‖Ra − Rb‖_F / (2√2))`, rad (exact to machine precision near 0).
pub fn rot_err(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let f = (a - b).norm();
    2.0 * (f / (2.0 * 2f64.sqrt())).min(1.0).asin()
}

/// Position and rotation error between two poses, (m, rad).
pub fn pose_err(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let ra = a.rotation.to_rotation_matrix().into_inner();
    let rb = b.rotation.to_rotation_matrix().into_inner();
    (dp, rot_err(&ra, &rb))
}

/// Uniform joint vector within the robot's limits.
pub fn random_joints(robot: &Gp12, rng: &mut impl Rng) -> Joints {
    let mut q = [0.0; 6];
    for (i, v) in q.iter_mut().enumerate() {
        *v = rng.gen_range(robot.limits.lower[i]..=robot.limits.upper[i]);
    }
    q
}

/// Uniform random rotation.
pub fn random_rotation(rng: &mut impl Rng) -> UnitQuaternion<f64> {
    loop {
        let v = Vector3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        );
        let w: f64 = rng.gen_range(-1.0..1.0);
        let n2 = v.norm_squared() + w * w;
        if n2 > 1e-6 && n2 <= 1.0 {
            return UnitQuaternion::from_quaternion(gp12_kin::nalgebra::Quaternion::new(
                w, v.x, v.y, v.z,
            ));
        }
    }
}

/// A non-trivial base pose and tool, to exercise `T_G/B` and `T_J6/EE` everywhere.
pub fn mounted(robot: Gp12) -> Gp12 {
    robot
        .with_base(Isometry3::from_parts(
            Translation3::new(2.1118, -0.3, 0.25),
            UnitQuaternion::from_euler_angles(0.02, -0.03, std::f64::consts::PI),
        ))
        .with_tool(Isometry3::from_parts(
            Translation3::new(0.01, -0.02, 0.12),
            UnitQuaternion::from_euler_angles(0.1, 0.2, -0.3),
        ))
}

/// Distance between two joint vectors, max-abs, rad.
pub fn joint_dist(a: &Joints, b: &Joints) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
