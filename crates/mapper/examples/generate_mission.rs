//! Writes a generated mission (`mission::generate`) as the files `raffaello-map` reads: the
//! mission CSV and the three CCSDS files (spacecraft OEM, target AEM, Sun OEM).
//!
//! ```text
//! cargo run --release -p raffaello-mapper --example generate_mission -- list
//! cargo run --release -p raffaello-mapper --example generate_mission -- N DIR
//! raffaello-map map --csv DIR/mission.csv
//! raffaello-map map --oem DIR/spacecraft.oem --aem DIR/target.aem --sun-oem DIR/sun.oem
//! ```
//! `list` prints the missions of `families()` by number; `N DIR` writes mission N (or
//! `seventy` for `seventy_days()`) into DIR.

use std::path::Path;

use raffaello_mapper::mission::export;
use raffaello_mapper::mission::generate::{families, seventy_days};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let specs = families();
    match args.as_slice() {
        [list] if list == "list" => {
            for (k, s) in specs.iter().enumerate() {
                println!("{k:>3}  {}", s.name());
            }
            Ok(())
        }
        [which, dir] => {
            let spec = if which == "seventy" {
                seventy_days()
            } else {
                let k: usize = which.parse()?;
                *specs
                    .get(k)
                    .ok_or_else(|| format!("no mission {k}: there are {}", specs.len()))?
            };
            let mission = spec.try_mission()?;
            let dir = Path::new(dir);
            std::fs::create_dir_all(dir)?;
            std::fs::write(dir.join("mission.csv"), export::csv(&mission))?;
            std::fs::write(dir.join("spacecraft.oem"), export::oem(&mission))?;
            std::fs::write(dir.join("target.aem"), export::aem(&mission))?;
            std::fs::write(dir.join("sun.oem"), export::sun_oem(&mission))?;
            println!(
                "{}: {} samples written to {}",
                spec.name(),
                mission.samples.len(),
                dir.display()
            );
            Ok(())
        }
        _ => Err("usage: generate_mission list | generate_mission N|seventy DIR".into()),
    }
}
