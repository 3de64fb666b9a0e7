//! What the report's coverage figures show: per mission sample its time, range and phase
//! angle, whether the facility can host it ([`raffaello_mapper::envelope`]) and whether a piece
//! in the plan holds it.
//!
//! # Where the envelope comes from
//!
//! After `map --report` (or `report` without `--plan`) the run's own envelope and pieces are
//! used: a sample is mapped when a piece in the plan holds it. From a plan file the mission is
//! re-read from the inputs the plan records (as for the landscape, see [`super::landscape`]) and
//! [`raffaello_mapper::run::envelope`] recomputes the envelope with the recorded
//! pre-processing, solver and envelope settings in the report's facility; a sample is mapped
//! when it lies in the mission range of one of the plan's legs (a piece holds every mission
//! sample of its range).

use super::landscape::mission_of;
use anyhow::{bail, Context};
use raffaello_mapper::envelope::{Binding, MissionHosting};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::plan::Plan;
use raffaello_mapper::run::{self, MapRun, MapSettings};
use std::collections::BTreeMap;
use std::path::Path;

/// What a mission sample is in the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Class {
    /// Held by a piece in the plan.
    Mapped,
    /// Hostable, in no piece of the plan.
    Hostable,
    /// Not hostable, with the family that binds closest.
    Unhostable(Binding),
}

impl Class {
    /// Legend words.
    pub(crate) fn label(self) -> String {
        match self {
            Class::Mapped => "mapped (in the plan)".into(),
            Class::Hostable => "hostable, not mapped".into(),
            Class::Unhostable(b) => format!("not hostable: {}", b.label()),
        }
    }

    /// A token for `data-class` attributes: `mapped`, `hostable`, `unhostable-reach`,
    /// `unhostable-joint-limit`, `unhostable-lamp-shadow-phase`, …
    pub(crate) fn token(self) -> String {
        match self {
            Class::Mapped => "mapped".into(),
            Class::Hostable => "hostable".into(),
            Class::Unhostable(b) => format!("unhostable-{}", b.label().replace([' ', '/'], "-")),
        }
    }
}

/// One mission sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Sample {
    /// Mission time since the epoch, s.
    pub(crate) t: f64,
    /// Range from the target centre, m (unscaled).
    pub(crate) range_m: f64,
    /// Phase angle, deg.
    pub(crate) phase_deg: f64,
    /// Whether the envelope hosts it.
    pub(crate) hostable: bool,
    /// Its class.
    pub(crate) class: Class,
}

/// The mission samples of a run, classified.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Coverage {
    /// The mission's epoch (its first sample), as the mission states it.
    pub(crate) epoch0: String,
    /// Per mission sample, in mission order.
    pub(crate) samples: Vec<Sample>,
}

impl Coverage {
    /// Classify `mission` (the envelope's per-sample hosting) with `mapped[k]` saying whether
    /// the plan holds mission sample `k`.
    fn new(epoch0: &str, mission: &[MissionHosting], mapped: &[bool]) -> Coverage {
        let samples = mission
            .iter()
            .zip(mapped)
            .map(|(m, &mapped)| Sample {
                t: m.t,
                range_m: m.range_m,
                phase_deg: m.phase_deg,
                hostable: m.hostable,
                class: if mapped {
                    Class::Mapped
                } else if m.hostable {
                    Class::Hostable
                } else {
                    Class::Unhostable(m.binding)
                },
            })
            .collect();
        Coverage {
            epoch0: epoch0.to_string(),
            samples,
        }
    }

    /// The coverage of an in-memory run: its envelope, and the mission samples of its pieces
    /// in the plan.
    pub(crate) fn of_run(run: &MapRun) -> Coverage {
        let mission = &run.envelope.mission;
        let mut mapped = vec![false; mission.len()];
        for p in run.pieces.iter().filter(|p| p.in_plan()) {
            for s in &p.outcome.leg.samples {
                if let Some(m) = mapped.get_mut(s.mission_index) {
                    *m = true;
                }
            }
        }
        Coverage::new(&run.plan.record.mission.epoch0, mission, &mapped)
    }

