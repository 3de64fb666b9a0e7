//! `raffaello-map urdf`: print the URDF of the cell (the default facility's or a given one's,
//! with the mock-up on the face of one hemisphere), to standard output or to `--out FILE`.

use crate::cli::{HemisphereArg, UrdfArgs};
use crate::config::load_facility_into;
use crate::files::Inputs;
use crate::Outcome;
use raffaello_mapper::leg::Hemisphere;
use raffaello_mapper::urdf::cell_urdf;
use std::io::Write;

/// Run the command, printing to `stdout`.
pub(crate) fn run<W: Write>(args: &UrdfArgs, stdout: W) -> anyhow::Result<Outcome> {
    let mut inputs = Inputs::default();
    let f = load_facility_into(args.facility.as_deref(), &mut Vec::new(), &mut inputs)?;
    let hemisphere = match args.hemisphere {
        HemisphereArg::North => Hemisphere::North,
        HemisphereArg::South => Hemisphere::South,
    };
    let text = cell_urdf(&f, hemisphere);
    crate::files::write_or_print(args.out.as_deref(), text.as_bytes(), &inputs, stdout)?;
    Ok(Outcome::Success)
}
