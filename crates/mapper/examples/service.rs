//! A controller-side service maps the embedded mission with the library alone: map, encode,
//! verify, write. The plan is byte-identical to `raffaello-map map`'s.
//!
//! Run: `cargo run --release -p raffaello-mapper --example service -- OUT.mcap`

use std::process::ExitCode;

use raffaello_mapper::facility::Facility;
use raffaello_mapper::mission::itokawa;
use raffaello_mapper::run::{self, MapSettings};
use raffaello_mapper::{plan, verify};

fn main() -> ExitCode {
    let Some(out) = std::env::args_os().nth(1) else {
        eprintln!("usage: service OUT.mcap");
        return ExitCode::from(2);
    };
    match map_to(out.as_ref()) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// Maps, verifies at 250 Hz and writes the plan; `Ok(false)` when a hostable piece was left
/// out (pieces no placement hosts are counted, not a failure).
fn map_to(out: &std::path::Path) -> Result<bool, Box<dyn std::error::Error>> {
    let facility = Facility::raffaello();
    let settings = MapSettings::for_facility(&facility);
    let mut run = run::map(itokawa::mission(), &facility, &settings, None)?;
    run.plan.record.inputs.push(run::embedded_input());
    let (bytes, _) = plan::encode(&run.plan)?;
    let report = verify::verify_plan(&plan::read(&bytes)?, &run.facility, 250.0)?;
    if !report.violations.is_empty() {
        return Err(format!("{} violations: plan not written", report.violations.len()).into());
    }
    std::fs::write(out, &bytes)?;
    let c = run.coverage();
    println!(
        "{} legs, {} of {} mission samples, {} states verified: {}",
        run.plan.legs.len(),
        c.mapped,
        c.mission_samples,
        report.states,
        out.display()
    );
    let not_hostable = run.left_out().filter(|p| p.not_hostable()).count();
    if not_hostable > 0 {
        println!(
            "left out as not hostable: {not_hostable} pieces ({} mission samples hostable)",
            c.hostable
        );
    }
    let mut complete = true;
    for p in run.left_out().filter(|p| !p.not_hostable()) {
        println!(
            "left out: piece {} ({})",
            p.outcome.label,
            p.left_out.as_deref().unwrap_or("")
        );
        complete = false;
    }
    Ok(complete)
}
