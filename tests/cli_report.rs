//! `report` / `map --report`: the cost/constraint landscape figures over (x₁, x₃) — the whole
//! domain and the zoom around the optimum —, their data files and options.
//!
//! Runs are kept short: the embedded mission is exported as CSV and cut to its first 300
//! samples (one northern leg, 7.5 min of facility time, solved in about a second), and the
//! report grids are small.

use crate::util::{run_in, Run};
use std::f64::consts::TAU;
use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;

/// Samples of the short mission.
const SHORT_SAMPLES: usize = 300;
/// The grid of most tests.
const GRID: &str = "36x21";
/// Brute force vs SQP: a feasible grid node may undercut the optimum's cost by at most this
/// fraction (the SQP's KKT tolerance leaves the optimum slightly off the true minimum).
const REL_TOL: f64 = 1e-4;

/// Write the first `SHORT_SAMPLES` samples of the exported mission CSV to `dir/short.csv`.
fn short_mission(dir: &Path) {
    let r = run_in(dir, &["export-mission", "--out", "m"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(dir.join("m/itokawa.csv")).unwrap();
    let mut out = String::new();
    let mut data = 0;
    let mut header_seen = false;
    for line in text.lines() {
        if line.starts_with('#') || !header_seen {
            header_seen |= !line.starts_with('#');
        } else if data == SHORT_SAMPLES {
            break;
        } else {
            data += 1;
        }
        out.push_str(line);
        out.push('\n');
    }
    assert_eq!(data, SHORT_SAMPLES);
    std::fs::write(dir.join("short.csv"), out).unwrap();
}

/// The short mission mapped once, and its report on `GRID`: (dir, `map --json` output).
fn fixture() -> &'static (tempfile::TempDir, serde_json::Value) {
    static F: OnceLock<(tempfile::TempDir, serde_json::Value)> = OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        short_mission(d);
        let r = run_in(
            d,
            &["map", "--csv", "short.csv", "--out", "p.mcap", "--json"],
            "",
        );
        assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
        let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        let r = run_in(
            d,
            &["report", "--plan", "p.mcap", "--out", "rep", "--grid", GRID],
            "",
        );
        assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
        assert!(r.stdout.contains("landscape.svg"), "{}", r.stdout);
        (dir, v)
    })
}

fn attr(n: &roxmltree::Node<'_, '_>, name: &str) -> f64 {
    n.attribute(name)
        .unwrap_or_else(|| panic!("<{}> lacks {name}", n.tag_name().name()))
        .parse()
        .unwrap_or_else(|_| panic!("{name} is not a number"))
}

