//! `raffaello-map report` / `map --report DIR`: SVG figures in the manner of the thesis'
//! chapter 3, computed from a plan (joint angles with limits, reach margins, manipulability
//! μ1..μ3, per-leg validation errors, a top view of the room with both EE paths, the
//! cost/constraint landscape of one leg over (x₁, x₃) — see [`landscape`]), the coverage of the
//! mission by the hosting envelope and the plan (a timeline and a range × phase-angle scatter,
//! see [`coverage`] and [`coverage_svg`]) and an `index.html` linking them with the coverage
//! counts and the per-leg table. The SVG is written directly (no fonts or system
//! libraries needed).

use crate::cli::ReportArgs;
use crate::config::load_facility_into;
use crate::files::Inputs;
use crate::Outcome;
use anyhow::Context;
use gp12_kin::{fk, ik, jacobian, manipulability, IkRequest};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::plan::{self, Plan};
use raffaello_mapper::run::MapRun;
use raffaello_mapper::validation::ValidationReport;
use std::fmt::Write as _;
use std::path::Path;

mod coverage;
mod coverage_svg;
mod landscape;
mod landscape_svg;

pub(crate) use coverage::Coverage;

pub(crate) use landscape::Request as LandscapeRequest;

const W: f64 = 640.0;
const H: f64 = 260.0;
const COLORS: [&str; 6] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
];

struct Series<'a> {
    name: &'a str,
    color: &'a str,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A line plot panel at (ox, oy) of size W×H.
fn panel(
    svg: &mut String,
    ox: f64,
    oy: f64,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series<'_>],
) {
    let (ml, mr, mt, mb) = (60.0, 10.0, 22.0, 36.0);
    let pts = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    if y1 - y0 < 1e-12 {
        y0 -= 0.5;
        y1 += 0.5;
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let sx = |x: f64| ox + ml + (x - x0) / (x1 - x0) * (W - ml - mr);
    let sy = |y: f64| oy + mt + (y1 - y) / (y1 - y0) * (H - mt - mb);
    let _ = write!(
        svg,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="white" stroke="#444"/>"##,
        ox + ml,
        oy + mt,
        W - ml - mr,
        H - mt - mb
    );
    let _ = write!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-size="13" text-anchor="middle">{}</text>"#,
        ox + W / 2.0,
        oy + 15.0,
        esc(title)
    );
    let _ = write!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"#,
        ox + ml + (W - ml - mr) / 2.0,
        oy + H - 4.0,
        esc(xlabel)
    );
    let _ = write!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">{}</text>"#,
        ox + 12.0,
        oy + H / 2.0,
        ox + 12.0,
        oy + H / 2.0,
        esc(ylabel)
    );
    for k in 0..=4 {
        let fx = x0 + (x1 - x0) * k as f64 / 4.0;
        let fy = y0 + (y1 - y0) * k as f64 / 4.0;
        let _ = write!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" font-size="10" text-anchor="middle">{}</text>"#,
            sx(fx),
            oy + H - mb + 13.0,
            fmt_num(fx)
        );
        let _ = write!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" font-size="10" text-anchor="end">{}</text>"#,
            ox + ml - 4.0,
            sy(fy) + 3.0,
            fmt_num(fy)
        );
        let _ = write!(
            svg,
            r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#ddd"/>"##,
            ox + ml,
            sy(fy),
            ox + W - mr,
            sy(fy)
        );
    }
    for (i, s) in series.iter().enumerate() {
        let mut d = String::new();
        let mut pen = false;
        for &(x, y) in &s.points {
            if !(x.is_finite() && y.is_finite()) {
                pen = false;
                continue;
            }
            let _ = write!(
                d,
                "{}{:.1},{:.1} ",
                if pen { "L" } else { "M" },
                sx(x),
                sy(y)
            );
            pen = true;
        }
        let _ = write!(
            svg,
            r#"<path d="{d}" fill="none" stroke="{}" stroke-width="1.2"{}/>"#,
            s.color,
            if s.dashed {
                r#" stroke-dasharray="5,3""#
            } else {
                ""
            }
        );
        if !s.name.is_empty() {
            let _ = write!(
                svg,
                r#"<text x="{:.1}" y="{:.1}" font-size="10" fill="{}">{}</text>"#,
                ox + ml + 6.0 + 90.0 * i as f64,
                oy + mt + 12.0,
                s.color,
                esc(s.name)
            );
        }
    }
}

fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-2 {
        format!("{v:.1e}")
    } else {
        format!("{v:.2}")
    }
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
    reach: [Vec<f64>; 2],
    mu_lin: [Vec<[f64; 3]>; 2],
    ee_xy: [Vec<(f64, f64)>; 2],
}

#[allow(clippy::needless_range_loop)] // r indexes several per-robot arrays
fn derive(p: &Plan, f: &Facility) -> Derived {
    let mut d = Derived {
        t: Vec::new(),
        q: [Vec::new(), Vec::new()],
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
            d.reach[r].push(f64::NAN);
            d.ee_xy[r].push((f64::NAN, f64::NAN));
            d.mu_lin[r].push([f64::NAN; 3]);
        }
    }
    d
}

fn joints_figure(d: &Derived, f: &Facility, r: usize) -> String {
    let lim = f.robots[r].limits();
    let mut body = String::new();
    for k in 0..6 {
        let pts: Vec<(f64, f64)> =
            d.t.iter()
                .zip(&d.q[r])
                .map(|(&t, q)| (t, q[k].to_degrees()))
                .collect();
        let (t0, t1) = (
            d.t.iter().cloned().fold(f64::INFINITY, f64::min),
            d.t.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        );
        let lo = lim.lower[k].to_degrees();
        let hi = lim.upper[k].to_degrees();
        let series = [
            Series {
                name: "θ",
                color: COLORS[0],
                dashed: false,
                points: pts,
            },
            Series {
                name: "limits",
                color: "#d62728",
                dashed: true,
                points: vec![(t0, lo), (t1, lo)],
            },
            Series {
                name: "",
                color: "#d62728",
                dashed: true,
                points: vec![(t0, hi), (t1, hi)],
            },
        ];
        let title = format!("GP12_{} θ{} ({})", r + 1, k + 1, gp12_kin::JOINT_NAMES[k]);
        panel(
            &mut body,
            (k % 2) as f64 * W,
            (k / 2) as f64 * H,
            &title,
            "plan time [s]",
            "[deg]",
            &series,
        );
    }
    svg_doc(2.0 * W, 3.0 * H, &body)
}

fn reach_figure(d: &Derived, f: &Facility) -> String {
    let mut body = String::new();
    let series: Vec<Series<'_>> = (0..2)
        .map(|r| Series {
            name: if r == 0 { "GP12_1" } else { "GP12_2" },
            color: COLORS[r],
            dashed: false,
            points: d.t.iter().zip(&d.reach[r]).map(|(&t, &m)| (t, m)).collect(),
        })
        .chain(std::iter::once(Series {
            name: "−δ_distance",
            color: "#d62728",
            dashed: true,
            points: {
                let t0 = d.t.iter().cloned().fold(f64::INFINITY, f64::min);
                let t1 = d.t.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                vec![(t0, -f.margins.distance_m), (t1, -f.margins.distance_m)]
            },
        }))
        .collect();
    panel(
        &mut body,
        0.0,
        0.0,
        "Reach margin (< 0 reachable)",
        "plan time [s]",
        "[m]",
        &series,
    );
    svg_doc(W, H, &body)
}

