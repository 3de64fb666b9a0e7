//! The coverage figures of a run, as self-contained SVG:
//!
//! - the timeline: mission time on x, one band over the whole mission coloured per mission
//!   sample by its [`Class`] (mapped, hostable but not mapped, or not hostable with the
//!   family that binds closest); each sample owns the time from the midpoint to its previous
//!   sample to the midpoint to its next, and consecutive samples of one class are one `<rect>`.
//!   A mission of more than [`MAX_RUNS`] such runs is binned instead: one column per pixel,
//!   stacked by the share of its samples per class, so the figure stays small for any mission;
//! - the scatter: range from the target centre (unscaled) on x, phase angle on y; the samples
//!   are binned on a grid of [`CELL`] pixels and each cell holds one marker per class present
//!   there, at the mean position of those samples (a class is never thinned away, and the
//!   size is bounded by the plot area, not the mission).
//!
//! Both keep the legend (class, marker, sample count) in a column right of the plot area; it
//! lists every class present, each binding family of the samples not hostable on its own. The
//! palette follows Paul Tol's colour-blind-safe schemes, and the scatter's classes differ by
//! marker shape too.
//!
//! Written by hand, not with plotters: each band and marker group carries its class and
//! sample count as data attributes (below), which plotters' SVG backend cannot attach, and
//! the timeline's per-pixel binning needs the pixel grid. The axes follow the report's rule
//! (1-2-5 × 10ᵏ ticks, legend outside the plot area, units in the axis labels).
//!
//! Machine-readable hooks for tests and scripts: the plot area is `<rect id="plot-area">` with
//! `data-x-min/max`, `data-y-min/max` (in the axis units); the legend is `<g id="legend">` of
//! `<g class="legend-entry" data-class data-count>`; the timeline's bands are the `<rect>`s of
//! `<g id="bands">`, each with `data-class` and `data-samples`; the scatter's markers are the
//! elements of the `<g data-class>` groups in `<g id="dots" data-drawn data-samples>`.

use super::coverage::{Class, Coverage};
use super::landscape_svg::{fmt_tick, nice_ticks};
use super::{esc, svg_doc};
use raffaello_mapper::envelope::Binding;
use std::collections::BTreeMap;
use std::fmt::Write as _;

const W: f64 = 880.0;
const LEFT: f64 = 72.0;
const TOP: f64 = 58.0;
const PW: f64 = 540.0;
/// Height of the timeline's band and of the scatter's plot area.
const BAND_H: f64 = 90.0;
const SCATTER_H: f64 = 380.0;
const LEGEND_X: f64 = LEFT + PW + 26.0;
const LEGEND_ROW: f64 = 18.0;
/// Below the plot area: tick labels and the axis label.
const BOTTOM: f64 = 52.0;

/// Colour of a class (Paul Tol's bright and muted schemes, a light grey for "in no leg").
fn colour(c: Class) -> &'static str {
    match c {
        Class::Mapped => "#0077bb",
        Class::Hostable => "#ee7733",
        Class::Unhostable(b) => match b {
            Binding::Reach => "#cc6677",
            Binding::JointLimit => "#882255",
            Binding::Speed => "#ddcc77",
            Binding::Singularity => "#999933",
            Binding::Floor => "#117733",
            Binding::Ceiling => "#44aa99",
            Binding::Walls => "#aa4499",
            Binding::RobotRobot => "#332288",
            Binding::Shadow => "#88ccee",
            Binding::Lamp => "#000000",
            Binding::NoLeg => "#dddddd",
        },
    }
}

/// Pixel mapping of a plot area at (LEFT, TOP), PW wide and `h` high.
struct Frame {
    x: [f64; 2],
    y: [f64; 2],
    h: f64,
}

impl Frame {
    fn px(&self, v: f64) -> f64 {
        LEFT + (v - self.x[0]) / (self.x[1] - self.x[0]) * PW
    }
    fn py(&self, v: f64) -> f64 {
        TOP + (self.y[1] - v) / (self.y[1] - self.y[0]) * self.h
    }
}

