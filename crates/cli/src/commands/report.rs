//! `raffaello-map report` / `map --report DIR`: SVG figures in the manner of the thesis'
//! chapter 3, computed from a plan (joint angles with limits, joint speeds with limits, reach
//! margins, manipulability μ1..μ3, per-leg validation errors, a top view of the room to scale
//! with both EE paths, the cost/constraint landscape of one leg over (x₁, x₃) — see
//! [`landscape`]), the coverage of the mission by the hosting envelope and the plan (a timeline
//! and a range × phase-angle scatter, see [`coverage`] and [`coverage_svg`]) and an
//! `index.html` linking them with the coverage counts and the per-leg table.
//!
//! The line and scatter figures are drawn with plotters' SVG backend ([`plot`]); the landscape
//! and coverage figures are written by hand (see their modules for why). No font or system
//! library is needed: the SVG holds `<text>`, laid out by whatever renders it.

use crate::cli::ReportArgs;
use crate::config::load_facility_into;
use crate::files::Inputs;
use crate::Outcome;
use anyhow::Context;
use gp12_kin::{fk, ik, jacobian, manipulability, IkRequest};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::plan::{self, GoalShape, JointTrajectoryPoint, Plan, ReadGoal};
use raffaello_mapper::run::MapRun;
use raffaello_mapper::validation::ValidationReport;
use std::fmt::Write as _;
use std::path::Path;

mod coverage;
mod coverage_svg;
mod landscape;
mod landscape_svg;
mod plot;

use plot::{Axis, Marker, Panel, Series, Style};
use plotters::style::RGBColor;

pub(crate) use coverage::Coverage;

pub(crate) use landscape::Request as LandscapeRequest;

/// The size of one panel of the multi-panel figures, px.
const PANEL: (u32, u32) = (600, 260);

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn svg_doc(w: f64, h: f64, body: &str) -> String {
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">{body}</svg>
"#
    )
}

/// Per-sample quantities recomputed from the plan's joints.
struct Derived {
    t: Vec<f64>,
    q: [Vec<[f64; 6]>; 2],
    qdot: [Vec<[f64; 6]>; 2],
    reach: [Vec<f64>; 2],
    mu_lin: [Vec<[f64; 3]>; 2],
    ee_xy: [Vec<(f64, f64)>; 2],
}

impl Derived {
    /// The plan's time span, s.
    fn span(&self) -> [f64; 2] {
        let finite = || self.t.iter().copied().filter(|t| t.is_finite());
        [
            finite().fold(f64::INFINITY, f64::min),
            finite().fold(f64::NEG_INFINITY, f64::max),
        ]
    }
}

#[allow(clippy::needless_range_loop)] // r indexes several per-robot arrays
fn derive(p: &Plan, f: &Facility) -> Derived {
    let mut d = Derived {
        t: Vec::new(),
        q: [Vec::new(), Vec::new()],
        qdot: [Vec::new(), Vec::new()],
        reach: [Vec::new(), Vec::new()],
        mu_lin: [Vec::new(), Vec::new()],
        ee_xy: [Vec::new(), Vec::new()],
    };
    for leg in &p.legs {
        let h = leg.record.summary.hemisphere;
        let robots = f.kinematics(h);
        for s in &leg.samples {
            d.t.push(s.t());
            for r in 0..2 {
                d.q[r].push(s.q[r]);
                d.qdot[r].push(s.qdot[r]);
                let (reach, xy) = match fk(&robots[r], &s.q[r]) {
                    Ok(out) => {
                        let m = ik(
                            &robots[r],
                            &out.t_g_ee,
                            &IkRequest::Nearest { previous: s.q[r] },
                        )
                        .map(|i| i.reach_margin)
                        .unwrap_or(f64::NAN);
                        (m, (out.t_g_ee.translation.x, out.t_g_ee.translation.y))
                    }
                    Err(_) => (f64::NAN, (f64::NAN, f64::NAN)),
                };
                d.reach[r].push(reach);
                d.ee_xy[r].push(xy);
                let mu = jacobian(&robots[r], &s.q[r])
                    .map(|j| manipulability(&j).linear)
                    .unwrap_or([f64::NAN; 3]);
                d.mu_lin[r].push(mu);
            }
        }
        // Break the lines between legs.
        d.t.push(f64::NAN);
        for r in 0..2 {
            d.q[r].push([f64::NAN; 6]);
            d.qdot[r].push([f64::NAN; 6]);
            d.reach[r].push(f64::NAN);
            d.ee_xy[r].push((f64::NAN, f64::NAN));
            d.mu_lin[r].push([f64::NAN; 3]);
        }
    }
    d
}