fn mu_figure(d: &Derived) -> String {
    let mut body = String::new();
    for r in 0..2 {
        let series: Vec<Series<'_>> = (0..3)
            .map(|k| Series {
                name: ["μ1", "μ2", "μ3"][k],
                color: COLORS[k],
                dashed: false,
                points: d
                    .t
                    .iter()
                    .zip(&d.mu_lin[r])
                    .map(|(&t, m)| (t, m[k]))
                    .collect(),
            })
            .collect();
        panel(
            &mut body,
            0.0,
            r as f64 * H,
            &format!("GP12_{}: manipulability of A_v", r + 1),
            "plan time [s]",
            "",
            &series,
        );
    }
    svg_doc(W, 2.0 * H, &body)
}

fn validation_figure(p: &Plan) -> String {
    type Pick = fn(&ValidationReport) -> f64;
    let keys: [(Pick, &str); 6] = [
        (|v| v.target_frame.position_abs_m, "ᵀr_C [m]"),
        (|v| v.target_frame.velocity_abs_m_s, "ᵀv_C [m/s]"),
        (|v| v.target_frame.camera_attitude_rad, "R_T/C [rad]"),
        (|v| v.target_frame.sun_rad, "Sun [rad]"),
        (|v| v.camera.max_px, "camera [px]"),
        (|v| v.inertial_frame.position_abs_m, "ᴺr_C [m]"),
    ];
    let mut body = String::new();
    let series: Vec<Series<'_>> = keys
        .iter()
        .enumerate()
        .map(|(i, (k, name))| Series {
            name,
            color: COLORS[i],
            dashed: false,
            points: p
                .legs
                .iter()
                .map(|l| {
                    let v = l.validation.as_ref().map_or(f64::NAN, |v| k(&v.report));
                    (l.record.summary.id as f64, v.max(1e-18).log10())
                })
                .collect(),
        })
        .collect();
    panel(
        &mut body,
        0.0,
        0.0,
        "Validation: largest error per leg (log10)",
        "leg",
        "log10(error)",
        &series,
    );
    svg_doc(W, H, &body)
}

fn top_view(d: &Derived, f: &Facility) -> String {
    let r = &f.room;
    let series = vec![
        Series {
            name: "room",
            color: "#444",
            dashed: false,
            points: vec![
                (r.east_x, r.north_y),
                (r.west_x, r.north_y),
                (r.west_x, r.south_y),
                (r.east_x, r.south_y),
                (r.east_x, r.north_y),
            ],
        },
        Series {
            name: "GP12_1 EE",
            color: COLORS[0],
            dashed: false,
            points: d.ee_xy[0].clone(),
        },
        Series {
            name: "GP12_2 EE",
            color: COLORS[1],
            dashed: false,
            points: d.ee_xy[1].clone(),
        },
        Series {
            name: "lamp beam",
            color: "#e6b800",
            dashed: true,
            points: {
                let p = f.lamp.position();
                let e = p + f.lamp.beam().into_inner() * f.target_range.max_distance_m;
                vec![(p.x, p.y), (e.x, e.y)]
            },
        },
        Series {
            name: "bases",
            color: "#000",
            dashed: false,
            points: {
                let a = f.robots[0].t_g_b().translation;
                let b = f.robots[1].t_g_b().translation;
                vec![(a.x, a.y), (b.x, b.y)]
            },
        },
    ];
    let mut body = String::new();
    panel(
        &mut body,
        0.0,
        0.0,
        "Top view of the room ({G}): EE paths",
        "x [m]",
        "y [m]",
        &series,
    );
    svg_doc(W, H, &body)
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
            joints_figure(&d, f, 0),
        ),
        (
            "joints_gp12_2.svg",
            "GP12_2 joint angles with limits".into(),
            joints_figure(&d, f, 1),
        ),
        ("reach.svg", "Reach margins".into(), reach_figure(&d, f)),
        (
            "manipulability.svg",
            "Manipulability μ1..μ3".into(),
            mu_figure(&d),
        ),
        (
            "validation.svg",
            "Validation errors per leg".into(),
            validation_figure(p),
        ),
        (
            "top_view.svg",
            "Top view with EE paths".into(),
            top_view(&d, f),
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
