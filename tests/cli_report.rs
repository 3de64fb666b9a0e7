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
