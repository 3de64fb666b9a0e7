//! From parsed arguments to loaded, checked objects (ripgrep's "high args"): the mission, the
//! facility, the pre-processing and solver settings, and the record of the inputs. Nothing
//! after this module looks at raw strings or paths of inputs.

use crate::cli::MapArgs;
use anyhow::Context;
use mapper::facility::Facility;
use mapper::legs::SolveSettings;
use mapper::mission::Mission;
use mapper::plan::InputRecord;
use mapper::preprocess::{Settings, TimeScale};
use std::path::Path;

/// Everything `map` needs, loaded and validated.
#[derive(Debug)]
pub(crate) struct MapConfig {
    /// The mission.
    pub(crate) mission: Mission,
    /// The facility (mock-up scale set to the length scale; its mount follows it).
    pub(crate) facility: Facility,
    /// Pre-processing settings.
    pub(crate) pre: Settings,
    /// Solver settings.
    pub(crate) solve: SolveSettings,
    /// Input files and their hashes, for the plan's metadata.
    pub(crate) inputs: Vec<InputRecord>,
}

fn read_input(role: &str, path: &Path, inputs: &mut Vec<InputRecord>) -> anyhow::Result<()> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    inputs.push(InputRecord::new(role, &path.display().to_string(), &bytes));
    Ok(())
}

/// Load the facility named by `path`, or the embedded RAFFAELLO facility.
pub(crate) fn load_facility(
    path: Option<&Path>,
    inputs: &mut Vec<InputRecord>,
) -> anyhow::Result<Facility> {
    match path {
        Some(p) => {
            read_input("facility", p, inputs)?;
            Ok(Facility::load(p)?)
        }
        None => {
            let f = Facility::raffaello();
            f.validate()?;
            Ok(f)
        }
    }
}

impl MapConfig {
    /// Load and check every input named by `args`.
    ///
    /// # Errors
    ///
    /// Unreadable files, reader errors (file:line:field), facility errors (the TOML key),
    /// invalid scales.
    pub(crate) fn from_args(args: &MapArgs) -> anyhow::Result<Self> {
        let mut inputs = Vec::new();
        let mission = if let Some(csv) = &args.csv {
            read_input("csv", csv, &mut inputs)?;
            Mission::from_csv(csv)?
        } else if let (Some(oem), Some(aem), Some(sun)) = (&args.oem, &args.aem, &args.sun_oem) {
            read_input("oem", oem, &mut inputs)?;
            read_input("aem", aem, &mut inputs)?;
            read_input("sun_oem", sun, &mut inputs)?;
            Mission::from_ccsds(oem, aem, sun)?
        } else {
            let m = mapper::itokawa::mission().clone();
            let text = mapper::export::csv(&m);
            inputs.push(InputRecord::new(
                "embedded",
                "embedded Itokawa mission (mapper::itokawa)",
                text.as_bytes(),
            ));
            m
        };
        let mut facility = load_facility(args.facility.as_deref(), &mut inputs)?;
        let length_scale = match args.length_scale {
            Some(s) => {
                if (s.0 - facility.mockup.delta_l).abs() > 1e-12 * s.0 {
                    tracing::info!(
                        "length scale {} differs from the facility mock-up's {}: the mock-up is \
                         taken at the requested scale, seated on its support (the mount follows)",
                        s.0,
                        facility.mockup.delta_l
                    );
                }
                facility.mockup.delta_l = s.0;
                facility
                    .validate()
                    .context("facility with the requested length scale")?;
                s.0
            }
            None => facility.mockup.delta_l,
        };
        let time_scale = match (args.time_scale, args.leg_duration) {
            (Some(s), _) => TimeScale::Factor(s.0),
            (None, Some(d)) => TimeScale::LegDuration(d),
            (None, None) => Settings::default().time_scale,
        };
        let pre = Settings {
            length_scale,
            time_scale,
            ..Settings::default()
        };
        pre.validate()?;
        let solve = SolveSettings {
            threads: args.threads.map(usize::from),
            ..SolveSettings::default()
        };
        solve.validate()?;
        Ok(Self {
            mission,
            facility,
            pre,
            solve,
            inputs,
        })
    }
}