/// `(t, v(sample))` for every sample of robot `r` (NaN between legs).
fn over_time<T>(d: &Derived, rows: &[T], v: impl Fn(&T) -> f64) -> Vec<(f64, f64)> {
    d.t.iter().zip(rows).map(|(&t, x)| (t, v(x))).collect()
}

/// The time span of a figure's samples (finite times only) and what they are: the goals as
/// sent when `from_goals`, else the leg samples.
fn time_span(t: &[f64], from_goals: bool) -> ([f64; 2], &'static str) {
    let finite = || t.iter().copied().filter(|t| t.is_finite());
    let span = [
        finite().fold(f64::INFINITY, f64::min),
        finite().fold(f64::NEG_INFINITY, f64::max),
    ];
    let what = if from_goals {
        "goals as sent: legs, ramps, transfers"
    } else {
        "legs"
    };
    (span, what)
}

/// Joint angles of robot `r` over the whole session the plan sends (legs with their ramps,
/// and the transfers; the leg samples when the plan has no goal), one panel per axis, with the
/// joint limits and the limits less the mapper's margin δ_θ.
fn joints_figure(d: &Derived, p: &Plan, f: &Facility, r: usize) -> anyhow::Result<String> {
    let lim = f.robots[r].limits();
    let session = session_track(p, |pt| &pt.positions);
    let (t, q): (Vec<f64>, Vec<[f64; 6]>) = if session.is_empty() {
        (d.t.clone(), d.q[r].clone())
    } else {
        session.iter().map(|s| (s.0, s.1[r])).unzip()
    };
    let (span, what) = time_span(&t, !session.is_empty());
    let margin = f.margins.theta_deg;
    let panels: Vec<Panel> = (0..6)
        .map(|k| {
            let (lo, hi) = (lim.lower[k].to_degrees(), lim.upper[k].to_degrees());
            Panel {
                title: format!(
                    "GP12_{} axis {} ({}): joint angle ({what})",
                    r + 1,
                    k + 1,
                    gp12_kin::JOINT_NAMES[k]
                ),
                x: Axis::linear("plan time [s]"),
                y: Axis::linear("θ [deg]"),
                series: vec![
                    Series::level("limit", plot::LIMIT, lo, span).width(2),
                    Series::level("", plot::LIMIT, hi, span).width(2),
                    Series::level("limit − δθ", plot::MARGIN, lo + margin, span),
                    Series::level("", plot::MARGIN, hi - margin, span),
                    Series::new(
                        "θ",
                        plot::PALETTE[r],
                        Style::Line,
                        t.iter()
                            .zip(&q)
                            .map(|(&t, q)| (t, q[k].to_degrees()))
                            .collect(),
                    )
                    .width(2),
                ],
                legend: true,
            }
        })
        .collect();
    plot::figure(&panels, 2, PANEL)
}

/// Which values of a goal point: positions or velocities.
type Pick = fn(&JointTrajectoryPoint) -> &[f64];