    /// The coverage of a plan file: the envelope recomputed from the inputs the plan records
    /// (re-read next to `plan_dir` too) in `facility`, and the mission ranges of its legs.
    ///
    /// # Errors
    /// A recorded input that cannot be re-read or changed, settings or a facility the envelope
    /// refuses, or a mission that no longer has the plan's sample count.
    pub(crate) fn of_plan(
        p: &Plan,
        facility: &Facility,
        plan_dir: Option<&Path>,
    ) -> anyhow::Result<Coverage> {
        let mission = mission_of(p, plan_dir)?;
        let settings = MapSettings {
            preprocess: p.record.preprocess,
            solve: p.record.solve.clone(),
            envelope: p.record.envelope,
            ..MapSettings::default()
        };
        let e = run::envelope(&mission, facility, &settings)
            .context("cannot recompute the hosting envelope of the plan's mission")?;
        let n = e.envelope.mission.len();
        if n != p.record.mission.samples {
            bail!(
                "the mission re-read has {n} samples, the plan records {}",
                p.record.mission.samples
            );
        }
        let mut mapped = vec![false; n];
        for l in &p.legs {
            let [a, b] = l.record.summary.mission_range;
            for m in mapped.iter_mut().take(b + 1).skip(a) {
                *m = true;
            }
        }
        Ok(Coverage::new(
            &p.record.mission.epoch0,
            &e.envelope.mission,
            &mapped,
        ))
    }

    /// Samples per class, in class order.
    pub(crate) fn counts(&self) -> BTreeMap<Class, usize> {
        let mut out = BTreeMap::new();
        for s in &self.samples {
            *out.entry(s.class).or_insert(0) += 1;
        }
        out
    }

    /// `N mission samples, H hostable (x %), M mapped (y % of hostable)`, and how many
    /// mapped samples the envelope calls not hostable when there are any (the envelope
    /// tries x₂ = 0 on a grid; a piece may host more).
    pub(crate) fn summary(&self) -> String {
        let n = self.samples.len();
        let h = self.samples.iter().filter(|s| s.hostable).count();
        let mapped = || self.samples.iter().filter(|s| s.class == Class::Mapped);
        let m = mapped().count();
        let mut out = format!(
            "{n} mission samples, {h} hostable ({:.1} %), {m} mapped ({:.1} % of hostable)",
            percent(h, n),
            percent(m, h)
        );
        let beyond = mapped().filter(|s| !s.hostable).count();
        if beyond > 0 {
            out.push_str(&format!(
                "; {beyond} of the mapped samples are not hostable by the envelope"
            ));
        }
        out
    }
}