/// The reported x of plan leg 0 from `map --json`, x₁ wrapped into [0, 2π).
fn reported_x(v: &serde_json::Value) -> [f64; 3] {
    let leg = &v["legs"][0];
    assert_eq!(leg["status"], "converged");
    let x: Vec<f64> = leg["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .collect();
    [x[0].rem_euclid(TAU), x[1], x[2]]
}

/// Parse `file` (well-formed XML, an `<svg>`) and check its optimum marker against `x`: the
/// marker's data attributes, and its pixel position mapped back through the plot area's data
/// range. Returns the plot area's `[x1_min, x1_max, x3_min, x3_max]`.
fn check_figure(file: &Path, x: [f64; 3], title: &str) -> [f64; 4] {
    let text = std::fs::read_to_string(file).unwrap();
    assert!(text.len() < 1_000_000, "{} bytes", text.len());
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{} is not well-formed XML: {e}", file.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(text.contains(title), "the title names the leg: {title}");
    let by_id = |id: &str| {
        doc.descendants()
            .find(|n| n.attribute("id") == Some(id))
            .unwrap_or_else(|| panic!("no element #{id} in {}", file.display()))
    };
    let area = by_id("plot-area");
    let (ax, ay, aw, ah) = (
        attr(&area, "x"),
        attr(&area, "y"),
        attr(&area, "width"),
        attr(&area, "height"),
    );
    let (x1_min, x1_max) = (attr(&area, "data-x1-min"), attr(&area, "data-x1-max"));
    let (x3_min, x3_max) = (attr(&area, "data-x3-min"), attr(&area, "data-x3-max"));
    let opt = by_id("optimum");
    // The marker's x1 may be unwrapped by whole turns (zoom window).
    let dx1 = attr(&opt, "data-x1") - x[0];
    let turns = (dx1 / TAU).round();
    assert!((dx1 - turns * TAU).abs() < 1e-9, "x1 off by {dx1}");
    assert!((attr(&opt, "data-x2") - x[1]).abs() < 1e-12, "{x:?}");
    assert!((attr(&opt, "data-x3") - x[2]).abs() < 1e-9, "{x:?}");
    let want_x1 = x[0] + turns * TAU;
    assert!((x1_min..=x1_max).contains(&want_x1) && (x3_min..=x3_max).contains(&x[2]));
    let c = opt
        .descendants()
        .find(|n| n.has_tag_name("circle"))
        .expect("the optimum marker has a centre circle");
    let px_x1 = x1_min + (attr(&c, "cx") - ax) / aw * (x1_max - x1_min);
    let px_x3 = x3_max - (attr(&c, "cy") - ay) / ah * (x3_max - x3_min);
    // Pixel coordinates are written with 2 decimals: within 0.01 px.
    assert!(
        (px_x1 - want_x1).abs() < 0.01 / aw * (x1_max - x1_min),
        "{px_x1} vs {want_x1}"
    );
    assert!(
        (px_x3 - x[2]).abs() < 0.01 / ah * (x3_max - x3_min),
        "{px_x3} vs {}",
        x[2]
    );
    // The rest of the figure.
    assert!(doc
        .descendants()
        .any(|n| n.attribute("id") == Some("initial-guess-0")));
    let boundary = by_id("feasibility-boundary");
    assert!(boundary.attribute("d").is_some_and(|d| d.len() > 20));
    assert!(by_id("colour-bar").children().count() > 10);
    assert!(text.contains("url(#hatch)"), "infeasible cells are hatched");
    [x1_min, x1_max, x3_min, x3_max]
}

#[test]
fn landscape_svgs_are_well_formed_and_mark_the_reported_optimum() {
    let (dir, v) = fixture();
    let rep = dir.path().join("rep");
    let x = reported_x(v);
    let full = check_figure(
        &rep.join("landscape.svg"),
        x,
        "Cost/constraint landscape, leg 0 (piece 0, North)",
    );
    assert_eq!(full, [0.0, TAU, 0.2, 1.0]);
    let zoom = check_figure(
        &rep.join("landscape_zoom.svg"),
        x,
        "Cost/constraint landscape near the optimum, leg 0 (piece 0, North)",
    );
    assert!(zoom[1] - zoom[0] < full[1] - full[0] && zoom[3] - zoom[2] <= full[3] - full[2]);
    // Linked from index.html with their captions.
    let html = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(html.contains("<img src=\"landscape.svg\""), "{html}");
    assert!(html.contains("<img src=\"landscape_zoom.svg\""), "{html}");
    assert!(html.contains("samples the SQP solved on"), "{html}");
    assert!(html.contains("landscape.csv"), "{html}");
}

/// (x1, x3, cost, max_g) rows of a landscape CSV.
fn grid_rows(file: &Path) -> Vec<[f64; 4]> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("x1_rad,x3,cost,max_constraint,feasible,binding")
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 6, "{l}");
            let n = |i: usize| f[i].parse::<f64>().unwrap();
            let row = [n(0), n(1), n(2), n(3)];
            assert_eq!(f[4] == "1", row[3] <= 0.0, "{l}");
            row
        })
        .collect()
}

/// The lowest cost of a feasible row.
fn best_feasible(rows: &[[f64; 4]]) -> f64 {
    rows.iter()
        .filter(|r| r[3] <= 0.0)
        .map(|r| r[2])
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn brute_force_grids_never_beat_the_sqp_optimum() {
    let (dir, v) = fixture();
    let rep = dir.path().join("rep");
    let rows = grid_rows(&rep.join("landscape.csv"));
    assert_eq!(rows.len(), 36 * 21);
    // x1 periodic: 36 nodes from 0 in steps of 2π/36; x3: 21 nodes, both bounds included.
    assert_eq!(rows[0][0], 0.0);
    assert!((rows[35][0] - 35.0 * TAU / 36.0).abs() < 1e-12);
    assert_eq!(rows[0][1], 0.2);
    assert!((rows[rows.len() - 1][1] - 1.0).abs() < 1e-12);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("landscape.json")).unwrap())
            .unwrap();
    let x = reported_x(v);
    for (k, want) in x.iter().enumerate() {
        assert!((s["x"][k].as_f64().unwrap() - want).abs() < 1e-9);
    }
    let f_opt = s["cost_at_x"].as_f64().unwrap();
    assert!(s["max_constraint_at_x"].as_f64().unwrap() <= 0.0);
    // On the solver's (downsampled) samples the cost is close to the plan's full-resolution
    // cost, and equal when every sample was used.
    let recorded = v["legs"][0]["cost"].as_f64().unwrap();
    assert_eq!(s["recorded_cost"].as_f64().unwrap(), recorded);
    assert!(
        (f_opt - recorded).abs() < 0.01 * recorded,
        "{f_opt} vs {recorded}"
    );
    if s["samples_used"] == s["samples_total"] {
        assert!((f_opt - recorded).abs() < 1e-9 * recorded);
    }
    // Brute force vs SQP on the whole domain.
    let feasible = rows.iter().filter(|r| r[3] <= 0.0).count();
    assert!(feasible > 0, "no feasible node on the {GRID} grid");
    assert!(
        feasible < rows.len(),
        "the landscape has an infeasible part"
    );
    let best = best_feasible(&rows);
    assert!(
        best >= f_opt - REL_TOL * f_opt.abs(),
        "grid node cost {best} < SQP optimum {f_opt}"
    );
    assert_eq!(s["best_feasible"]["cost"].as_f64().unwrap(), best);
    assert_eq!(s["feasible_cells"].as_u64().unwrap() as usize, feasible);
    // The refined grid around the optimum: a sharper check, and it resolves the feasible
    // region next to the optimum with more nodes than the whole coarse grid has, the best of
    // them close to the optimum's cost. (Its nodes are not the coarse grid's: a coarse node
    // inside the window can fall between zoom nodes on a thin feasible wedge and cost less
    // than every zoom node, so the zoom's best is not compared with the coarse best.)
    let zoom = grid_rows(&rep.join("landscape_zoom.csv"));
    assert_eq!(zoom.len(), 36 * 21);
    let zbest = best_feasible(&zoom);
    assert!(zbest.is_finite(), "no feasible node in the zoom window");
    assert!(
        zbest >= f_opt - REL_TOL * f_opt.abs(),
        "zoom node cost {zbest} < SQP optimum {f_opt}"
    );
    let zoom_feasible = zoom.iter().filter(|r| r[3] <= 0.0).count();
    assert!(
        zoom_feasible > feasible,
        "{zoom_feasible} feasible zoom nodes, {feasible} coarse"
    );
    assert!(
        zbest - f_opt <= 5e-3 * f_opt.abs(),
        "zoom best {zbest}, optimum {f_opt}"
    );
    assert_eq!(s["zoom"]["best_feasible"]["cost"].as_f64().unwrap(), zbest);
}

