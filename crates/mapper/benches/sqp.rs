//! One leg solve (leg 1 of the embedded mission, 214 samples, like the thesis' 211-sample leg
//! 2,1) by our SQP, downsampled (→ 54 samples) and at full resolution, against NLopt's SLSQP
//! on the same downsampled problem from the same initial guess (same cost and constraint
//! rows, forward-difference gradients with the same steps; SLSQP gets every row, it has no
//! screening). Also one elastic QP with 100 rows (set-up included), by constraint generation
//! and all at once, with rows violated at d = 0 and with every row holding there.
//!
//! Run: `cargo bench -p raffaello-mapper --bench sqp -- --warm-up-time 1 --measurement-time 3`.

use std::cell::RefCell;
use std::hint::black_box;
use std::rc::Rc;

use criterion::{criterion_group, criterion_main, Criterion};
use mapper::constraints::Constraints;
use mapper::core::MapperCore;
use mapper::facility::Facility;
use mapper::leg::Leg;
use mapper::legs::{downsample_indices, initial_guess, solve_one, LegProblem, SolveSettings};
use mapper::qp::ElasticQp;
use mapper::sqp::Problem;

fn leg() -> Leg {
    let legs = mapper::preprocess::legs(
        mapper::itokawa::mission(),
        &mapper::preprocess::Settings::default(),
    )
    .expect("embedded mission");
    legs.into_iter()
        .find(|l| l.samples.len() > 200 && l.samples.len() < 260)
        .expect("a ~200-sample leg")
}

struct Slsqp {
    x: [f64; 3],
    cost: f64,
    max_c: f64,
    evals: usize,
    status: String,
}

/// NLopt SLSQP on the downsampled leg problem (cost and all constraint rows, backoff as ours).
fn slsqp(f: &Facility, leg: &Leg, s: &SolveSettings) -> Slsqp {
    let core = MapperCore::new(f, leg).expect("core");
    let cons = Constraints::new(f, core.robots(), s.collision).expect("constraints");
    let idx = downsample_indices(leg.samples.len(), 50);
    let x0 = initial_guess(&core, 0.5);
    let p0 = LegProblem::new(&core, &cons, idx.as_deref(), s.cost)
        .with_backoff(s.sqp.feasibility_tolerance);
    let m = p0.n_constraints();
    let bounds = p0.bounds();
    // SLSQP calls the objective and the constraints separately; share one evaluation cache
    // with the values and forward-difference gradients at the last x.
    struct Cache<'c, 'a> {
        p: LegProblem<'c, 'a>,
        x: Option<[f64; 3]>,
        f: f64,
        g: [f64; 3],
        c: Vec<f64>,
        jac: Vec<[f64; 3]>,
        evals: usize,
        scratch: Vec<f64>,
    }
    let cache = Rc::new(RefCell::new(Cache {
        p: p0,
        x: None,
        f: 0.0,
        g: [0.0; 3],
        c: vec![0.0; m],
        jac: vec![[0.0; 3]; m],
        evals: 0,
        scratch: vec![0.0; m],
    }));
    let fd = s.sqp.fd_relative_step;
    let refresh = move |k: &mut Cache<'_, '_>, x: &[f64]| {
        let x = [x[0], x[1], x[2]];
        if k.x == Some(x) {
            return;
        }
        let mut c = std::mem::take(&mut k.c);
        k.f = k.p.eval(&x, &mut c).unwrap_or(f64::NAN);
        k.evals += 1;
        let mut sc = std::mem::take(&mut k.scratch);
        for i in 0..3 {
            let h = fd * x[i].abs().max(bounds.scale[i]);
            let mut xh = x;
            let sign = if xh[i] + h <= bounds.upper[i] || bounds.periodic[i] {
                1.0
            } else {
                -1.0
            };
            xh[i] += sign * h;
            let fh = k.p.eval(&xh, &mut sc).unwrap_or(f64::NAN);
            k.evals += 1;
            k.g[i] = sign * (fh - k.f) / h;
            for (row, (a, b)) in k.jac.iter_mut().zip(sc.iter().zip(&c)) {
                row[i] = sign * (a - b) / h;
            }
        }
        k.c = c;
        k.scratch = sc;
        k.x = Some(x);
    };
    let refresh = Rc::new(refresh);
    let (c1, r1) = (cache.clone(), refresh.clone());
    let obj = move |x: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
        let mut k = c1.borrow_mut();
        r1(&mut k, x);
        if let Some(g) = grad {
            g.copy_from_slice(&k.g);
        }
        k.f
    };
    let mut opt = nlopt::Nlopt::new(nlopt::Algorithm::Slsqp, 3, obj, nlopt::Target::Minimize, ());
    let (c2, r2) = (cache.clone(), refresh.clone());
    let con = move |res: &mut [f64], x: &[f64], grad: Option<&mut [f64]>, _: &mut ()| {
        let mut k = c2.borrow_mut();
        r2(&mut k, x);
        res.copy_from_slice(&k.c);
        if let Some(g) = grad {
            for (j, row) in k.jac.iter().enumerate() {
                g[3 * j..3 * j + 3].copy_from_slice(row);
            }
        }
    };
    let tol = vec![0.0; m];
    opt.add_inequality_mconstraint(m, con, (), &tol)
        .expect("mconstraint");
    // SLSQP has no periodic variables: give x₁ a window of ±π around the start.
    let lo = [
        x0[0] - std::f64::consts::PI,
        bounds.lower[1],
        bounds.lower[2],
    ];
    let hi = [
        x0[0] + std::f64::consts::PI,
        bounds.upper[1],
        bounds.upper[2],
    ];
    opt.set_lower_bounds(&lo).expect("lb");
    opt.set_upper_bounds(&hi).expect("ub");
    opt.set_xtol_rel(1e-8).expect("xtol");
    opt.set_ftol_rel(1e-10).expect("ftol");
    opt.set_maxeval(s.sqp.max_evaluations as u32 / 4)
        .expect("maxeval");
    let mut x = x0.to_vec();
    let res = opt.optimize(&mut x);
    let status = match &res {
        Ok((st, _)) => format!("{st:?}"),
        Err((e, _)) => format!("{e:?}"),
    };
    drop(opt);
    let k = cache.borrow();
    // Final values at the returned x, raw (without the backoff), on every sample.
    let mut full = LegProblem::new(&core, &cons, None, s.cost);
    let mut c = vec![0.0; full.n_constraints()];
    let xf = [bounds_wrap(f, x[0]), x[1], x[2]];
    let cost = full.eval(&xf, &mut c).unwrap_or(f64::NAN);
    Slsqp {
        x: xf,
        cost,
        max_c: c.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        evals: k.evals,
        status,
    }
}

