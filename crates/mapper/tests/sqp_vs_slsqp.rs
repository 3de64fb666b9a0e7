//! Our SQP against a peer: NLopt's SLSQP on the same problem (every downsampled leg of the
//! fixture mission the facility reaches whole, `fixtures.rs`; the same rows, gradients,
//! backoff and initial guess). Wherever SLSQP
//! ends feasible, ours must end feasible too and never at a worse cost (beyond 1e-6, the
//! accuracy both stop at); both judged on every sample of the leg, not on the downsampled
//! rows the solvers saw.

#[path = "support/slsqp.rs"]
mod slsqp;

// The fixture is shared with the mapper binary, which uses all of it.
#[allow(dead_code)]
mod fixtures;

use raffaello_mapper::constraints::Constraints;
use raffaello_mapper::mapping::MapperCore;
use raffaello_mapper::optimise::legs::{
    downsample_indices, initial_guess, LegProblem, SolveSettings,
};
use raffaello_mapper::optimise::sqp;

#[test]
fn never_worse_than_slsqp_where_slsqp_is_feasible() {
    let (f, legs) = fixtures::setup();
    let s = SolveSettings::default();
    let (mut compared, mut ours_feasible) = (0, 0);
    for leg in &legs {
        let core = MapperCore::new(&f, leg).unwrap();
        let cons = Constraints::new(&f, core.leg().hemisphere, s.collision).unwrap();
        let idx = s
            .downsample
            .and_then(|m| downsample_indices(leg.samples.len(), m));
        let x0 = initial_guess(&core, 0.5);
        let mut p = LegProblem::new(&core, &cons, idx.as_deref(), s.cost)
            .with_backoff(s.sqp.feasibility_tolerance);
        let ours = sqp::solve(&mut p, &x0, &s.sqp).unwrap();
        let theirs = slsqp::slsqp(&f, leg, &s, x0);
        let (our_cost, our_c) = slsqp::full_leg(&f, leg, &s, &ours.x);
        let (their_cost, their_c) = slsqp::full_leg(&f, leg, &s, &theirs.x);
        eprintln!(
            "leg {:2}: ours {:?} cost {our_cost:.9} max c {our_c:.2e} ev {} | SLSQP {} cost \
             {their_cost:.9} max c {their_c:.2e} ev {}",
            leg.id, ours.status, ours.evaluations, theirs.status, theirs.evals
        );
        if our_c <= 0.0 {
            ours_feasible += 1;
        }
        if their_c <= 0.0 {
            compared += 1;
            assert!(our_c <= 0.0, "leg {}: SLSQP feasible, ours not", leg.id);
            assert!(
                our_cost <= their_cost + 1e-6,
                "leg {}: ours {our_cost} vs SLSQP {their_cost}",
                leg.id
            );
        }
    }
    // The comparison must not be vacuous (SLSQP ends feasible on legs 0, 1, 2, 4 and 7 of
    // the 12; ours on 8: every leg but the three that need the rescue starts and leg 3, which
    // both solvers end 2.6-2.8e-5 over between the downsampled rows they saw).
    assert!(compared >= 5, "SLSQP feasible on only {compared} legs");
    assert!(
        ours_feasible >= 8,
        "ours feasible on only {ours_feasible} legs"
    );
}