/// Both robots' values `pick` at every point of one goal as sent: `(t, [GP12₁, GP12₂])`;
/// `None` when its parts do not line up (then `verify` says why).
fn goal_track(
    shape: GoalShape,
    goals: &[&ReadGoal],
    pick: Pick,
) -> Option<Vec<(f64, [[f64; 6]; 2])>> {
    // (robot's first joint in the message, message) per robot.
    let parts: Vec<(usize, &ReadGoal)> = match shape {
        GoalShape::PerRobot => goals.iter().map(|g| (0, *g)).collect(),
        GoalShape::Combined => goals.iter().flat_map(|g| [(0, *g), (6, *g)]).collect(),
    };
    let [(ja, a), (jb, b)] = parts.as_slice() else {
        return None;
    };
    if a.trajectory.points.len() != b.trajectory.points.len() {
        return None;
    }
    let rates = |v: &[f64], at: usize| -> Option<[f64; 6]> {
        v.get(at..at + 6).map(|s| std::array::from_fn(|j| s[j]))
    };
    a.trajectory
        .points
        .iter()
        .zip(&b.trajectory.points)
        .map(|(pa, pb)| {
            Some((
                (a.start_ns + pa.time_from_start.nanos()) as f64 * 1e-9,
                [rates(pick(pa), *ja)?, rates(pick(pb), *jb)?],
            ))
        })
        .collect()
}

/// The values `pick` of the whole session the plan sends, goal by goal (each leg's goal with
/// its ramps, and the transfers) in time order, NaN between goals: `(t, [GP12₁, GP12₂])`.
/// Empty when the plan has no goal (then the leg samples are drawn).
fn session_track(p: &Plan, pick: Pick) -> Vec<(f64, [[f64; 6]; 2])> {
    let shape = p.record.goals.shape;
    let per_goal = match shape {
        GoalShape::PerRobot => 2,
        GoalShape::Combined => 1,
    };
    let mut goals: Vec<Vec<&ReadGoal>> = p
        .legs
        .iter()
        .flat_map(|l| l.goals.chunks(per_goal).map(|c| c.iter().collect()))
        .collect();
    goals.extend(p.transfers.chunks(per_goal).map(|c| c.iter().collect()));
    let mut tracks: Vec<Vec<(f64, [[f64; 6]; 2])>> = goals
        .iter()
        .filter_map(|g| goal_track(shape, g, pick))
        .collect();
    tracks.sort_by(|a, b| {
        let t = |v: &Vec<(f64, [[f64; 6]; 2])>| v.first().map_or(0.0, |p| p.0);
        t(a).total_cmp(&t(b))
    });
    let mut out = Vec::new();
    for t in tracks {
        out.extend(t);
        out.push((f64::NAN, [[f64::NAN; 6]; 2]));
    }
    out
}

/// Joint speeds |q̇| of both robots over the whole session the plan sends (legs with their
/// ramps, and the transfers between legs), one panel per axis (log scale), with the speed
/// limit and the limit less the mapper's margin δ_θ̇.
fn speeds_figure(d: &Derived, p: &Plan, f: &Facility) -> anyhow::Result<String> {
    let session = session_track(p, |pt| &pt.velocities);
    // From the goals, or else the leg samples.
    let (t, qdot): (Vec<f64>, [Vec<[f64; 6]>; 2]) = if session.is_empty() {
        (d.t.clone(), d.qdot.clone())
    } else {
        (
            session.iter().map(|s| s.0).collect(),
            [0, 1].map(|r| session.iter().map(|s| s.1[r]).collect()),
        )
    };
    let (span, what) = time_span(&t, !session.is_empty());
    let margin = f.margins.theta_dot_rad_s;
    let panels: Vec<Panel> = (0..6)
        .map(|k| {
            let limit = f.robots[0].speed_rad_s[k].max(f.robots[1].speed_rad_s[k]);
            // Down to the decade below the slowest 1 % of the samples (at most six decades
            // below the limit); slower samples (a reversal, a robot at rest) sit on the axis.
            let mut speeds: Vec<f64> = qdot
                .iter()
                .flat_map(|q| q.iter().map(|q| q[k].abs().to_degrees()))
                .filter(|v| v.is_finite() && *v > 0.0)
                .collect();
            speeds.sort_by(f64::total_cmp);
            let slow = speeds
                .get(speeds.len() / 100)
                .copied()
                .unwrap_or(limit.to_degrees() * 1e-3);
            let floor = 10f64
                .powf(slow.log10().floor())
                .max(10f64.powf(limit.to_degrees().log10().floor() - 6.0));
            let mut series = Vec::new();
            for r in 0..2 {
                let lim = f.robots[r].speed_rad_s[k];
                let name = |s: &str| {
                    if f.robots[0].speed_rad_s[k] == f.robots[1].speed_rad_s[k] {
                        if r == 0 {
                            s.to_string()
                        } else {
                            String::new()
                        }
                    } else {
                        format!("GP12_{} {s}", r + 1)
                    }
                };
                series.push(
                    Series::level(&name("limit"), plot::LIMIT, lim.to_degrees(), span).width(2),
                );
                series.push(Series::level(
                    &name("limit − δθ̇"),
                    plot::MARGIN,
                    (lim - margin).max(0.0).to_degrees(),
                    span,
                ));
            }
            for (r, rates) in qdot.iter().enumerate() {
                series.push(
                    Series::new(
                        &format!("GP12_{} |q̇|", r + 1),
                        plot::PALETTE[r],
                        Style::Line,
                        t.iter()
                            .zip(rates)
                            .map(|(&t, q)| (t, q[k].abs().to_degrees().max(floor)))
                            .collect(),
                    )
                    .width(2),
                );
            }
            Panel {
                title: format!(
                    "Axis {} ({}): joint speed ({what})",
                    k + 1,
                    gp12_kin::JOINT_NAMES[k]
                ),
                x: Axis::linear("plan time [s]"),
                y: Axis::log("|q̇| [deg/s]").range(floor, limit.to_degrees()),
                series,
                legend: true,
            }
        })
        .collect();
    plot::figure(&panels, 2, PANEL)
}

