//! The default run (the embedded mission in the embedded facility), mapped once for every test
//! module of this binary that reads its plan, and that plan written for a controller and read
//! back.

use std::sync::OnceLock;

use raffaello_mapper::facility::Facility;
use raffaello_mapper::plan::{self, Controller, GoalSettings, GoalShape, Plan};
use raffaello_mapper::run::{self, MapRun, MapSettings};

/// The default run, mapped on first use.
pub(crate) fn default_run() -> &'static MapRun {
    static RUN: OnceLock<MapRun> = OnceLock::new();
    RUN.get_or_init(|| {
        let f = Facility::raffaello();
        let m = raffaello_mapper::mission::itokawa::mission();
        run::map(m, &f, &MapSettings::for_facility(&f), None).unwrap()
    })
}

/// The default run's plan with its goals shaped for `controller` and `shape`, encoded and
/// decoded.
pub(crate) fn plan_for(controller: Controller, shape: GoalShape) -> Plan {
    let mut input = default_run().plan.clone();
    input.record.goals = GoalSettings {
        controller,
        shape,
        ..GoalSettings::default()
    };
    let (bytes, _) = plan::encode(&input).unwrap();
    plan::read(&bytes).unwrap()
}