/// `100 a / b`, 0 when `b` is 0.
fn percent(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        100.0 * a as f64 / b as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use raffaello_mapper::plan::{self, InputRecord};
    use std::sync::OnceLock;

    /// The embedded mission mapped once with the defaults, its inputs recorded as `map` does.
    fn embedded() -> &'static MapRun {
        static RUN: OnceLock<MapRun> = OnceLock::new();
        RUN.get_or_init(|| {
            let f = Facility::raffaello();
            let m = raffaello_mapper::mission::itokawa::mission();
            let mut run = run::map(m, &f, &MapSettings::for_facility(&f), None).unwrap();
            run.plan.record.inputs = vec![run::embedded_input()];
            run
        })
    }

    fn plan_of(run: &MapRun) -> Plan {
        plan::read(&plan::encode(&run.plan).unwrap().0).unwrap()
    }

    fn count(c: &Coverage, f: impl Fn(&Sample) -> bool) -> usize {
        c.samples.iter().filter(|s| f(s)).count()
    }

    #[test]
    fn classes_agree_with_the_runs_coverage_on_the_embedded_mission() {
        let run = embedded();
        let c = Coverage::of_run(run);
        let cov = run.coverage();
        assert_eq!(c.samples.len(), cov.mission_samples);
        assert_eq!(count(&c, |s| s.class == Class::Mapped), cov.mapped);
        assert_eq!(count(&c, |s| s.hostable), cov.hostable);
        // Mapped ⊆ hostable: the classes partition the samples into mapped, hostable and not.
        assert_eq!(count(&c, |s| s.class == Class::Mapped && !s.hostable), 0);
        assert_eq!(
            count(&c, |s| matches!(s.class, Class::Mapped | Class::Hostable)),
            cov.hostable
        );
        for s in &c.samples {
            assert_eq!(
                matches!(s.class, Class::Unhostable(_)),
                !s.hostable,
                "{s:?}"
            );
        }
        // The binding of each unhostable sample is the envelope's.
        for (s, m) in c.samples.iter().zip(&run.envelope.mission) {
            if let Class::Unhostable(b) = s.class {
                assert_eq!(b, m.binding);
            }
            assert_eq!((s.t, s.range_m, s.phase_deg), (m.t, m.range_m, m.phase_deg));
        }
        let counts = c.counts();
        assert_eq!(counts.values().sum::<usize>(), cov.mission_samples);
        let summary = c.summary();
        assert!(
            summary.starts_with(&format!(
                "{} mission samples, {} hostable",
                cov.mission_samples, cov.hostable
            )),
            "{summary}"
        );
        assert!(
            summary.contains(&format!("{} mapped", cov.mapped)),
            "{summary}"
        );
    }

    #[test]
    fn embedded_figures_are_small() {
        let c = Coverage::of_run(embedded());
        let (t, s) = (
            super::super::coverage_svg::timeline(&c).len(),
            super::super::coverage_svg::scatter(&c).len(),
        );
        eprintln!("embedded mission: timeline {t} B, scatter {s} B");
        assert!(t < 60_000 && s < 150_000, "{t} {s}");
    }

    /// The 70-day mission's envelope (20,161 samples; several seconds): the figures' sizes
    /// with every hostable sample taken as mapped and with none mapped.
    #[test]
    #[ignore = "computes a 20,161-sample envelope; run with --ignored to measure"]
    fn long_mission_figures_are_small() {
        let f = Facility::raffaello();
        let m = raffaello_mapper::mission::generate::seventy_days().mission();
        let e = run::envelope(&m, &f, &MapSettings::for_facility(&f)).unwrap();
        let hosted: Vec<bool> = e.envelope.mission.iter().map(|h| h.hostable).collect();
        for mapped in [hosted.clone(), vec![false; hosted.len()]] {
            let c = Coverage::new(&m.epoch0, &e.envelope.mission, &mapped);
            let (t, s) = (
                super::super::coverage_svg::timeline(&c).len(),
                super::super::coverage_svg::scatter(&c).len(),
            );
            eprintln!("{}: timeline {t} B, scatter {s} B", c.summary());
            assert!(t < 150_000 && s < 250_000, "{t} {s}");
        }
    }

    #[test]
    fn a_plan_file_gives_the_runs_classes() {
        let run = embedded();
        let p = plan_of(run);
        let from_plan = Coverage::of_plan(&p, &run.facility, None).unwrap();
        assert_eq!(from_plan, Coverage::of_run(run));
    }

    #[test]
    fn missing_or_changed_inputs_are_a_reason_not_a_panic() {
        let run = embedded();
        let mut p = plan_of(run);
        // No mission recorded.
        p.record.inputs.clear();
        let e = Coverage::of_plan(&p, &run.facility, None).unwrap_err();
        assert!(format!("{e:#}").contains("no mission input"), "{e:#}");
        // A CSV that is not there.
        p.record.inputs = vec![InputRecord::new("csv", "gone-away.csv", b"t,x\n")];
        let dir = tempfile::tempdir().unwrap();
        let e = Coverage::of_plan(&p, &run.facility, Some(dir.path())).unwrap_err();
        assert!(format!("{e:#}").contains("gone-away.csv"), "{e:#}");
        // Another build's embedded mission.
        p.record.inputs = vec![InputRecord::new("embedded", "embedded", b"other")];
        let e = Coverage::of_plan(&p, &run.facility, None).unwrap_err();
        assert!(format!("{e:#}").contains("differs"), "{e:#}");
        // Settings the envelope refuses.
        let mut p = plan_of(run);
        p.record.preprocess.length_scale = -1.0;
        assert!(Coverage::of_plan(&p, &run.facility, None).is_err());
        // In the report: no figures, the reason in index.html.
        let (svgs, html) = super::super::coverage_figures(&Err("the reason".into()));
        assert!(svgs.is_empty());
        assert!(html.contains("not drawn: the reason"), "{html}");
    }
}