fn reach_figure(d: &Derived, f: &Facility) -> anyhow::Result<String> {
    let span = d.span();
    let mut series =
        vec![Series::level("−δ_distance", plot::LIMIT, -f.margins.distance_m, span).width(2)];
    for r in 0..2 {
        series.push(
            Series::new(
                &format!("GP12_{}", r + 1),
                plot::PALETTE[r],
                Style::Line,
                over_time(d, &d.reach[r], |&m| m),
            )
            .width(2),
        );
    }
    let panel = Panel {
        title: "Reach margin (< 0: reachable; the mapper keeps it ≤ −δ_distance)".into(),
        x: Axis::linear("plan time [s]"),
        y: Axis::linear("reach margin [m]"),
        series,
        legend: true,
    };
    plot::figure(&[panel], 1, (760, 300))
}

fn mu_figure(d: &Derived) -> anyhow::Result<String> {
    let panels: Vec<Panel> = (0..2)
        .map(|r| Panel {
            title: format!("GP12_{}: manipulability of A_v = J_v J_vᵀ", r + 1),
            x: Axis::linear("plan time [s]"),
            y: Axis::log("μ1, μ2 [–]; μ3 [m³]"),
            series: (0..3)
                .map(|k| {
                    Series::new(
                        ["μ1 = √(λmax/λmin)", "μ2 = λmax/λmin", "μ3 = √(λ1λ2λ3)"][k],
                        plot::PALETTE[[0, 2, 5][k]],
                        Style::Line,
                        over_time(
                            d,
                            &d.mu_lin[r],
                            |m| if m[k] > 0.0 { m[k] } else { f64::NAN },
                        ),
                    )
                    .width(2)
                })
                .collect(),
            legend: true,
        })
        .collect();
    plot::figure(&panels, 1, (760, 280))
}

fn validation_figure(p: &Plan) -> anyhow::Result<String> {
    type Pick = fn(&ValidationReport) -> f64;
    let keys: [(Pick, &str, Marker); 6] = [
        (
            |v| v.target_frame.position_abs_m,
            "ᵀr_C [m]",
            Marker::Circle,
        ),
        (
            |v| v.target_frame.velocity_abs_m_s,
            "ᵀv_C [m/s]",
            Marker::Triangle,
        ),
        (
            |v| v.target_frame.camera_attitude_rad,
            "R_T/C [rad]",
            Marker::Cross,
        ),
        (
            |v| v.target_frame.sun_rad,
            "Sun direction [rad]",
            Marker::Circle,
        ),
        (|v| v.camera.max_px, "camera [px]", Marker::Triangle),
        (
            |v| v.inertial_frame.position_abs_m,
            "ᴺr_C [m]",
            Marker::Cross,
        ),
    ];
    let series = keys
        .iter()
        .enumerate()
        .map(|(i, (k, name, m))| {
            Series::new(
                name,
                plot::PALETTE[i],
                Style::Marked(*m, 1),
                p.legs
                    .iter()
                    .map(|l| {
                        let v = l.validation.as_ref().map_or(f64::NAN, |v| k(&v.report));
                        // A zero error has no place on a log axis: left out.
                        (
                            l.record.summary.id as f64,
                            if v > 0.0 { v } else { f64::NAN },
                        )
                    })
                    .collect(),
            )
        })
        .collect();
    let panel = Panel {
        title: "Validation: largest error per leg".into(),
        x: Axis::linear("leg").integer(),
        y: Axis::log("largest error (unit per series)"),
        series,
        legend: true,
    };
    plot::figure(&[panel], 1, (760, 320))
}