fn run_with_threads(dir: &Path, threads: &str, out: &str) -> Run {
    let o = Command::new(env!("CARGO_BIN_EXE_raffaello-map"))
        .args(["report", "--plan", "p.mcap", "--out", out, "--grid", "24x9"])
        .args(["--landscape-leg", "0", "--quiet"])
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(dir)
        .output()
        .unwrap();
    Run {
        code: o.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

#[test]
fn landscape_is_identical_for_any_thread_count() {
    let (dir, _) = fixture();
    let d = dir.path();
    for (t, out) in [("1", "t1"), ("3", "t3")] {
        let r = run_with_threads(d, t, out);
        assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
        assert!(r.stdout.is_empty(), "--quiet printed {}", r.stdout);
    }
    for f in [
        "landscape.svg",
        "landscape.csv",
        "landscape.json",
        "landscape_zoom.svg",
        "landscape_zoom.csv",
    ] {
        let a = std::fs::read(d.join("t1").join(f)).unwrap();
        let b = std::fs::read(d.join("t3").join(f)).unwrap();
        assert!(a == b, "{f} differs between 1 and 3 threads");
    }
}

#[test]
fn bad_landscape_options_exit_2_and_write_nothing() {
    let (dir, _) = fixture();
    let d = dir.path();
    let r = run_in(
        d,
        &[
            "report",
            "--plan",
            "p.mcap",
            "--out",
            "bad",
            "--landscape-leg",
            "7",
        ],
        "",
    );
    assert_eq!(r.code, 2, "{}\n{}", r.stdout, r.stderr);
    assert!(
        r.stderr
            .contains("--landscape-leg 7: the plan has no leg 7; its legs are 0 (piece 0)"),
        "{}",
        r.stderr
    );
    assert!(!d.join("bad").exists(), "a failed report wrote files");
    for grid in ["2x10", "10x200", "axb", "10x"] {
        let r = run_in(
            d,
            &["report", "--plan", "p.mcap", "--out", "bad", "--grid", grid],
            "",
        );
        assert_eq!(r.code, 2, "--grid {grid}: {}\n{}", r.stdout, r.stderr);
        assert!(r.stderr.contains("--grid"), "{}", r.stderr);
        assert!(!d.join("bad").exists());
    }
}

#[test]
fn plan_away_from_its_inputs() {
    // The leg is rebuilt from the recorded inputs; a plan moved away from its CSV still gets
    // every other figure (default leg: the landscape is left out, saying why), and an
    // explicitly requested landscape is an error.
    let (dir, _) = fixture();
    let away = tempfile::tempdir().unwrap();
    let a = away.path();
    std::fs::copy(dir.path().join("p.mcap"), a.join("p.mcap")).unwrap();
    let r = run_in(
        a,
        &["report", "--plan", "p.mcap", "--out", "rep", "--quiet"],
        "",
    );
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stderr.contains("short.csv"), "{}", r.stderr);
    assert!(a.join("rep/reach.svg").exists());
    assert!(!a.join("rep/landscape.svg").exists());
    assert!(!a.join("rep/landscape_zoom.svg").exists());
    let html = std::fs::read_to_string(a.join("rep/index.html")).unwrap();
    assert!(html.contains("Not drawn: "), "{html}");
    let explicit = [
        "report",
        "--plan",
        "p.mcap",
        "--landscape-leg",
        "0",
        "--out",
    ];
    let r = run_in(a, &[&explicit[..], &["rep2"]].concat(), "");
    assert_eq!(r.code, 2, "{}\n{}", r.stdout, r.stderr);
    assert!(
        r.stderr.contains("cannot re-read the csv input"),
        "{}",
        r.stderr
    );
    assert!(!a.join("rep2").exists());
    // A changed input is caught by its recorded hash.
    let mut csv = std::fs::read_to_string(dir.path().join("short.csv")).unwrap();
    csv.push_str("# appended\n");
    std::fs::write(a.join("short.csv"), csv).unwrap();
    let r = run_in(a, &[&explicit[..], &["rep3"]].concat(), "");
    assert_eq!(r.code, 2, "{}\n{}", r.stdout, r.stderr);
    assert!(
        r.stderr.contains("changed since the plan was written"),
        "{}",
        r.stderr
    );
    assert!(!a.join("rep3").exists());
}

#[test]
fn map_report_draws_the_landscape_of_the_first_leg() {
    let (dir, v) = fixture();
    let d = dir.path();
    let r = run_in(
        d,
        &[
            "map",
            "--csv",
            "short.csv",
            "--out",
            "q.mcap",
            "--report",
            "mrep",
            "--quiet",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    let x = reported_x(v);
    check_figure(&d.join("mrep/landscape.svg"), x, "leg 0 (piece 0, North)");
    check_figure(
        &d.join("mrep/landscape_zoom.svg"),
        x,
        "leg 0 (piece 0, North)",
    );
    // The default grid is 72 × 41.
    assert_eq!(grid_rows(&d.join("mrep/landscape.csv")).len(), 72 * 41);
    assert_eq!(grid_rows(&d.join("mrep/landscape_zoom.csv")).len(), 72 * 41);
}

/// Per `data-class`, the sample counts of a coverage figure's legend.
fn legend_counts(doc: &roxmltree::Document<'_>) -> std::collections::BTreeMap<String, usize> {
    doc.descendants()
        .filter(|n| n.attribute("class") == Some("legend-entry"))
        .map(|n| {
            let class = n.attribute("data-class").unwrap().to_string();
            (class, n.attribute("data-count").unwrap().parse().unwrap())
        })
        .collect()
}

/// The coverage figures in `rep` agree with `map --json`'s coverage `v` and with each other:
/// the legend counts every mission sample, mapped and hostable as the run counts them.
fn check_coverage_figures(rep: &Path, v: &serde_json::Value) {
    let cov = &v["coverage"];
    let n = cov["mission_samples"].as_u64().unwrap() as usize;
    let h = cov["hostable"].as_u64().unwrap() as usize;
    let m = cov["mapped"].as_u64().unwrap() as usize;
    assert!(m > 0 && m <= h && h <= n, "{cov}");
    let mut legends = Vec::new();
    for name in ["coverage_timeline.svg", "coverage_scatter.svg"] {
        let text = std::fs::read_to_string(rep.join(name)).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let counts = legend_counts(&doc);
        assert_eq!(counts.values().sum::<usize>(), n, "{name}: {counts:?}");
        assert_eq!(counts.get("mapped").copied().unwrap_or(0), m, "{name}");
        let hostable = counts.get("hostable").copied().unwrap_or(0);
        assert_eq!(m + hostable, h, "{name}: mapped ⊆ hostable");
        for class in counts.keys() {
            assert!(
                ["mapped", "hostable"].contains(&class.as_str())
                    || class.starts_with("unhostable-"),
                "{class}"
            );
        }
        if name == "coverage_timeline.svg" {
            let mut bands = std::collections::BTreeMap::<String, usize>::new();
            let g = doc
                .descendants()
                .find(|n| n.attribute("id") == Some("bands"))
                .unwrap();
            for r in g.children().filter(|c| c.has_tag_name("rect")) {
                let k = r.attribute("data-class").unwrap().to_string();
                *bands.entry(k).or_insert(0) += r
                    .attribute("data-samples")
                    .unwrap()
                    .parse::<usize>()
                    .unwrap();
            }
            assert_eq!(bands, counts, "timeline bands");
        }
        legends.push(counts);
    }
    assert_eq!(legends[0], legends[1]);
    let html = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(
        html.contains(&format!("Coverage: {n} mission samples, {h} hostable")),
        "{html}"
    );
    assert!(html.contains("coverage_timeline.svg") && html.contains("coverage_scatter.svg"));
}

#[test]
fn coverage_figures_count_what_map_counts() {
    // From the plan file (envelope rebuilt from the recorded CSV) and from the run itself.
    let (dir, v) = fixture();
    let d = dir.path();
    check_coverage_figures(&d.join("rep"), v);
    let r = run_in(
        d,
        &[
            "map",
            "--csv",
            "short.csv",
            "--out",
            "c.mcap",
            "--report",
            "crep",
            "--json",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    let w: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(w["coverage"], v["coverage"]);
    check_coverage_figures(&d.join("crep"), &w);
    for name in ["coverage_timeline.svg", "coverage_scatter.svg"] {
        let a = std::fs::read(d.join("rep").join(name)).unwrap();
        assert_eq!(
            a,
            std::fs::read(d.join("crep").join(name)).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn coverage_figures_are_left_out_with_a_reason_away_from_the_inputs() {
    let (dir, _) = fixture();
    let away = tempfile::tempdir().unwrap();
    let a = away.path();
    std::fs::copy(dir.path().join("p.mcap"), a.join("p.mcap")).unwrap();
    let r = run_in(
        a,
        &["report", "--plan", "p.mcap", "--out", "rep", "--quiet"],
        "",
    );
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    assert!(a.join("rep/reach.svg").exists());
    assert!(!a.join("rep/coverage_timeline.svg").exists());
    assert!(!a.join("rep/coverage_scatter.svg").exists());
    let html = std::fs::read_to_string(a.join("rep/index.html")).unwrap();
    assert!(html.contains("Coverage figures not drawn: "), "{html}");
    assert!(html.contains("short.csv"), "{html}");
}

// ---------------------------------------------------------------------------------------
// Every figure, rendered and measured: usvg lays out its text with a vendored font (DejaVu
// Sans, tests/data/fonts), so the boxes below are those a renderer draws.

/// The figures every report writes (the coverage and landscape figures when their inputs
/// are at hand, as for the default plan).
const FIGURES: [&str; 11] = [
    "joints_gp12_1.svg",
    "joints_gp12_2.svg",
    "joint_speeds.svg",
    "reach.svg",
    "manipulability.svg",
    "validation.svg",
    "top_view.svg",
    "coverage_timeline.svg",
    "coverage_scatter.svg",
    "landscape.svg",
    "landscape_zoom.svg",
];

/// usvg's options with the vendored font as every generic family.
fn svg_options() -> &'static usvg::Options<'static> {
    static O: OnceLock<usvg::Options<'static>> = OnceLock::new();
    O.get_or_init(|| {
        let mut o = usvg::Options::default();
        let db = o.fontdb_mut();
        db.load_font_data(
            std::fs::read(
                Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fonts/DejaVuSans.ttf"),
            )
            .unwrap(),
        );
        db.set_sans_serif_family("DejaVu Sans");
        db.set_serif_family("DejaVu Sans");
        db.set_monospace_family("DejaVu Sans");
        o.font_family = "DejaVu Sans".into();
        o
    })
}

/// An axis-aligned box `[x0, y0, x1, y1]` in canvas pixels.
type Box2 = [f64; 4];

fn box_of(r: usvg::Rect) -> Box2 {
    [
        r.left() as f64,
        r.top() as f64,
        r.right() as f64,
        r.bottom() as f64,
    ]
}

/// `a` and `b` overlap by more than `tol` px in both directions.
fn overlap(a: Box2, b: Box2, tol: f64) -> bool {
    a[0] < b[2] - tol && b[0] < a[2] - tol && a[1] < b[3] - tol && b[1] < a[3] - tol
}

fn inside(a: Box2, outer: Box2, tol: f64) -> bool {
    a[0] >= outer[0] - tol
        && a[1] >= outer[1] - tol
        && a[2] <= outer[2] + tol
        && a[3] <= outer[3] + tol
}

/// A legend: its box, its background's box if it is boxed, its texts with their boxes.
type Legend = (Box2, Option<Box2>, Vec<(String, Box2)>);

/// A figure as laid out: canvas size, every text with its box, the plot areas
/// (`id="plot-area…"`) and legends (`id="legend…"`: its box, its background's box if it is
/// boxed, its texts).
#[derive(Default)]
struct Layout {
    size: (f64, f64),
    texts: Vec<(String, Box2)>,
    plot_areas: Vec<Box2>,
    legends: Vec<Legend>,
}

fn collect(g: &usvg::Group, texts: &mut Vec<(String, Box2)>, l: &mut Layout) {
    for n in g.children() {
        match n {
            usvg::Node::Text(t) => {
                let s: String = t.chunks().iter().map(|c| c.text()).collect();
                texts.push((s.trim().to_string(), box_of(t.abs_bounding_box())));
            }
            usvg::Node::Path(p) if p.id().starts_with("plot-area") => {
                l.plot_areas.push(box_of(p.abs_bounding_box().unwrap()));
            }
            usvg::Node::Group(c) if c.id().starts_with("legend") => {
                let mut own = Vec::new();
                collect(c, &mut own, l);
                // The report's boxed legends (`legend-N`): their first shape is the box.
                let background = c.children().iter().find_map(|n| match n {
                    usvg::Node::Path(p) if c.id().starts_with("legend-") => {
                        p.abs_bounding_box().map(box_of)
                    }
                    _ => None,
                });
                let whole = box_of(c.abs_bounding_box().unwrap());
                texts.extend(own.iter().cloned());
                l.legends.push((whole, background, own));
            }
            usvg::Node::Group(c) => collect(c, texts, l),
            _ => {}
        }
    }
}

fn layout(file: &Path) -> Layout {
    let text = std::fs::read_to_string(file).unwrap();
    roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{} is not well-formed XML: {e}", file.display()));
    let tree = usvg::Tree::from_str(&text, svg_options())
        .unwrap_or_else(|e| panic!("usvg cannot parse {}: {e}", file.display()));
    let mut l = Layout {
        size: (tree.size().width() as f64, tree.size().height() as f64),
        ..Layout::default()
    };
    let mut texts = Vec::new();
    collect(tree.root(), &mut texts, &mut l);
    l.texts = texts;
    l
}

/// A tick label's value: a number (typographic minus allowed, `1e−6` too), or a multiple of
/// π (`π/2`, `3π/2`, `2π`: the landscape's x₁ axis) in units of π; `None` for any other text.
fn tick_value(s: &str) -> Option<f64> {
    let s = s.replace('−', "-");
    match s.split_once('π') {
        Some((k, den)) => {
            let k = match k {
                "" => 1.0,
                "-" => -1.0,
                k => k.parse::<f64>().ok()?,
            };
            let den = match den {
                "" => 1.0,
                d => d.strip_prefix('/')?.parse::<f64>().ok()?,
            };
            Some(k / den)
        }
        None => s.parse::<f64>().ok(),
    }
}

/// Is `step` 1, 2 or 5 × 10ᵏ?
fn is_125(step: f64) -> bool {
    let k = step.log10().floor();
    let m = step / 10f64.powf(k);
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|c| (m - c).abs() < 1e-6 * c)
}

/// One axis' tick labels: (pixel position along the axis, value) sorted by position.
type Ticks = Vec<(f64, f64)>;

/// Split `labels` (sorted by position) into runs that grow along the axis (`rising`: values
/// increase with the position, as on an x axis; else they decrease, as on a y axis, whose
/// pixels grow downwards) and are equally spaced on the page and in value (a linear axis) or
/// in log value (a log axis). Neighbouring panels' axes end up in separate runs.
fn progressions(labels: &[(f64, f64)], rising: bool) -> Vec<Ticks> {
    let mut out: Vec<Ticks> = Vec::new();
    let mut cur: Ticks = Vec::new();
    let fits = |cur: &Ticks, next: (f64, f64)| {
        let n = cur.len();
        if n == 0 {
            return true;
        }
        let last = cur[n - 1];
        let grows = if rising {
            next.1 > last.1
        } else {
            next.1 < last.1
        };
        // Ticks of one axis are 5 to 250 px apart; farther apart is another panel's.
        if !grows || !(5.0..250.0).contains(&(next.0 - last.0)) {
            return false;
        }
        if n < 2 {
            return true;
        }
        let (a, b) = (cur[n - 2], cur[n - 1]);
        let dp = (b.0 - a.0, next.0 - b.0);
        if (dp.0 - dp.1).abs() > 2.0 {
            return false;
        }
        let lin = ((next.1 - b.1) - (b.1 - a.1)).abs() <= 1e-6 * (b.1 - a.1).abs();
        let log = a.1 > 0.0 && (next.1 / b.1 - b.1 / a.1).abs() < 1e-6 * (b.1 / a.1);
        lin || log
    };
    for &l in labels {
        if fits(&cur, l) {
            cur.push(l);
        } else {
            out.push(std::mem::take(&mut cur));
            cur.push(l);
        }
    }
    out.push(cur);
    out.into_iter().filter(|t| t.len() >= 2).collect()
}

/// The tick progressions of a figure: x axes (rows of numbers at one height) and y axes
/// (columns of numbers right-aligned at one x).
fn tick_axes(l: &Layout) -> (Vec<Ticks>, Vec<Ticks>) {
    let numbers: Vec<(f64, Box2)> = l
        .texts
        .iter()
        .filter_map(|(s, b)| tick_value(s).map(|v| (v, *b)))
        .collect();
    let group = |key: &dyn Fn(&Box2) -> f64, pos: &dyn Fn(&Box2) -> f64, rising: bool| {
        let mut keys: Vec<f64> = Vec::new();
        for (_, b) in &numbers {
            if !keys.iter().any(|k| (k - key(b)).abs() < 2.0) {
                keys.push(key(b));
            }
        }
        keys.iter()
            .flat_map(|k| {
                let mut row: Vec<(f64, f64)> = numbers
                    .iter()
                    .filter(|(_, b)| (key(b) - k).abs() < 2.0)
                    .map(|(v, b)| (pos(b), *v))
                    .collect();
                row.sort_by(|a, b| a.0.total_cmp(&b.0));
                progressions(&row, rising)
            })
            .collect::<Vec<_>>()
    };
    let centre_y = |b: &Box2| (b[1] + b[3]) / 2.0;
    let centre_x = |b: &Box2| (b[0] + b[2]) / 2.0;
    let right = |b: &Box2| b[2];
    (
        group(&centre_y, &centre_x, true),
        group(&right, &centre_y, false),
    )
}

/// Every tick progression steps by 1, 2 or 5 × 10ᵏ (its labels multiples of the step), or by
/// decades.
fn check_round(name: &str, axes: &[Ticks]) {
    for t in axes {
        let (a, b) = (t[0].1, t[1].1);
        let step = (b - a).abs();
        // A log axis: every label a power of ten, one or more decades apart.
        let ratio = (b / a).log10().abs();
        let decades = a > 0.0
            && ratio > 0.5
            && (ratio - ratio.round()).abs() < 1e-9
            && t.iter()
                .all(|(_, v)| (v.log10() - v.log10().round()).abs() < 1e-9);
        // The coverage timeline's hours step like a clock (3, 6, 12, 24 h), the scatter's
        // phase angle (0° to 180°) by 30°.
        let clock = (name == "coverage_timeline.svg" && [3.0, 6.0, 12.0, 24.0].contains(&step))
            || (name == "coverage_scatter.svg" && step == 30.0);
        let round = (is_125(step) || clock)
            && t.iter()
                .all(|(_, v)| ((v / step) - (v / step).round()).abs() < 1e-6);
        assert!(
            decades || round,
            "{name}: tick labels {:?} are not round (step {step})",
            t.iter().map(|p| p.1).collect::<Vec<_>>()
        );
    }
}

/// Pixels per axis unit of a progression (positions grow to the right and downwards).
fn px_per_unit(t: &Ticks) -> f64 {
    let (a, b) = (t[0], t[t.len() - 1]);
    ((b.0 - a.0) / (b.1 - a.1)).abs()
}

/// The measured checks of one figure (`all_axes`: its axes have two ticks or more); returns
/// its layout.
fn check_rendered(file: &Path, all_axes: bool) -> Layout {
    let name = file.file_name().unwrap().to_string_lossy().into_owned();
    let l = layout(file);
    let (w, h) = l.size;
    assert!(w > 100.0 && h > 100.0, "{name}: {w}×{h}");
    let canvas = [0.0, 0.0, w, h];
    assert!(!l.texts.is_empty(), "{name} has no text");
    for (s, b) in &l.texts {
        if s.is_empty() {
            continue;
        }
        assert!(
            b[2] > b[0],
            "{name}: {s:?} has no glyph box (font not found?)"
        );
        assert!(
            inside(*b, canvas, 0.5),
            "{name}: {s:?} at {b:?} leaves the {w}×{h} canvas"
        );
    }
    assert!(!l.plot_areas.is_empty(), "{name} has no plot area");
    for (whole, background, texts) in &l.legends {
        assert!(
            inside(*whole, canvas, 0.5),
            "{name}: legend {whole:?} leaves the canvas"
        );
        for p in &l.plot_areas {
            assert!(
                !overlap(*whole, *p, 0.5),
                "{name}: legend {whole:?} overlaps the plot area {p:?}"
            );
        }
        let Some(background) = background else {
            continue;
        };
        for (s, b) in texts {
            assert!(
                inside(*b, *background, 0.5),
                "{name}: legend text {s:?} at {b:?} leaves its box {background:?}"
            );
        }
    }
    let (x, y) = tick_axes(&l);
    // Every figure has an x axis; all but the coverage timeline (a band) a y axis (with two
    // ticks at least: not so for a one-leg plan's validation figure).
    if all_axes {
        assert!(!x.is_empty(), "{name}: no x tick labels found");
        assert!(
            !y.is_empty() || name == "coverage_timeline.svg",
            "{name}: no y tick labels found"
        );
    }
    check_round(&name, &x);
    check_round(&name, &y);
    l
}

/// The default plan (the map run of `cli_map`), its report written once.
fn default_report() -> &'static std::path::PathBuf {
    static R: OnceLock<std::path::PathBuf> = OnceLock::new();
    R.get_or_init(|| {
        let (dir, _, _) = crate::cli_map::default_run();
        let out = dir.path().join("figures");
        let r = run_in(
            dir.path(),
            &[
                "report",
                "--plan",
                "raffaello-plan.mcap",
                "--out",
                "figures",
                "--quiet",
            ],
            "",
        );
        assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
        out
    })
}

#[test]
fn every_figure_renders_with_its_text_on_the_canvas_round_ticks_and_legends_aside() {
    let rep = default_report();
    let html = std::fs::read_to_string(rep.join("index.html")).unwrap();
    for name in FIGURES {
        assert!(
            html.contains(&format!("<img src=\"{name}\"")),
            "{name} not in index.html"
        );
        let l = check_rendered(&rep.join(name), true);
        let plotted = !name.starts_with("coverage") && !name.starts_with("landscape");
        if plotted {
            assert!(!l.legends.is_empty(), "{name} has no legend");
        }
    }
    // The per-joint figures have six panels, each with its axes and legend.
    for name in ["joints_gp12_1.svg", "joints_gp12_2.svg", "joint_speeds.svg"] {
        let l = layout(&rep.join(name));
        assert_eq!(l.plot_areas.len(), 6, "{name}");
        assert_eq!(l.legends.len(), 6, "{name}");
        let (x, y) = tick_axes(&l);
        assert!(
            x.len() >= 6 && y.len() >= 6,
            "{name}: {} x, {} y axes",
            x.len(),
            y.len()
        );
    }
    // The short mission's report too.
    let (dir, _) = fixture();
    for name in FIGURES {
        check_rendered(&dir.path().join("rep").join(name), false);
    }
}

#[test]
fn top_view_is_to_scale() {
    let l = layout(&default_report().join("top_view.svg"));
    let (x, y) = tick_axes(&l);
    assert_eq!((x.len(), y.len()), (1, 1), "one x and one y axis");
    let (sx, sy) = (px_per_unit(&x[0]), px_per_unit(&y[0]));
    assert!(
        (sx / sy - 1.0).abs() < 0.01,
        "x {sx:.2} px/m, y {sy:.2} px/m"
    );
    // The room (4.9 m × 3.2 m) fits with its walls: a plot area at least that large.
    let p = l.plot_areas[0];
    assert!(p[2] - p[0] > 4.9 * sx && p[3] - p[1] > 3.2 * sy, "{p:?}");
}

/// `(top pixel, panel's plot area)` of the paths stroked in `rgb` inside plot area `n`.
fn top_of_stroke(file: &Path, n: usize, rgb: (u8, u8, u8)) -> (f64, Box2, Layout) {
    fn walk(g: &usvg::Group, rgb: (u8, u8, u8), out: &mut Vec<Box2>) {
        for c in g.children() {
            match c {
                usvg::Node::Group(g) => walk(g, rgb, out),
                usvg::Node::Path(p) => {
                    if let Some(usvg::Paint::Color(c)) = p.stroke().map(|s| s.paint()) {
                        if (c.red, c.green, c.blue) == rgb {
                            out.extend(p.abs_bounding_box().map(box_of));
                        }
                    }
                }
                _ => {}
            }
        }
    }
    let l = layout(file);
    let area = l.plot_areas[n];
    let text = std::fs::read_to_string(file).unwrap();
    let tree = usvg::Tree::from_str(&text, svg_options()).unwrap();
    let mut boxes = Vec::new();
    walk(tree.root(), rgb, &mut boxes);
    let top = boxes
        .iter()
        .filter(|b| inside(**b, area, 0.5))
        .map(|b| b[1])
        .fold(f64::INFINITY, f64::min);
    (top, area, l)
}

#[test]
fn joint_speeds_reach_the_fastest_goal_point_of_the_plan() {
    // The fastest S-axis rate of GP12_1 among every goal point the plan sends (legs with
    // their ramps, transfers), read with the library: the top of GP12_1's line in the first
    // panel, mapped back through the panel's log-axis ticks, is at that speed.
    let (_, bytes, _) = crate::cli_map::default_run();
    let p = raffaello_mapper::plan::read(bytes).unwrap();
    let goals = p
        .legs
        .iter()
        .flat_map(|l| l.goals.iter())
        .chain(&p.transfers);
    let want = goals
        .filter(|g| g.topic.starts_with("/gp12_1/"))
        .flat_map(|g| g.trajectory.points.iter().map(|q| q.velocities[0].abs()))
        .fold(0.0, f64::max)
        .to_degrees();
    let legs_only = p
        .legs
        .iter()
        .flat_map(|l| l.samples.iter().map(|s| s.qdot[0][0].abs()))
        .fold(0.0, f64::max)
        .to_degrees();
    assert!(
        want > 5.0 * legs_only,
        "{want} vs {legs_only} deg/s: the transfers are faster"
    );
    let (top, area, l) = top_of_stroke(
        &default_report().join("joint_speeds.svg"),
        0,
        (0x44, 0x77, 0xaa),
    );
    let (_, y) = tick_axes(&l);
    let axis = y
        .iter()
        .find(|t| {
            t.iter()
                .all(|(py, _)| (area[1] - 6.0..=area[3] + 6.0).contains(py))
                && t.len() >= 3
        })
        .expect("the first panel's y axis (the second's, beside it, is laid out alike)");
    // Pixels per decade from the tick labels (their spacing); the level from the speed limit
    // line (dark red, at the facility's limit): labels sit a few pixels off their ticks.
    let (a, b) = (axis[0], axis[axis.len() - 1]);
    let px_per_decade = (b.0 - a.0) / (a.1.log10() - b.1.log10());
    let f = raffaello_mapper::facility::Facility::from_toml_str(&p.facility_toml, "plan").unwrap();
    let limit = f.robots[0].speed_rad_s[0].to_degrees();
    let (limit_y, _, _) = top_of_stroke(
        &default_report().join("joint_speeds.svg"),
        0,
        (0xbb, 0x22, 0x22),
    );
    let drawn = limit * 10f64.powf((limit_y - top) / px_per_decade);
    // Within 1.5 px (plotters draws on whole pixels): 0.06 decades here.
    assert!(
        (drawn / want).log10().abs() < 1.5 / px_per_decade,
        "drawn top at {drawn:.3} deg/s, fastest goal point {want:.3} deg/s"
    );
}