/// `[lo, hi]` widened to the round ticks around it (1-2-5 steps, about `target` of them).
fn round_out(lo: f64, hi: f64, target: usize) -> [f64; 2] {
    let (lo, hi) = if hi - lo > 1e-9 * hi.abs().max(1.0) {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let ticks = nice_ticks(lo, hi, target);
    match ticks.as_slice() {
        [a, b, ..] => {
            let step = b - a;
            [(lo / step).floor() * step, (hi / step).ceil() * step]
        }
        _ => [lo, hi],
    }
}

/// Title and the caption line under it.
fn header(s: &mut String, title: &str, caption: &str) {
    let _ = write!(
        s,
        r##"<rect width="{W}" height="100%" fill="white"/><text x="{LEFT}" y="22" font-size="15" font-weight="bold">{}</text><text x="{LEFT}" y="40" font-size="11" fill="#444">{}</text>"##,
        esc(title),
        esc(caption)
    );
}

/// The plot area's frame with its data range, the ticks `[x, y]` (with grid lines when
/// `grid`) and the axis labels; no y ticks for no y axis.
fn axes(s: &mut String, f: &Frame, labels: [&str; 2], ticks: [&[f64]; 2], grid: bool) {
    let bottom = TOP + f.h;
    let y_ticks = ticks[1];
    for &v in ticks[0] {
        let x = f.px(v);
        if grid {
            let _ = write!(
                s,
                r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{bottom:.1}" stroke="#e4e4e4"/>"##
            );
        }
        let _ = write!(
            s,
            r##"<line x1="{x:.1}" y1="{bottom:.1}" x2="{x:.1}" y2="{:.1}" stroke="#222"/><text x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"##,
            bottom + 5.0,
            bottom + 18.0,
            fmt_tick(v)
        );
    }
    for &v in y_ticks {
        let y = f.py(v);
        if grid {
            let _ = write!(
                s,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e4e4e4"/>"##,
                LEFT + PW
            );
        }
        let _ = write!(
            s,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{LEFT}" y2="{y:.1}" stroke="#222"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end">{}</text>"##,
            LEFT - 5.0,
            LEFT - 8.0,
            y + 4.0,
            fmt_tick(v)
        );
    }
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">{}</text>"#,
        LEFT + PW / 2.0,
        bottom + 38.0,
        esc(labels[0])
    );
    if labels[1].is_empty() {
        return;
    }
    let (lx, ly) = (LEFT - 46.0, TOP + f.h / 2.0);
    let _ = write!(
        s,
        r#"<text x="{lx:.1}" y="{ly:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 {lx:.1} {ly:.1})">{}</text>"#,
        esc(labels[1])
    );
}

/// The plot area's outline, carrying its data range (drawn over the marks).
fn plot_area(s: &mut String, f: &Frame) {
    let _ = write!(
        s,
        r##"<rect id="plot-area" x="{LEFT}" y="{TOP}" width="{PW}" height="{}" fill="none" stroke="#222" data-x-min="{}" data-x-max="{}" data-y-min="{}" data-y-max="{}"/>"##,
        f.h, f.x[0], f.x[1], f.y[0], f.y[1]
    );
}

/// The legend column: one entry per class with its swatch (`swatch(class, x, y)` centred at
/// (x, y)) and its sample count. Returns the y below the last entry.
fn legend(
    s: &mut String,
    counts: &BTreeMap<Class, usize>,
    swatch: fn(Class, f64, f64) -> String,
) -> f64 {
    let _ = write!(
        s,
        r#"<g id="legend"><text x="{LEGEND_X}" y="{:.1}" font-size="11" font-weight="bold">mission samples</text>"#,
        TOP + 4.0
    );
    let mut y = TOP + 4.0 + LEGEND_ROW;
    for (&c, &n) in counts {
        let _ = write!(
            s,
            r#"<g class="legend-entry" data-class="{}" data-count="{n}">{}<text x="{:.1}" y="{:.1}" font-size="11">{} ({n})</text></g>"#,
            c.token(),
            swatch(c, LEGEND_X + 7.0, y - 4.0),
            LEGEND_X + 20.0,
            y,
            esc(&c.label())
        );
        y += LEGEND_ROW;
    }
    s.push_str("</g>");
    y
}