/// The top view of the room, to scale: equal metres per pixel on x and y.
const TOP_VIEW_PX_PER_M: f64 = 110.0;

/// `p + s·dir` clipped to the box `[x0, x1] × [y0, y1]` (s ≥ 0, at most `len`).
fn clip_ray(p: (f64, f64), dir: (f64, f64), len: f64, b: [f64; 4]) -> (f64, f64) {
    let mut s = len;
    for (pc, dc, lo, hi) in [(p.0, dir.0, b[0], b[1]), (p.1, dir.1, b[2], b[3])] {
        if dc > 0.0 {
            s = s.min((hi - pc) / dc);
        } else if dc < 0.0 {
            s = s.min((lo - pc) / dc);
        }
    }
    let s = s.max(0.0);
    (p.0 + s * dir.0, p.1 + s * dir.1)
}

fn top_view(d: &Derived, f: &Facility) -> anyhow::Result<String> {
    let r = &f.room;
    // Half a metre around the walls, on whole decimetres.
    let dm = |v: f64| (v * 10.0).round() / 10.0;
    let xr = [
        dm(r.east_x.min(r.west_x) - 0.3),
        dm(r.east_x.max(r.west_x) + 0.3),
    ];
    let yr = [
        dm(r.north_y.min(r.south_y) - 0.3),
        dm(r.north_y.max(r.south_y) + 0.3),
    ];
    let lamp = f.lamp.position();
    let beam = f.lamp.beam().into_inner();
    let b = (beam.x, beam.y);
    let norm = (b.0 * b.0 + b.1 * b.1).sqrt();
    let beam_end = if norm > 1e-9 {
        clip_ray(
            (lamp.x, lamp.y),
            (b.0 / norm, b.1 / norm),
            f.target_range.max_distance_m * norm,
            [
                r.east_x.min(r.west_x),
                r.east_x.max(r.west_x),
                r.north_y.min(r.south_y),
                r.north_y.max(r.south_y),
            ],
        )
    } else {
        (lamp.x, lamp.y)
    };
    let base = |k: usize| {
        let t = f.robots[k].t_g_b().translation;
        vec![(t.x, t.y)]
    };
    // About 60 markers per path.
    let every = (d.ee_xy[0].len() / 60).max(1);
    let series = vec![
        Series::new(
            "room walls",
            plot::SCENERY,
            Style::Line,
            vec![
                (r.east_x, r.north_y),
                (r.west_x, r.north_y),
                (r.west_x, r.south_y),
                (r.east_x, r.south_y),
                (r.east_x, r.north_y),
            ],
        )
        .width(2),
        // The beam first: the paths are drawn over it.
        Series::new(
            "lamp beam (axis)",
            RGBColor(0xf4, 0xdc, 0x8c),
            Style::Line,
            vec![(lamp.x, lamp.y), beam_end],
        )
        .width(9),
        Series::new(
            "lamp",
            RGBColor(0xcc, 0x99, 0x00),
            Style::Points(Marker::Circle, 1),
            vec![(lamp.x, lamp.y)],
        )
        .width(3),
        Series::new(
            "GP12_1 EE (camera)",
            plot::PALETTE[0],
            Style::Marked(Marker::Circle, every),
            d.ee_xy[0].clone(),
        )
        .width(2),
        Series::new(
            "GP12_2 EE (mock-up)",
            plot::PALETTE[1],
            Style::Marked(Marker::Triangle, every),
            d.ee_xy[1].clone(),
        )
        .width(2),
        Series::new(
            "GP12_1 base",
            plot::PALETTE[0],
            Style::Points(Marker::Cross, 1),
            base(0),
        )
        .width(3),
        Series::new(
            "GP12_2 base",
            plot::PALETTE[1],
            Style::Points(Marker::Cross, 1),
            base(1),
        )
        .width(3),
    ];
    let panel = Panel {
        title: "Top view of the room ({G}, to scale): EE paths".into(),
        x: Axis::linear("x [m] (west +)").range(xr[0], xr[1]),
        y: Axis::linear("y [m] (south +)").range(yr[0], yr[1]),
        series,
        legend: true,
    };
    let plot_px = (
        ((xr[1] - xr[0]) * TOP_VIEW_PX_PER_M).round() as u32,
        ((yr[1] - yr[0]) * TOP_VIEW_PX_PER_M).round() as u32,
    );
    let size = plot::panel_size_for_plot(&panel, plot_px);
    plot::figure(&[panel], 1, size)
}