fn bounds_wrap(f: &Facility, x1: f64) -> f64 {
    f.bounds.wrap_x1(x1)
}

fn benches(c: &mut Criterion) {
    let f = Facility::raffaello();
    let leg = leg();
    let n = leg.samples.len();
    let down = SolveSettings {
        threads: Some(1),
        ..SolveSettings::default()
    };
    let full = SolveSettings {
        downsample: None,
        ..down.clone()
    };
    // One comparison run outside the timing loop.
    let ours = solve_one(&f, &leg, &down, "b".into(), None, 0);
    let ours_full = solve_one(&f, &leg, &full, "b".into(), None, 0);
    let theirs = slsqp(&f, &leg, &down);
    eprintln!(
        "leg {} ({n} samples): ours (downsampled) {:?} cost {:.6} max c {:.2e} x {:?} it {} ev {} | \
         ours (full) {:?} cost {:.6} max c {:.2e} ev {} | SLSQP {} cost {:.6} max c {:.2e} x {:?} ev {}",
        leg.id,
        ours.status,
        ours.cost,
        ours.max_constraint,
        ours.x,
        ours.iterations,
        ours.evaluations,
        ours_full.status,
        ours_full.cost,
        ours_full.max_constraint,
        ours_full.evaluations,
        theirs.status,
        theirs.cost,
        theirs.max_c,
        theirs.x,
        theirs.evals
    );
    let mut g = c.benchmark_group("sqp");
    g.sample_size(10);
    g.bench_function(format!("leg_{n}_downsampled"), |b| {
        b.iter(|| black_box(solve_one(&f, &leg, &down, "b".into(), None, 0)))
    });
    g.bench_function(format!("leg_{n}_full"), |b| {
        b.iter(|| black_box(solve_one(&f, &leg, &full, "b".into(), None, 0)))
    });
    g.bench_function(format!("slsqp_leg_{n}_downsampled"), |b| {
        b.iter(|| black_box(slsqp(&f, &leg, &down)))
    });
    g.finish();

    // One elastic QP with 100 rows, set-up included.
    let h = [[2.0, 0.1, 0.0], [0.1, 1.0, 0.0], [0.0, 0.0, 3.0]];
    let grad = [1.0, -0.5, 0.2];
    let rows: Vec<[f64; 3]> = (0..100)
        .map(|j| {
            let t = j as f64 * 0.0628;
            [t.cos(), t.sin(), 0.3]
        })
        .collect();
    let vals: Vec<f64> = (0..100).map(|j| -0.1 + 0.002 * j as f64).collect();
    let qp = ElasticQp {
        hessian: &h,
        gradient: &grad,
        rows: &rows,
        values: &vals,
        penalty: 10.0,
        lower: [-0.2; 3],
        upper: [0.2; 3],
    };
    c.bench_function("qp/elastic_100_rows", |b| b.iter(|| black_box(qp.solve())));
    c.bench_function("qp/elastic_100_rows_all_at_once", |b| {
        b.iter(|| black_box(qp.solve_all_rows()))
    });
    // The same rows shifted to hold at d = 0 (a feasible SQP iterate): the slack-free QP.
    let vals_feasible: Vec<f64> = vals.iter().map(|v| v - 0.1).collect();
    let qp_feasible = ElasticQp {
        values: &vals_feasible,
        ..qp
    };
    c.bench_function("qp/elastic_100_rows_feasible", |b| {
        b.iter(|| black_box(qp_feasible.solve()))
    });
    c.bench_function("qp/elastic_100_rows_feasible_all_at_once", |b| {
        b.iter(|| black_box(qp_feasible.solve_all_rows()))
    });
}

criterion_group!(sqp_benches, benches);
criterion_main!(sqp_benches);