/// A filled square swatch.
fn square(c: Class, x: f64, y: f64) -> String {
    format!(
        r##"<rect x="{:.1}" y="{:.1}" width="12" height="12" fill="{}" stroke="#666" stroke-width="0.5"/>"##,
        x - 6.0,
        y - 6.0,
        colour(c)
    )
}

/// Seconds per unit of the time axis and the unit's name: minutes up to two hours, hours up
/// to three days, days beyond.
fn time_unit(span_s: f64) -> (f64, &'static str) {
    if span_s > 3.0 * 86_400.0 {
        (86_400.0, "d")
    } else if span_s > 2.0 * 3_600.0 {
        (3_600.0, "h")
    } else {
        (60.0, "min")
    }
}

/// Ticks of the time axis `x` in `unit`: hours on steps of 1, 2, 3, 6, 12 or 24 h (at most
/// ten ticks), minutes and days on 1-2-5 steps.
fn time_ticks(x: [f64; 2], unit: f64) -> Vec<f64> {
    if unit != 3_600.0 {
        return nice_ticks(x[0], x[1], 8);
    }
    let span = x[1] - x[0];
    let step = [1.0, 2.0, 3.0, 6.0, 12.0, 24.0]
        .into_iter()
        .find(|st| span / st <= 10.0)
        .unwrap_or(24.0);
    let first = (x[0] / step - 1e-9).ceil() as i64;
    let last = (x[1] / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// The timeline figure.
pub(crate) fn timeline(c: &Coverage) -> String {
    let (t0, t1) = match (c.samples.first(), c.samples.last()) {
        (Some(a), Some(b)) => (a.t, b.t),
        _ => (0.0, 0.0),
    };
    let (unit, name) = time_unit(t1 - t0);
    let x = if t1 > t0 {
        [t0 / unit, t1 / unit]
    } else {
        [t0 / unit - 0.5, t0 / unit + 0.5]
    };
    let f = Frame {
        x,
        y: [0.0, 1.0],
        h: BAND_H,
    };
    let mut s = String::new();
    header(&mut s, "Mission coverage over time", &c.summary());
    draw_bands(&mut s, &bands(c, f.x, unit), &f);
    plot_area(&mut s, &f);
    let xl = format!("mission time since {} [{name}]", c.epoch0);
    axes(&mut s, &f, [&xl, ""], [&time_ticks(f.x, unit), &[]], false);
    let counts = c.counts();
    let below = legend(&mut s, &counts, square);
    svg_doc(W, (TOP + BAND_H + BOTTOM).max(below + 8.0), &s)
}

/// Most runs the timeline draws one `<rect>` each; above, it bins (see [`bands`]).
pub(crate) const MAX_RUNS: usize = 600;
/// Time columns of a binned timeline (one per pixel of the plot area).
const TIME_BINS: usize = PW as usize;

/// One `<rect>` of the timeline: `[a, b]` on the time axis (axis units), the share `[top,
/// bottom]` of the band's height, its class and how many samples it stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Band {
    x: [f64; 2],
    y: [f64; 2],
    class: Class,
    samples: usize,
}

/// Runs of consecutive samples of one class, each sample owning the time between the
/// midpoints to its neighbours (the first and last sample end the axis); times in `unit`.
fn runs(c: &Coverage, unit: f64) -> Vec<Band> {
    let n = c.samples.len();
    let edge = |k: usize| -> f64 {
        let t = match k {
            0 => c.samples[0].t,
            k if k >= n => c.samples[n - 1].t,
            k => 0.5 * (c.samples[k - 1].t + c.samples[k].t),
        };
        t / unit
    };
    let mut out = Vec::new();
    let mut start = 0;
    for k in 1..=n {
        if k < n && c.samples[k].class == c.samples[start].class {
            continue;
        }
        out.push(Band {
            x: [edge(start), edge(k)],
            y: [0.0, 1.0],
            class: c.samples[start].class,
            samples: k - start,
        });
        start = k;
    }
    out
}

/// The timeline's bands: the [`runs`] when there are at most [`MAX_RUNS`]; else the axis
/// `x` cut into [`TIME_BINS`] equal columns, each stacked by the share of its samples per
/// class (class order from the top), and neighbouring columns of one single class merged.
fn bands(c: &Coverage, x: [f64; 2], unit: f64) -> Vec<Band> {
    let r = runs(c, unit);
    if r.len() <= MAX_RUNS {
        return r;
    }
    let width = (x[1] - x[0]) / TIME_BINS as f64;
    let mut bins = vec![BTreeMap::<Class, usize>::new(); TIME_BINS];
    for s in &c.samples {
        let k = ((s.t / unit - x[0]) / width).floor();
        let k = if k.is_finite() {
            (k.max(0.0) as usize).min(TIME_BINS - 1)
        } else {
            0
        };
        *bins[k].entry(s.class).or_insert(0) += 1;
    }
    let mut out: Vec<Band> = Vec::new();
    // The bin of the last band when that band is a whole column of one class.
    let mut whole: Option<usize> = None;
    for (k, bin) in bins.iter().enumerate() {
        let (a, b) = (x[0] + k as f64 * width, x[0] + (k + 1) as f64 * width);
        let single = if bin.len() == 1 {
            bin.iter().next()
        } else {
            None
        };
        if let (Some((&class, &n)), Some(last)) = (single, out.last_mut()) {
            if whole == Some(k.wrapping_sub(1)) && last.class == class {
                last.x[1] = b;
                last.samples += n;
                whole = Some(k);
                continue;
            }
        }
        whole = single.map(|_| k);
        let total: usize = bin.values().sum();
        let mut top = 0.0;
        for (&class, &n) in bin {
            let bottom = top + n as f64 / total as f64;
            out.push(Band {
                x: [a, b],
                y: [top, bottom],
                class,
                samples: n,
            });
            top = bottom;
        }
    }
    out
}

/// The timeline's `<g id="bands">`.
fn draw_bands(s: &mut String, bands: &[Band], f: &Frame) {
    s.push_str(r#"<g id="bands" shape-rendering="crispEdges">"#);
    for b in bands {
        let (x0, x1) = (f.px(b.x[0]), f.px(b.x[1]));
        let y0 = TOP + b.y[0] * BAND_H;
        let _ = write!(
            s,
            r#"<rect x="{x0:.2}" y="{y0:.2}" width="{:.2}" height="{:.2}" fill="{}" data-class="{}" data-samples="{}"/>"#,
            x1 - x0,
            (b.y[1] - b.y[0]) * BAND_H,
            colour(b.class),
            b.class.token(),
            b.samples
        );
    }
    s.push_str("</g>");
}

/// A scatter marker: filled circle (mapped), ring (hostable), cross (not hostable).
fn marker(c: Class, x: f64, y: f64) -> String {
    match c {
        Class::Mapped => format!(r#"<circle cx="{x:.1}" cy="{y:.1}" r="2.4"/>"#),
        Class::Hostable => format!(r#"<circle cx="{x:.1}" cy="{y:.1}" r="2.6"/>"#),
        Class::Unhostable(_) => {
            format!("<path d=\"M{:.1} {:.1}l5 5m0-5l-5 5\"/>", x - 2.5, y - 2.5)
        }
    }
}

/// The paint of a class's markers (on the enclosing `<g>`).
fn paint(c: Class) -> String {
    match c {
        Class::Mapped => format!(r#"fill="{}""#, colour(c)),
        Class::Hostable => format!(r#"fill="none" stroke="{}" stroke-width="1.3""#, colour(c)),
        Class::Unhostable(_) => format!(r#"fill="none" stroke="{}" stroke-width="1.2""#, colour(c)),
    }
}

/// A legend swatch: the class's marker in its paint.
fn marker_swatch(c: Class, x: f64, y: f64) -> String {
    format!("<g {}>{}</g>", paint(c), marker(c, x, y))
}

/// Markers of the scatter per class, in drawing order (not hostable first, mapped on top):
/// the samples with a finite range and phase angle binned on a grid of [`CELL`] pixels, one
/// marker per class and cell at the mean position (pixels) of its samples there, with their
/// count.
fn scatter_markers(c: &Coverage, f: &Frame, unit: f64) -> Vec<(Class, Vec<[f64; 3]>)> {
    // Per class, per cell: summed x, summed y, samples.
    let mut cells: BTreeMap<Class, BTreeMap<(i64, i64), [f64; 3]>> = BTreeMap::new();
    for p in &c.samples {
        if !(p.range_m.is_finite() && p.phase_deg.is_finite()) {
            continue;
        }
        let (x, y) = (f.px(p.range_m / unit), f.py(p.phase_deg));
        let key = (
            ((x - LEFT) / CELL).floor() as i64,
            ((y - TOP) / CELL).floor() as i64,
        );
        let acc = cells
            .entry(p.class)
            .or_default()
            .entry(key)
            .or_insert([0.0; 3]);
        acc[0] += x;
        acc[1] += y;
        acc[2] += 1.0;
    }
    let mut out: Vec<(Class, Vec<[f64; 3]>)> = cells
        .into_iter()
        .map(|(class, m)| {
            let pts = m.into_values().map(|[x, y, n]| [x / n, y / n, n]).collect();
            (class, pts)
        })
        .collect();
    out.sort_by_key(|(class, _)| std::cmp::Reverse(*class));
    out
}

/// Side of the scatter's bins, px.
pub(crate) const CELL: f64 = 5.0;

/// The scatter's caption: what is drawn.
fn scatter_caption(drawn: usize, samples: usize) -> String {
    format!(
        "{samples} samples binned on {CELL} px cells: one marker per class and cell, at the \
         mean of its samples ({drawn} markers)"
    )
}

/// The scatter's plot area and its range unit (m, or km from 1 km on): the samples' finite
/// ranges rounded out to ticks, phase 0–180°.
fn scatter_frame(c: &Coverage) -> (Frame, f64, &'static str) {
    let finite = || {
        c.samples
            .iter()
            .map(|s| s.range_m)
            .filter(|r| r.is_finite())
    };
    let max_m = finite().fold(0.0, f64::max);
    let (unit, name) = if max_m >= 1000.0 {
        (1000.0, "km")
    } else {
        (1.0, "m")
    };
    let min = finite().map(|r| r / unit).fold(max_m / unit, f64::min);
    let f = Frame {
        x: round_out(min, max_m / unit, 8),
        y: [0.0, 180.0],
        h: SCATTER_H,
    };
    (f, unit, name)
}

/// The range × phase-angle scatter figure.
pub(crate) fn scatter(c: &Coverage) -> String {
    let (f, unit, name) = scatter_frame(c);
    let markers = scatter_markers(c, &f, unit);
    let drawn = markers.iter().map(|(_, m)| m.len()).sum();
    let mut s = String::new();
    header(
        &mut s,
        "Mission samples by range and phase angle",
        &scatter_caption(drawn, c.samples.len()),
    );
    let y_ticks: Vec<f64> = (0..=6).map(|k| 30.0 * f64::from(k)).collect();
    let xl = format!("range from the target centre (unscaled) [{name}]");
    axes(
        &mut s,
        &f,
        [&xl, "phase angle Sun–target–spacecraft [deg]"],
        [&nice_ticks(f.x[0], f.x[1], 8), &y_ticks],
        true,
    );
    let _ = write!(
        s,
        r#"<g id="dots" data-drawn="{drawn}" data-samples="{}">"#,
        c.samples.len()
    );
    for (class, pts) in &markers {
        let _ = write!(s, r#"<g data-class="{}" {}>"#, class.token(), paint(*class));
        for [x, y, _] in pts {
            s.push_str(&marker(*class, *x, *y));
        }
        s.push_str("</g>");
    }
    s.push_str("</g>");
    plot_area(&mut s, &f);
    let below = legend(&mut s, &c.counts(), marker_swatch);
    svg_doc(W, (TOP + SCATTER_H + BOTTOM).max(below + 8.0), &s)
}

#[cfg(test)]
mod tests {
    use super::super::coverage::Sample;
    use super::*;

    /// Element names of `svg` in document order, after checking that every tag is closed in
    /// order, attributes are quoted, text holds no raw `<` or unescaped `&`, and there is one
    /// root.
    fn elements(svg: &str) -> Vec<String> {
        let mut stack: Vec<String> = Vec::new();
        let mut names = Vec::new();
        let mut roots = 0;
        let mut rest = svg.trim_end();
        while let Some(open) = rest.find('<') {
            let text = &rest[..open];
            assert!(!text.contains('>'), "stray '>' in text {text:?}");
            for (k, _) in text.match_indices('&') {
                let ent = &text[k..];
                assert!(
                    ["&amp;", "&lt;", "&gt;", "&quot;"]
                        .iter()
                        .any(|e| ent.starts_with(e)),
                    "bad entity in {text:?}"
                );
            }
            assert!(
                !stack.is_empty() || text.trim().is_empty(),
                "text outside the root"
            );
            let close = rest[open..].find('>').expect("unclosed tag") + open;
            let tag = &rest[open + 1..close];
            assert_eq!(
                tag.matches('"').count() % 2,
                0,
                "unbalanced quotes in <{tag}>"
            );
            assert!(!tag.contains('<'), "'<' inside <{tag}>");
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(
                    stack.pop().as_deref(),
                    Some(name.trim()),
                    "mismatched </{name}>"
                );
            } else {
                let name: String = tag
                    .chars()
                    .take_while(|c| !c.is_whitespace() && *c != '/')
                    .collect();
                assert!(!name.is_empty(), "empty tag");
                if stack.is_empty() {
                    roots += 1;
                }
                names.push(name.clone());
                if !tag.ends_with('/') {
                    stack.push(name);
                }
            }
            rest = &rest[close + 1..];
        }
        assert!(rest.trim().is_empty(), "trailing text {rest:?}");
        assert!(stack.is_empty(), "unclosed {stack:?}");
        assert_eq!(roots, 1);
        assert_eq!(names.first().map(String::as_str), Some("svg"));
        names
    }

    /// The value of attribute `name` in each tag carrying it, in order.
    fn attrs<'a>(svg: &'a str, name: &str) -> Vec<&'a str> {
        let key = format!(" {name}=\"");
        svg.match_indices(&key)
            .map(|(k, _)| {
                let v = &svg[k + key.len()..];
                &v[..v.find('"').unwrap()]
            })
            .collect()
    }

    /// The text of `<g id="{id}" …>…</g>` (groups nest, so count them).
    fn group<'a>(svg: &'a str, id: &str) -> &'a str {
        let start = svg.find(&format!("<g id=\"{id}\"")).unwrap();
        let mut depth = 0;
        let mut k = start;
        loop {
            let next_open = svg[k + 1..].find("<g").map(|i| i + k + 1);
            let next_close = svg[k + 1..].find("</g>").map(|i| i + k + 1).unwrap();
            match next_open {
                Some(o) if o < next_close => {
                    depth += 1;
                    k = o;
                }
                _ if depth == 0 => return &svg[start..next_close + 4],
                _ => {
                    depth -= 1;
                    k = next_close;
                }
            }
        }
    }

    /// `n` samples 60 s apart over ranges 1.5–2 km and phase 20–160°, classed by `class(k)`.
    fn synthetic(n: usize, class: impl Fn(usize) -> Class) -> Coverage {
        let samples = (0..n)
            .map(|k| {
                let u = k as f64 / n.max(2) as f64;
                let class = class(k);
                Sample {
                    t: 60.0 * k as f64,
                    range_m: 1500.0 + 500.0 * (7.0 * u).sin().abs(),
                    phase_deg: 20.0 + 140.0 * (3.0 * u).sin().abs(),
                    hostable: !matches!(class, Class::Unhostable(_)),
                    class,
                }
            })
            .collect();
        Coverage {
            epoch0: "2030-01-01T00:00:00 & <TDB>".into(),
            samples,
        }
    }

    /// Hostable in blocks, with every other block mapped, and the rest unhostable by several
    /// families; `flicker` alternates classes sample by sample in the middle third.
    fn mixed(n: usize, flicker: bool) -> Coverage {
        synthetic(n, |k| {
            if flicker && (n / 3..2 * n / 3).contains(&k) {
                return [Class::Mapped, Class::Unhostable(Binding::Shadow)][k % 2];
            }
            match (k * 10 / n.max(1)) % 5 {
                0 => Class::Mapped,
                1 => Class::Hostable,
                2 => Class::Unhostable(Binding::Reach),
                3 => Class::Unhostable(Binding::Shadow),
                _ => Class::Unhostable(Binding::Floor),
            }
        })
    }

    /// Per `data-class`, the summed `data-samples` of `<g id="bands">`.
    fn band_samples(svg: &str) -> BTreeMap<String, usize> {
        let g = group(svg, "bands");
        let mut out = BTreeMap::new();
        for (c, n) in attrs(g, "data-class")
            .into_iter()
            .zip(attrs(g, "data-samples"))
        {
            *out.entry(c.to_string()).or_insert(0) += n.parse::<usize>().unwrap();
        }
        out
    }

    fn legend_of(svg: &str) -> BTreeMap<String, usize> {
        let g = group(svg, "legend");
        attrs(g, "data-class")
            .into_iter()
            .zip(attrs(g, "data-count"))
            .map(|(c, n)| (c.to_string(), n.parse().unwrap()))
            .collect()
    }

    fn tokens(c: &Coverage) -> BTreeMap<String, usize> {
        c.counts()
            .into_iter()
            .map(|(k, n)| (k.token(), n))
            .collect()
    }

    #[test]
    fn timeline_is_well_formed_and_its_bands_and_legend_count_every_sample() {
        for (n, flicker) in [(1, false), (7, false), (2893, false), (20_161, true)] {
            let c = mixed(n, flicker);
            let svg = timeline(&c);
            let names = elements(&svg);
            assert!(names.iter().filter(|e| *e == "rect").count() >= 2, "{n}");
            // The legend lists every class present (each binding family), with its count.
            assert_eq!(legend_of(&svg), tokens(&c), "{n}");
            assert_eq!(band_samples(&svg), tokens(&c), "{n}");
            assert!(svg.contains("&amp; &lt;TDB&gt;"), "epoch escaped");
        }
        let c = mixed(2893, false);
        let legend = legend_of(&timeline(&c));
        for b in [Binding::Reach, Binding::Shadow, Binding::Floor] {
            assert!(legend.contains_key(&Class::Unhostable(b).token()), "{b}");
        }
        assert_eq!(legend.len(), 5);
    }

    #[test]
    fn runs_tile_the_axis_and_a_flickering_mission_is_binned() {
        let c = mixed(2893, false);
        let r = bands(&c, [0.0, 1.0], 3600.0);
        assert_eq!(r.len(), 10);
        for w in r.windows(2) {
            assert_eq!(w[0].x[1], w[1].x[0]);
            assert_ne!(w[0].class, w[1].class);
        }
        assert_eq!(r[0].x[0], 0.0);
        assert_eq!(r.last().unwrap().x[1], c.samples.last().unwrap().t / 3600.0);
        // 6,720 alternating samples: binned into at most TIME_BINS columns of ≤ 2 classes plus
        // the merged single-class stretches.
        let c = mixed(20_161, true);
        let unit = 86_400.0;
        let x = [0.0, c.samples.last().unwrap().t / unit];
        let b = bands(&c, x, unit);
        assert!(runs(&c, unit).len() > MAX_RUNS);
        assert!(b.len() <= 2 * TIME_BINS, "{}", b.len());
        assert_eq!(b.iter().map(|b| b.samples).sum::<usize>(), c.samples.len());
        for band in &b {
            assert!(band.x[0] >= x[0] && band.x[1] <= x[1] + 1e-9 && band.x[0] < band.x[1]);
            assert!(0.0 <= band.y[0] && band.y[0] < band.y[1] && band.y[1] <= 1.0 + 1e-12);
        }
    }

    #[test]
    fn time_axis_is_in_hours_or_days() {
        let svg = timeline(&mixed(2893, false));
        assert!(svg.contains("[h]</text>"), "2 days in hours");
        let svg = timeline(&mixed(20_161, true));
        assert!(svg.contains("[d]</text>"), "14 days in days");
        // Ticks: 14 days of samples → whole numbers of days.
        assert!(svg.contains(">10</text>"), "tick 10 d");
        assert_eq!(
            time_ticks([0.0, 48.2], 3_600.0),
            [0.0, 6.0, 12.0, 18.0, 24.0, 30.0, 36.0, 42.0, 48.0]
        );
        assert_eq!(time_ticks([0.5, 4.0], 3_600.0), [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(time_ticks([0.0, 70.0], 86_400.0), nice_ticks(0.0, 70.0, 8));
        assert_eq!(time_unit(5.0 * 3600.0).1, "h");
        assert_eq!(time_unit(3600.0).1, "min");
        assert_eq!(time_unit(70.0 * 86_400.0).1, "d");
    }

    #[test]
    fn scatter_is_well_formed_binned_and_keeps_every_class() {
        for (n, flicker) in [(1, false), (2893, false), (20_161, true)] {
            let c = mixed(n, flicker);
            let svg = scatter(&c);
            let names = elements(&svg);
            assert_eq!(legend_of(&svg), tokens(&c), "{n}");
            let (f, unit, _) = scatter_frame(&c);
            assert_eq!(unit, 1000.0);
            let markers = scatter_markers(&c, &f, unit);
            // Every class present has markers; they stand for all its samples.
            let by_class: BTreeMap<String, usize> = markers
                .iter()
                .map(|(k, m)| (k.token(), m.iter().map(|p| p[2] as usize).sum()))
                .collect();
            assert_eq!(by_class, tokens(&c), "{n}");
            let drawn: usize = markers.iter().map(|(_, m)| m.len()).sum();
            let cells = ((PW / CELL + 1.0) * (SCATTER_H / CELL + 1.0)) as usize;
            assert!(drawn <= cells * markers.len());
            assert_eq!(
                attrs(group(&svg, "dots"), "data-drawn"),
                [drawn.to_string()]
            );
            let marks = names
                .iter()
                .filter(|e| *e == "circle" || *e == "path")
                .count();
            // Plus one marker per legend entry.
            assert_eq!(marks, drawn + by_class.len(), "{n}");
            // Mapped is drawn last (on top).
            assert_eq!(markers.last().map(|m| m.0), Some(Class::Mapped));
            for (_, m) in &markers {
                for p in m {
                    assert!(
                        (LEFT..=LEFT + PW).contains(&p[0])
                            && (TOP..=TOP + SCATTER_H).contains(&p[1])
                    );
                }
            }
        }
    }

    #[test]
    fn figures_stay_small_for_a_long_mission() {
        let long = mixed(20_161, true);
        let (t, s) = (timeline(&long).len(), scatter(&long).len());
        eprintln!("20,161 synthetic samples: timeline {t} B, scatter {s} B");
        assert!(t < 150_000 && s < 250_000, "{t} {s}");
    }
}