/// The landscape figure's outcome: computed, or why not.
enum LandscapeFigure {
    Drawn(Box<landscape::Landscape>),
    Skipped(String),
}

/// Compute the landscape asked for. An explicitly requested leg that is not in the plan, or
/// whose landscape cannot be computed, is an error (nothing is written); for the default leg a
/// failure only leaves the figure out, with the reason in `index.html` and a warning.
fn landscape_figure(
    p: &Plan,
    f: &Facility,
    req: &LandscapeRequest,
) -> anyhow::Result<LandscapeFigure> {
    let Some(rec) = landscape::select(p, req)? else {
        return Ok(LandscapeFigure::Skipped(
            "the plan has no leg (no piece converged)".into(),
        ));
    };
    match landscape::compute(p, rec, f, req) {
        Ok(l) => Ok(LandscapeFigure::Drawn(Box::new(l))),
        Err(e) if req.leg.is_none() => {
            tracing::warn!("no landscape figure: {e:#}");
            Ok(LandscapeFigure::Skipped(format!("{e:#}")))
        }
        Err(e) => Err(e),
    }
}

/// The coverage figures' data: `given` by a caller that holds the run, else rebuilt from the
/// inputs the plan records. When that fails the figures are left out: the reason, also
/// logged as a warning.
fn coverage_of(
    p: &Plan,
    f: &Facility,
    req: &LandscapeRequest,
    given: Option<Coverage>,
) -> Result<Coverage, String> {
    match given {
        Some(c) => Ok(c),
        None => Coverage::of_plan(p, f, req.plan_dir.as_deref()).map_err(|e| {
            tracing::warn!("no coverage figures: {e:#}");
            format!("{e:#}")
        }),
    }
}

/// The coverage figures (none when `cov` says why not) and the coverage paragraph of
/// `index.html`.
fn coverage_figures(
    cov: &Result<Coverage, String>,
) -> (Vec<(&'static str, String, String)>, String) {
    match cov {
        Ok(c) => (
            vec![
                (
                    "coverage_timeline.svg",
                    "Coverage over mission time".to_string(),
                    coverage_svg::timeline(c),
                ),
                (
                    "coverage_scatter.svg",
                    "Mission samples by range and phase angle".to_string(),
                    coverage_svg::scatter(c),
                ),
            ],
            format!("<p>Coverage: {}.</p>\n", esc(&c.summary())),
        ),
        Err(why) => (
            Vec::new(),
            format!("<p>Coverage figures not drawn: {}</p>\n", esc(why)),
        ),
    }
}

/// The per-leg table of `index.html`.
fn leg_table(p: &Plan) -> String {
    let mut html = String::from("<table border=\"1\" cellspacing=\"0\" cellpadding=\"3\"><tr><th>leg</th><th>piece</th><th>hemisphere</th><th>samples</th><th>start [s]</th><th>end [s]</th><th>x1 [rad]</th><th>x2 [rad/s]</th><th>x3</th><th>cost</th><th>max g</th><th>status</th></tr>\n");
    for l in &p.legs {
        let (r, place) = (&l.record.summary, &l.record);
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{:?}</td><td>{}</td><td>{:.3}</td><td>{:.3}</td><td>{:.4}</td><td>{:.3e}</td><td>{:.4}</td><td>{:.4}</td><td>{:.3e}</td><td>{}</td></tr>",
            r.id, esc(&r.label), r.hemisphere, place.samples, place.time_range[0], place.time_range[1], r.x[0], r.x[1], r.x[2], r.cost, r.max_constraint, esc(&crate::run::status_str(&r.status))
        );
    }
    html.push_str("</table>\n");
    html
}

