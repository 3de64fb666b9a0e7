//! Criterion benchmarks of gp12-kin, with rs-opw-kinematics 3 for the same GP12 as baseline.
//!
//! Every benchmark cycles through the same fixed set of 1,000 joint vectors / poses drawn
//! from a seeded ChaCha8 RNG within the datasheet limits, one call per iteration, so the
//! reported time is per call. Run with
//! `cargo bench -p gp12-kin --bench kin -- --warm-up-time 1 --measurement-time 3`.
//!
//! Two groups run the same benchmarks: `gp12` measures wall-clock time (criterion's
//! default), `gp12_cpu` the calling thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`), which is
//! what to read on a shared, oversubscribed machine: it excludes the time the thread waits
//! for a core.

use std::f64::consts::{FRAC_PI_2, PI};
use std::hint::black_box;

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gp12_kin::nalgebra::{Isometry3, Vector3, Vector6};
use gp12_kin::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_opw_kinematics::glam::{DQuat, DVec3};
use rs_opw_kinematics::kinematic_traits::{Kinematics, Pose};
use rs_opw_kinematics::kinematics_impl::OPWKinematics;
use rs_opw_kinematics::parameters::opw_kinematics::Parameters;

const N: usize = 1_000;

struct Fixture {
    robot: Gp12,
    qs: Vec<Joints>,
    poses: Vec<Isometry3<f64>>,
    twists: Vec<Vector6<f64>>,
    jacobians: Vec<gp12_kin::nalgebra::Matrix6<f64>>,
    opw: OPWKinematics,
    opw_poses: Vec<Pose>,
}

/// The GP12 in OPW parameters (mapping derived in tests/opw_cross_check.rs).
fn gp12_opw() -> OPWKinematics {
    OPWKinematics::new(Parameters {
        a1: 0.155,
        a2: -0.200,
        b: 0.0,
        c1: 0.450,
        c2: 0.614,
        c3: 0.640,
        c4: 0.100,
        offsets: [0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0],
        sign_corrections: [1, 1, -1, -1, -1, -1],
        dof: 6,
    })
}

fn fixture() -> Fixture {
    let robot = Gp12::datasheet();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let qs: Vec<Joints> = (0..N)
        .map(|_| {
            core::array::from_fn(|i| rng.gen_range(robot.limits.lower[i]..=robot.limits.upper[i]))
        })
        .collect();
    let poses: Vec<_> = qs.iter().map(|q| fk(&robot, q).unwrap().t_g_ee).collect();
    let twists = (0..N)
        .map(|_| Vector6::from_fn(|_, _| rng.gen_range(-1.0..1.0)))
        .collect();
    let jacobians = qs.iter().map(|q| jacobian(&robot, q).unwrap()).collect();
    let opw_poses = poses
        .iter()
        .map(|t| {
            let t = t * Isometry3::rotation(Vector3::z() * PI);
            let (p, q) = (t.translation.vector, t.rotation.coords);
            Pose::from_parts(
                DVec3::new(p.x, p.y, p.z),
                DQuat::from_xyzw(q.x, q.y, q.z, q.w),
            )
        })
        .collect();
    Fixture {
        robot,
        qs,
        poses,
        twists,
        jacobians,
        opw: gp12_opw(),
        opw_poses,
    }
}

/// Thread CPU time in nanoseconds.
struct ThreadCpu;

fn thread_cpu_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, _typical: f64, _values: &mut [f64]) -> &'static str {
        "ns (cpu)"
    }
    fn scale_throughputs(
        &self,
        _typical: f64,
        _t: &Throughput,
        _values: &mut [f64],
    ) -> &'static str {
        "ns (cpu)"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for ThreadCpu {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

fn wall(c: &mut Criterion) {
    run(c, "gp12");
}

fn cpu(c: &mut Criterion<ThreadCpu>) {
    run(c, "gp12_cpu");
}

fn run<M: Measurement>(c: &mut Criterion<M>, group: &str) {
    let f = fixture();
    let r = &f.robot;
    let mut g = c.benchmark_group(group);
    macro_rules! cycle {
        ($name:expr, |$i:ident| $body:expr) => {{
            let mut $i = 0usize;
            g.bench_function($name, |b| {
                b.iter(|| {
                    $i += 1;
                    if $i == N {
                        $i = 0;
                    }
                    // std's black_box, returning (): criterion 0.5's own `black_box` on
                    // the returned value is a byte-wise volatile read (240 loads for `Fk`).
                    let _ = black_box($body);
                })
            });
        }};
    }
    cycle!("fk", |i| fk(r, black_box(&f.qs[i])));
    cycle!("ik_continuous_no_previous", |i| ik(
        r,
        black_box(&f.poses[i]),
        &IkRequest::Continuous {
            branch: Branch::BPlusTMinus,
            previous: None
        }
    ));
    cycle!("ik_continuous_previous", |i| ik(
        r,
        black_box(&f.poses[i]),
        &IkRequest::Continuous {
            branch: Branch::BPlusTMinus,
            previous: Some(f.qs[i])
        }
    ));
    cycle!("ik_nearest", |i| ik(
        r,
        black_box(&f.poses[i]),
        &IkRequest::Nearest { previous: f.qs[i] }
    ));
    cycle!("ik_all", |i| ik_all(r, black_box(&f.poses[i])));
    cycle!("jacobian", |i| jacobian(r, black_box(&f.qs[i])));
    cycle!("ivk", |i| ivk(
        r,
        black_box(&f.qs[i]),
        black_box(&f.twists[i])
    ));
    cycle!("manipulability", |i| manipulability(black_box(
        &f.jacobians[i]
    )));
    cycle!("opw_forward", |i| f.opw.forward(black_box(&f.qs[i])));
    cycle!("opw_inverse", |i| f.opw.inverse(black_box(&f.opw_poses[i])));
    g.finish();
}

criterion_group!(kin_wall, wall);
criterion_group! {
    name = kin_cpu;
    config = Criterion::default().with_measurement(ThreadCpu);
    targets = cpu
}
criterion_main!(kin_wall, kin_cpu);
