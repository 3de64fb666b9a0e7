//! Lamp placement search for a whole mission ([`raffaello_mapper::lamp::search`]): the pose of
//! the embedded facility's `[lamp_region]` that hosts the most of the mission, compared with
//! the facility's own lamp.
//!
//! ```text
//! cargo run --release -p raffaello-mapper --example lamp_search -- [MISSION] [OPTIONS]
//! ```
//! `MISSION` is `embedded` (the Itokawa mission, default) or `seventy-days`
//! ([`raffaello_mapper::mission::generate::seventy_days`], 20,161 samples). Options:
//! `--threads N` (default: all cores), `--length-scale X` (δ_L, default the run's),
//! `--toml` (print the facility file with the chosen lamp).

use std::time::Instant;

use raffaello_mapper::facility::Facility;
use raffaello_mapper::lamp::{self, LampScore, LampSearchSettings};
use raffaello_mapper::mission::{generate, itokawa, Mission};
use raffaello_mapper::run::MapSettings;

/// The command line: mission, threads, length scale, whether to print the TOML.
struct Args {
    mission: String,
    threads: Option<usize>,
    length_scale: Option<f64>,
    toml: bool,
}

fn args() -> Result<Args, String> {
    let mut out = Args {
        mission: "embedded".into(),
        threads: None,
        length_scale: None,
        toml: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match a.as_str() {
            "--threads" => {
                let v = value("--threads")?;
                out.threads = Some(v.parse().map_err(|e| format!("--threads {v}: {e}"))?);
            }
            "--length-scale" => {
                let v = value("--length-scale")?;
                out.length_scale = Some(parse_scale(&v)?);
            }
            "--toml" => out.toml = true,
            m if !m.starts_with('-') => out.mission = m.to_owned(),
            other => return Err(format!("unknown option {other}")),
        }
    }
    Ok(out)
}

/// `0.0005` or `1/2000`.
fn parse_scale(v: &str) -> Result<f64, String> {
    let bad = |e: std::num::ParseFloatError| format!("--length-scale {v}: {e}");
    match v.split_once('/') {
        Some((a, b)) => {
            Ok(a.trim().parse::<f64>().map_err(bad)? / b.trim().parse::<f64>().map_err(bad)?)
        }
        None => v.parse().map_err(bad),
    }
}

fn line(name: &str, s: &LampScore) {
    let p = &s.pose;
    println!(
        "{name:8} x {:.4} y {:.4} z {:.4} m, azimuth {:.2}°, elevation {:.2}° | hostable {} \
         ({:.2} %) | mapped {} ({:.2} %) | cost {:.4}",
        p.position_m[0],
        p.position_m[1],
        p.position_m[2],
        p.azimuth_deg,
        p.elevation_deg,
        s.hostable,
        100.0 * s.hostable_share(),
        s.mapped,
        100.0 * s.mapped_share(),
        s.cost
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = args()?;
    let generated;
    let mission: &Mission = match args.mission.as_str() {
        "embedded" => itokawa::mission(),
        "seventy-days" => {
            generated = generate::seventy_days().mission();
            &generated
        }
        other => return Err(format!("unknown mission {other}: embedded or seventy-days").into()),
    };
    let facility = Facility::raffaello();
    let mut settings = MapSettings::default();
    settings.solve.threads = args.threads;
    if let Some(s) = args.length_scale {
        settings.preprocess.length_scale = s;
    }
    let start = Instant::now();
    let choice = lamp::search(
        mission,
        &facility,
        &settings,
        &LampSearchSettings::default(),
    )?;
    let elapsed = start.elapsed().as_secs_f64();
    println!(
        "{} mission samples, δ_L {}, {:.2} s: {:?}",
        choice.chosen.mission_samples,
        settings.preprocess.length_scale,
        elapsed,
        choice.evaluations
    );
    line("baseline", &choice.baseline);
    line("chosen", &choice.chosen);
    if args.toml {
        print!("{}", choice.facility.to_toml());
    }
    Ok(())
}