/// Write every figure and `index.html` into `dir` for `plan` in `facility`; the landscape of
/// the leg `req` asks for; the coverage figures of `coverage` (when the caller holds the run)
/// or of the envelope rebuilt from the plan's inputs. Everything is computed before the first
/// file is written.
pub(crate) fn write_plan_report(
    dir: &Path,
    p: &Plan,
    f: &Facility,
    req: &LandscapeRequest,
    coverage: Option<Coverage>,
    inputs: &Inputs,
) -> anyhow::Result<Vec<String>> {
    let land = landscape_figure(p, f, req)?;
    let (coverage_svgs, coverage_html) = coverage_figures(&coverage_of(p, f, req, coverage));
    crate::files::prepare_dir(dir, "report directory")?;
    let d = derive(p, f);
    let mut figures = vec![
        (
            "joints_gp12_1.svg",
            "GP12_1 joint angles with limits".to_string(),
            joints_figure(&d, p, f, 0)?,
        ),
        (
            "joints_gp12_2.svg",
            "GP12_2 joint angles with limits".into(),
            joints_figure(&d, p, f, 1)?,
        ),
        (
            "joint_speeds.svg",
            "Joint speeds |q̇| of both robots with their limits".into(),
            speeds_figure(&d, p, f)?,
        ),
        ("reach.svg", "Reach margins".into(), reach_figure(&d, f)?),
        (
            "manipulability.svg",
            "Manipulability μ1..μ3".into(),
            mu_figure(&d)?,
        ),
        (
            "validation.svg",
            "Validation errors per leg".into(),
            validation_figure(p)?,
        ),
        (
            "top_view.svg",
            "Top view with EE paths".into(),
            top_view(&d, f)?,
        ),
    ];
    figures.extend(coverage_svgs);
    let mut data_files = Vec::new();
    let mut zoom_svg = None;
    let landscape_html = match &land {
        LandscapeFigure::Drawn(l) => {
            figures.push((
                "landscape.svg",
                format!(
                    "Cost/constraint landscape over (x1, x3), leg {} (piece {})",
                    l.id, l.label
                ),
                landscape_svg::svg(l),
            ));
            data_files.push(("landscape.csv", landscape::csv(l)));
            data_files.push(("landscape.json", landscape::summary_json(l)?));
            let mut html = format!("<p>{}</p>", esc(&l.caption()));
            if let Some(z) = &l.zoom {
                data_files.push(("landscape_zoom.csv", landscape::csv(z)));
                let _ = write!(
                    html,
                    "<p><a href=\"landscape_zoom.svg\"><img src=\"landscape_zoom.svg\" \
                     alt=\"landscape near the optimum\"></a></p><p>{}</p>",
                    esc(&z.caption())
                );
                zoom_svg = Some(landscape_svg::svg(z));
            }
            html.push_str(
                "<p>Grid values: <a href=\"landscape.csv\">landscape.csv</a>, \
                 <a href=\"landscape_zoom.csv\">landscape_zoom.csv</a>; summary: \
                 <a href=\"landscape.json\">landscape.json</a>.</p>\n",
            );
            html
        }
        LandscapeFigure::Skipped(why) => format!(
            "<h2>Cost/constraint landscape</h2><p>Not drawn: {}</p>\n",
            esc(why)
        ),
    };
    let mut html = String::from("<!doctype html><html><head><meta charset=\"utf-8\"><title>raffaello-map report</title></head><body><h1>raffaello-map report</h1>\n");
    html.push_str(&coverage_html);
    html.push_str(&leg_table(p));
    let mut names = Vec::new();
    for (name, title, svg) in figures {
        crate::files::write(&dir.join(name), svg.as_bytes(), inputs)?;
        let _ = writeln!(
            html,
            "<h2>{}</h2><p><a href=\"{name}\"><img src=\"{name}\" alt=\"{}\"></a></p>",
            esc(&title),
            esc(&title)
        );
        if name == "landscape.svg" {
            html.push_str(&landscape_html);
        }
        names.push(name.to_string());
    }
    if matches!(land, LandscapeFigure::Skipped(_)) {
        html.push_str(&landscape_html);
    }
    if let Some(svg) = zoom_svg {
        // Shown in index.html with the landscape above.
        crate::files::write(&dir.join("landscape_zoom.svg"), svg.as_bytes(), inputs)?;
        names.push("landscape_zoom.svg".into());
    }
    for (name, text) in data_files {
        crate::files::write(&dir.join(name), text.as_bytes(), inputs)?;
        names.push(name.to_string());
    }
    html.push_str("</body></html>\n");
    crate::files::write(&dir.join("index.html"), html.as_bytes(), inputs)?;
    names.push("index.html".into());
    Ok(names)
}

/// Report for an in-memory map run (`map --report DIR`): the landscape of the first leg on
/// the default grid, of the piece the run solved (nothing is read again or re-solved). No
/// file written replaces one of `inputs`.
pub(crate) fn write_report(
    dir: &Path,
    bytes: &[u8],
    run: &MapRun,
    inputs: &Inputs,
) -> anyhow::Result<Vec<String>> {
    let p = plan::read(bytes)?;
    let req = LandscapeRequest {
        pieces: Some(landscape::pieces_of(run)),
        ..LandscapeRequest::default()
    };
    write_plan_report(
        dir,
        &p,
        &run.facility,
        &req,
        Some(Coverage::of_run(run)),
        inputs,
    )
}

/// Run the command.
pub(crate) fn run(args: &ReportArgs) -> anyhow::Result<Outcome> {
    let mut phases = crate::Phases::start();
    crate::files::check_dir(&args.out, "--out")?;
    let mut inputs = Inputs::default();
    let (p, f, pieces, coverage) = match &args.plan {
        Some(path) => {
            let input = crate::files::read_input(path, "--plan")?;
            inputs.0.push(input.id.clone());
            let p =
                plan::read(&input.bytes).with_context(|| format!("cannot read {}", input.name))?;
            let f = match &args.facility {
                Some(fp) => load_facility_into(Some(fp), &mut Vec::new(), &mut inputs)?,
                None => Facility::from_toml_str(
                    &p.facility_toml,
                    &format!("{} (facility metadata)", path.display()),
                )?,
            };
            (p, f, None, None)
        }
        None => {
            // The embedded mission in the facility given (or the embedded one), mapped with the
            // library as `map` would.
            let cfg = crate::config::MapConfig::from_args(&crate::cli::MapArgs {
                input: crate::cli::InputArgs {
                    facility: args.facility.clone(),
                    ..Default::default()
                },
                ..Default::default()
            })?;
            let run = crate::run::map_with_progress(&cfg, false)?;
            let (bytes, _) = plan::encode(&run.plan)?;
            let pieces = landscape::pieces_of(&run);
            let coverage = Coverage::of_run(&run);
            (
                plan::read(&bytes)?,
                run.facility,
                Some(pieces),
                Some(coverage),
            )
        }
    };
    phases.done(if args.plan.is_some() { "read" } else { "map" });
    let req = LandscapeRequest {
        leg: args.landscape_leg,
        grid: args.grid,
        plan_dir: args
            .plan
            .as_deref()
            .and_then(Path::parent)
            .map(Path::to_path_buf),
        pieces,
    };
    let names = write_plan_report(&args.out, &p, &f, &req, coverage, &inputs)?;
    phases.done("report");
    if !args.quiet {
        for n in names {
            crate::outln!("{}", args.out.join(n).display())?;
        }
    }
    Ok(Outcome::Success)
}
