//! Drawing a [`Landscape`] as one self-contained SVG: the cost heat map (cells merged into one
//! path per colour, so a 72 × 41 grid stays well under 100 kB), hatched infeasible cells, the
//! `max g = 0` contour by marching squares (periodic in x₁), the optimum and initial-guess
//! markers, axes with ticks, a colour bar, a legend and a title naming the leg.
//!
//! Written by hand, not with plotters: plotters has no colour bar, no hatch pattern fill and
//! no contouring, and the figure's hooks below (data attributes on the plot area and the
//! markers) cannot be attached to the elements its SVG backend writes. Its ticks follow the
//! report's rule: 1-2-5 × 10ᵏ steps ([`nice_ticks`]; x₁ in multiples of π/2).
//!
//! Machine-readable hooks for tests and scripts: the plot area is `<rect id="plot-area">` with
//! `data-x1-min/max`, `data-x3-min/max`; the optimum is `<g id="optimum" data-x1 data-x3>`
//! whose `<circle>` sits at its pixel position; initial guesses are `<g id="initial-guess-K">`.

use super::landscape::Landscape;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::fmt::Write as _;

const W: f64 = 780.0;
const H: f64 = 578.0;
const LEFT: f64 = 78.0;
const TOP: f64 = 62.0;
const PW: f64 = 560.0;
const PH: f64 = 380.0;
const BAR_X: f64 = LEFT + PW + 22.0;
const BAR_W: f64 = 16.0;
/// Colour levels of the heat map.
const LEVELS: usize = 64;
/// matplotlib's viridis at 0, 1/8, …, 1.
const VIRIDIS: [[u8; 3]; 9] = [
    [0x44, 0x01, 0x54],
    [0x48, 0x28, 0x78],
    [0x3e, 0x49, 0x89],
    [0x31, 0x68, 0x8e],
    [0x26, 0x82, 0x8e],
    [0x1f, 0x9e, 0x89],
    [0x35, 0xb7, 0x79],
    [0x6e, 0xce, 0x58],
    [0xfd, 0xe7, 0x25],
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Colour of `t` ∈ [0, 1].
fn viridis(t: f64) -> String {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let k = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let u = s - k as f64;
    let c: Vec<u8> = (0..3)
        .map(|i| {
            let a = f64::from(VIRIDIS[k][i]);
            let b = f64::from(VIRIDIS[k + 1][i]);
            (a + (b - a) * u).round() as u8
        })
        .collect();
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// About `target` round ticks in [lo, hi]: steps of 1, 2 or 5 × 10ᵏ.
pub(super) fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return vec![lo];
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A tick label: up to three decimals, trailing zeros dropped, a typographic minus.
pub(super) fn fmt_tick(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.replace('-', "−")
    }
}

/// x₁ ticks: multiples of π/2 when the range spans at least π, else round numbers (rad).
fn x1_ticks(lo: f64, hi: f64) -> Vec<(f64, String)> {
    if hi - lo >= PI - 1e-9 {
        let first = (lo / (PI / 2.0) - 1e-9).ceil() as i64;
        let last = (hi / (PI / 2.0) + 1e-9).floor() as i64;
        (first..=last)
            .map(|k| {
                let label = match k {
                    0 => "0".to_string(),
                    1 => "π/2".into(),
                    -1 => "−π/2".into(),
                    2 => "π".into(),
                    -2 => "−π".into(),
                    k if k % 2 == 0 => format!("{}π", fmt_tick((k / 2) as f64)),
                    k => format!("{}π/2", fmt_tick(k as f64)),
                };
                (k as f64 * PI / 2.0, label)
            })
            .collect()
    } else {
        nice_ticks(lo, hi, 6)
            .into_iter()
            .map(|v| (v, fmt_tick(v)))
            .collect()
    }
}

fn fmt_cost(v: f64) -> String {
    if !v.is_finite() {
        "–".into()
    } else if v.abs() >= 1e4 || (v != 0.0 && v.abs() < 1e-2) {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
    }
}

/// Cell class: a colour level, infeasible or failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Class {
    Level(usize),
    Infeasible,
    Failed,
}

/// Pixel mapping of the plot area.
struct Axes {
    x1: [f64; 2],
    x3: [f64; 2],
}

impl Axes {
    fn px(&self, x1: f64) -> f64 {
        LEFT + (x1 - self.x1[0]) / (self.x1[1] - self.x1[0]) * PW
    }
    fn py(&self, x3: f64) -> f64 {
        TOP + (self.x3[1] - x3) / (self.x3[1] - self.x3[0]) * PH
    }
}

/// Appends line segments in data coordinates to an SVG path `d` string, in pixels.
fn segments_path(d: &mut String, segments: &[[(f64, f64); 2]], ax: &Axes) {
    for [a, b] in segments {
        let _ = write!(
            d,
            "M{:.1} {:.1}L{:.1} {:.1}",
            ax.px(a.0),
            ax.py(a.1),
            ax.px(b.0),
            ax.py(b.1)
        );
    }
}

/// The zero contour of `v` (nodes `v[j * n1 + i]`) as line segments in data coordinates, by
/// marching squares with linear interpolation and the centre value deciding saddles.
/// Non-finite values count as far positive. With `x1_period_end = Some(hi)` the grid is
/// periodic in i: a last column of squares joins node `n1 − 1` to node 0 placed at `hi`.
pub(crate) fn zero_contour(
    v: &[f64],
    x1: &[f64],
    x3: &[f64],
    x1_period_end: Option<f64>,
) -> Vec<[(f64, f64); 2]> {
    let n1 = x1.len();
    let n3 = x3.len();
    let val = |i: usize, j: usize| {
        let a = v[j * n1 + (i % n1)];
        if a.is_finite() {
            a.clamp(-1e6, 1e6)
        } else {
            1e6
        }
    };
    let xc = |i: usize| match x1_period_end {
        Some(end) if i == n1 => end,
        _ => x1[i],
    };
    let columns = if x1_period_end.is_some() {
        n1
    } else {
        n1.saturating_sub(1)
    };
    let mut segs = Vec::new();
    for j in 0..n3.saturating_sub(1) {
        for i in 0..columns {
            let p = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let vs = p.map(|(a, b)| val(a, b));
            let inside = vs.map(|x| x > 0.0);
            let mut cross: Vec<(usize, (f64, f64))> = Vec::with_capacity(4);
            for e in 0..4 {
                let (a, b) = (e, (e + 1) % 4);
                if inside[a] != inside[b] {
                    let t = vs[a] / (vs[a] - vs[b]);
                    let (pa, pb) = (p[a], p[b]);
                    let xa = (xc(pa.0), x3[pa.1]);
                    let xb = (xc(pb.0), x3[pb.1]);
                    cross.push((e, (xa.0 + t * (xb.0 - xa.0), xa.1 + t * (xb.1 - xa.1))));
                }
            }
            match cross.len() {
                2 => segs.push([cross[0].1, cross[1].1]),
                4 => {
                    // Saddle: corners 0 and 2 on one side, 1 and 3 on the other.
                    let centre_inside = vs.iter().sum::<f64>() / 4.0 > 0.0;
                    // Pair edges (0,1),(2,3) when the corner shared by edges 0 and 1 (corner 1)
                    // is cut off, i.e. corner 1 differs from the centre.
                    let cut_1 = inside[1] != centre_inside;
                    let at = |e: usize| cross.iter().find(|c| c.0 == e).map(|c| c.1);
                    let pairs = if cut_1 {
                        [(0, 1), (2, 3)]
                    } else {
                        [(3, 0), (1, 2)]
                    };
                    for (a, b) in pairs {
                        if let (Some(pa), Some(pb)) = (at(a), at(b)) {
                            segs.push([pa, pb]);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    segs
}

/// The figure: header, cells, contours, zoom window, axes, colour bar, markers, legend.
pub(crate) fn svg(l: &Landscape) -> String {
    let ax = Axes {
        x1: l.x1_range,
        x3: l.x3_range,
    };
    let scale = ColourScale::of(l);
    let mut s = String::new();
    header(&mut s, l);
    let has_failed = cells(&mut s, l, &ax, &scale);
    let levels = contours(&mut s, l, &ax);
    zoom_window(&mut s, l, &ax);
    axes(&mut s, l, &ax);
    colour_bar(&mut s, &scale);
    markers(&mut s, l, &ax);
    legend(&mut s, l, &scale, &levels, has_failed);
    s.push_str("</svg>\n");
    s
}

/// The cost colours: feasible costs, truncated at their 95th percentile (thesis sec. 3.1.1).
struct ColourScale {
    cmin: f64,
    cmax: f64,
    /// Whether costs above `cmax` exist (drawn in the top colour).
    truncated: bool,
    /// Whether no node is feasible.
    empty: bool,
}

impl ColourScale {
    fn of(l: &Landscape) -> Self {
        let mut feas: Vec<f64> = l
            .cells
            .iter()
            .filter(|c| c.max_g <= 0.0 && c.cost.is_finite())
            .map(|c| c.cost)
            .collect();
        feas.sort_by(f64::total_cmp);
        let (cmin, cmax, truncated) = match (feas.first(), feas.last()) {
            (Some(&a), Some(&b)) => {
                let p95 = feas[((feas.len() - 1) as f64 * 0.95).floor() as usize];
                let hi = if p95 > a { p95 } else { b };
                if hi - a > 1e-12 * a.abs().max(1.0) {
                    (a, hi, hi < b)
                } else {
                    (a - 0.5, a + 0.5, false)
                }
            }
            _ => (0.0, 1.0, false),
        };
        ColourScale {
            cmin,
            cmax,
            truncated,
            empty: feas.is_empty(),
        }
    }

    /// The class of cell `k`.
    fn class(&self, l: &Landscape, k: usize) -> Class {
        let (cmin, cmax) = (self.cmin, self.cmax);
        let c = &l.cells[k];
        if c.cost.is_nan() {
            Class::Failed
        } else if c.max_g > 0.0 || c.max_g.is_nan() {
            Class::Infeasible
        } else {
            let t = (c.cost - cmin) / (cmax - cmin);
            Class::Level((t.clamp(0.0, 1.0) * (LEVELS - 1) as f64).round() as usize)
        }
    }
}

/// The SVG head: defs, background, title and subtitle.
fn header(s: &mut String, l: &Landscape) {
    let (n1, n3) = (l.x1.len(), l.x3.len());
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif">"#
    );
    let title = format!(
        "Cost/constraint landscape{}, leg {} (piece {}, {}), x₂ = {:.3e} rad/s",
        if l.is_zoom { " near the optimum" } else { "" },
        l.id,
        l.label,
        l.hemisphere,
        l.x[1]
    );
    let _ = write!(
        s,
        "<title>{}</title><desc>{}</desc>",
        esc(&title),
        esc(&l.caption())
    );
    s.push_str(concat!(
        r##"<defs><pattern id="hatch" patternUnits="userSpaceOnUse" width="6" height="6" patternTransform="rotate(45)">"##,
        r##"<rect width="6" height="6" fill="#e4e4e4"/><line x1="0" y1="0" x2="0" y2="6" stroke="#9a9a9a" stroke-width="1.6"/></pattern>"##,
        r##"<clipPath id="plot-clip"><rect x="78" y="62" width="560" height="380"/></clipPath></defs>"##
    ));
    let _ = write!(
        s,
        r#"<rect width="{W}" height="{H}" fill="white"/><text x="{:.1}" y="22" font-size="15" text-anchor="middle">{}</text>"#,
        W / 2.0,
        esc(&title)
    );
    let _ = write!(
        s,
        r##"<text x="{:.1}" y="40" font-size="11" text-anchor="middle" fill="#333">{}</text>"##,
        W / 2.0,
        esc(&format!(
            "f on {} of {} samples (as solved) · {} constraints, {} rows per sample · {} × {} grid",
            l.samples_used, l.samples_total, l.collision, l.rows_per_sample, n1, n3
        ))
    );
}

/// The grid cells, one path per class (consecutive cells of a row merged); whether any
/// evaluation failed.
fn cells(s: &mut String, l: &Landscape, ax: &Axes, scale: &ColourScale) -> bool {
    let (n1, n3) = (l.x1.len(), l.x3.len());
    let class = |k: usize| scale.class(l, k);
    let d1 = if l.periodic {
        (l.x1_range[1] - l.x1_range[0]) / n1 as f64
    } else {
        (l.x1_range[1] - l.x1_range[0]) / (n1 - 1) as f64
    };
    let mut paths: BTreeMap<Class, String> = BTreeMap::new();
    for j in 0..n3 {
        let y_hi =
            (l.x3[j] + 0.5 * (l.x3_range[1] - l.x3_range[0]) / (n3 - 1) as f64).min(l.x3_range[1]);
        let y_lo =
            (l.x3[j] - 0.5 * (l.x3_range[1] - l.x3_range[0]) / (n3 - 1) as f64).max(l.x3_range[0]);
        // Segments in x1; a periodic grid splits node 0's cell across the seam.
        let mut segs: Vec<(f64, f64, Class)> = Vec::with_capacity(n1 + 1);
        for i in 0..n1 {
            let a = (l.x1[i] - 0.5 * d1).max(l.x1_range[0]);
            let b = (l.x1[i] + 0.5 * d1).min(l.x1_range[1]);
            segs.push((a, b, class(j * n1 + i)));
        }
        if l.periodic {
            segs.push((l.x1_range[1] - 0.5 * d1, l.x1_range[1], class(j * n1)));
        }
        let mut k = 0;
        while k < segs.len() {
            let (a, mut b, c) = segs[k];
            while k + 1 < segs.len() && segs[k + 1].2 == c {
                k += 1;
                b = segs[k].1;
            }
            k += 1;
            let (xa, xb) = (ax.px(a), ax.px(b));
            let (ya, yb) = (ax.py(y_hi), ax.py(y_lo));
            let _ = write!(
                paths.entry(c).or_default(),
                "M{:.1} {:.1}h{:.1}v{:.1}h{:.1}z",
                xa,
                ya,
                xb - xa,
                yb - ya,
                xa - xb
            );
        }
    }
    s.push_str(r#"<g id="cells" shape-rendering="crispEdges">"#);
    for (c, d) in &paths {
        let fill = match c {
            Class::Level(q) => viridis(*q as f64 / (LEVELS - 1) as f64),
            Class::Infeasible => "url(#hatch)".into(),
            Class::Failed => "#8c8c8c".into(),
        };
        let _ = write!(s, r#"<path d="{d}" fill="{fill}"/>"#);
    }
    s.push_str("</g>");

    paths.contains_key(&Class::Failed)
}

/// The feasibility boundary `max g = 0` and iso-lines of max g; the levels drawn.
fn contours(s: &mut String, l: &Landscape, ax: &Axes) -> Vec<f64> {
    let g: Vec<f64> = l.cells.iter().map(|c| c.max_g).collect();
    let mut d = String::new();
    let seam = l.periodic.then_some(l.x1_range[1]);
    // Iso-lines of max g in the infeasible part (values mix rad, rad/s and m, as the solver's
    // rows do): up to four round levels below the 75th percentile of the positive values.
    let mut pos: Vec<f64> = g
        .iter()
        .copied()
        .filter(|v| *v > 0.0 && v.is_finite())
        .collect();
    pos.sort_by(f64::total_cmp);
    let levels: Vec<f64> = match pos.get((pos.len().saturating_sub(1) as f64 * 0.75) as usize) {
        Some(&top) if top > 0.0 => nice_ticks(0.0, top, 4)
            .into_iter()
            .filter(|v| *v > 0.0 && *v < top)
            .take(4)
            .collect(),
        _ => Vec::new(),
    };
    let mut iso = String::new();
    for level in &levels {
        let shifted: Vec<f64> = g.iter().map(|v| v - level).collect();
        segments_path(&mut iso, &zero_contour(&shifted, &l.x1, &l.x3, seam), ax);
    }
    let _ = write!(
        s,
        r##"<path id="max-g-levels" d="{iso}" fill="none" stroke="#555" stroke-width="0.7" clip-path="url(#plot-clip)"/>"##
    );
    segments_path(&mut d, &zero_contour(&g, &l.x1, &l.x3, seam), ax);
    let _ = write!(
        s,
        r#"<path id="feasibility-boundary" d="{d}" fill="none" stroke="black" stroke-width="1.6" stroke-linecap="round" clip-path="url(#plot-clip)"/>"#
    );

    levels
}

/// The zoom window, drawn on the whole-domain figure (repeated a period on for a window that
/// crosses the seam).
fn zoom_window(s: &mut String, l: &Landscape, ax: &Axes) {
    if let Some(z) = &l.zoom {
        let period = l.x1_range[1] - l.x1_range[0];
        for shift in [-period, 0.0, period] {
            let (a, b) = (z.x1_range[0] + shift, z.x1_range[1] + shift);
            if b < l.x1_range[0] || a > l.x1_range[1] || (shift != 0.0 && !l.periodic) {
                continue;
            }
            let _ = write!(
                s,
                r#"<rect class="zoom-window" x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="white" stroke-width="1.4" stroke-dasharray="5,3" clip-path="url(#plot-clip)"/>"#,
                ax.px(a),
                ax.py(z.x3_range[1]),
                ax.px(b) - ax.px(a),
                ax.py(z.x3_range[0]) - ax.py(z.x3_range[1])
            );
        }
    }
}

/// Frame, ticks and axis labels.
fn axes(s: &mut String, l: &Landscape, ax: &Axes) {
    let _ = write!(
        s,
        r##"<rect id="plot-area" x="{LEFT}" y="{TOP}" width="{PW}" height="{PH}" fill="none" stroke="#222" data-x1-min="{}" data-x1-max="{}" data-x3-min="{}" data-x3-max="{}"/>"##,
        l.x1_range[0], l.x1_range[1], l.x3_range[0], l.x3_range[1]
    );
    for (v, label) in x1_ticks(l.x1_range[0], l.x1_range[1]) {
        let x = ax.px(v);
        let _ = write!(
            s,
            r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#222"/><text x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"##,
            TOP + PH,
            TOP + PH + 5.0,
            TOP + PH + 18.0,
            esc(&label)
        );
    }
    for v in nice_ticks(l.x3_range[0], l.x3_range[1], 8) {
        let y = ax.py(v);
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
        r#"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">x₁: rotation about the lamp axis [rad]{}</text>"#,
        LEFT + PW / 2.0,
        TOP + PH + 36.0,
        if l.periodic {
            " (periodic)"
        } else if l.is_zoom {
            " (unwrapped)"
        } else {
            ""
        }
    );
    let (lx, ly) = (LEFT - 52.0, TOP + PH / 2.0);
    let _ = write!(
        s,
        r#"<text x="{lx:.1}" y="{ly:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 {lx:.1} {ly:.1})">x₃: target distance along the beam [fraction of max]</text>"#
    );
}

/// The colour bar with its cost ticks.
fn colour_bar(s: &mut String, scale: &ColourScale) {
    let (cmin, cmax, truncated) = (scale.cmin, scale.cmax, scale.truncated);
    let bar_h = PH / LEVELS as f64;
    s.push_str(r#"<g id="colour-bar" shape-rendering="crispEdges">"#);
    for q in 0..LEVELS {
        let _ = write!(
            s,
            r#"<rect x="{BAR_X:.1}" y="{:.2}" width="{BAR_W}" height="{:.2}" fill="{}"/>"#,
            TOP + PH - (q + 1) as f64 * bar_h,
            bar_h + 0.05,
            viridis(q as f64 / (LEVELS - 1) as f64)
        );
    }
    let _ = write!(
        s,
        r##"<rect x="{BAR_X:.1}" y="{TOP}" width="{BAR_W}" height="{PH}" fill="none" stroke="#222"/></g>"##
    );
    if scale.empty {
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-size="10">no feasible node</text>"#,
            BAR_X - 4.0,
            TOP - 6.0
        );
    } else {
        // Round ticks (1-2-5 steps) inside the bar's range, right-aligned in one column;
        // costs above the top colour are said above the bar.
        let ticks = nice_ticks(cmin, cmax, 5);
        let step = match ticks.as_slice() {
            [a, b, ..] => b - a,
            _ => (cmax - cmin).abs().max(f64::MIN_POSITIVE),
        };
        let span = (cmax - cmin).max(f64::MIN_POSITIVE);
        for v in ticks {
            let y = TOP + PH - PH * (v - cmin) / span;
            let _ = write!(
                s,
                r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#222"/><text x="{:.1}" y="{:.1}" font-size="10" text-anchor="end">{}</text>"##,
                BAR_X + BAR_W,
                BAR_X + BAR_W + 4.0,
                BAR_X + BAR_W + 46.0,
                y + 3.5,
                esc(&super::plot::tick_label(v, step))
            );
        }
        if truncated {
            let _ = write!(
                s,
                r#"<text x="{:.1}" y="{:.1}" font-size="10">top colour: f ≥ {}</text>"#,
                BAR_X - 20.0,
                TOP - 6.0,
                esc(&fmt_cost(cmax))
            );
        }
    }
    let (cx, cy) = (BAR_X + BAR_W + 62.0, TOP + PH / 2.0);
    let _ = write!(
        s,
        r#"<text x="{cx:.1}" y="{cy:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 {cx:.1} {cy:.1})">cost f (feasible nodes)</text>"#
    );
}

/// The initial guesses and the SQP optimum.
fn markers(s: &mut String, l: &Landscape, ax: &Axes) {
    for (k, x0) in l.starts.iter().enumerate() {
        let (px, py) = (ax.px(x0[0]), ax.py(x0[2]));
        let _ = write!(
            s,
            r#"<g id="initial-guess-{k}" data-x1="{}" data-x3="{}" clip-path="url(#plot-clip)"><circle cx="{px:.2}" cy="{py:.2}" r="5.5" fill="white" stroke="black" stroke-width="1.6"/></g>"#,
            x0[0], x0[2]
        );
    }
    let (px, py) = (ax.px(l.x[0]), ax.py(l.x[2]));
    let mut star = String::new();
    for k in 0..10 {
        let r = if k % 2 == 0 { 10.0 } else { 4.2 };
        let a = -PI / 2.0 + PI * k as f64 / 5.0;
        let _ = write!(
            star,
            "{}{:.2} {:.2}",
            if k == 0 { "M" } else { "L" },
            px + r * a.cos(),
            py + r * a.sin()
        );
    }
    star.push('z');
    let _ = write!(
        s,
        r##"<g id="optimum" data-x1="{}" data-x2="{}" data-x3="{}" data-cost="{}"><path d="{star}" fill="#e0202a" stroke="white" stroke-width="1.2"/><circle cx="{px:.2}" cy="{py:.2}" r="1.4" fill="white"/></g>"##,
        l.x[0], l.x[1], l.x[2], l.cost_at_x
    );
}

/// The legend and the notes under it.
fn legend(s: &mut String, l: &Landscape, scale: &ColourScale, levels: &[f64], has_failed: bool) {
    let truncated = scale.truncated;
    let ly = H - 50.0;
    let mut x = LEFT;
    let _ = write!(
        s,
        r##"<path d="M{:.1} {:.1}l3 6.5h7l-5.5 4.5 2 7-6.5-4-6.5 4 2-7-5.5-4.5h7z" fill="#e0202a" stroke="#600"/><text x="{:.1}" y="{:.1}" font-size="11">SQP optimum (f = {})</text>"##,
        x + 8.0,
        ly - 9.0,
        x + 22.0,
        ly + 4.0,
        fmt_cost(l.cost_at_x)
    );
    x += 175.0;
    let _ = write!(
        s,
        r#"<circle cx="{:.1}" cy="{:.1}" r="5.5" fill="white" stroke="black" stroke-width="1.6"/><text x="{:.1}" y="{:.1}" font-size="11">initial guess (x₂ = 0)</text>"#,
        x + 6.0,
        ly,
        x + 16.0,
        ly + 4.0
    );
    x += 150.0;
    let _ = write!(
        s,
        r#"<line x1="{x:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="black" stroke-width="1.6"/><text x="{:.1}" y="{:.1}" font-size="11">max g = 0</text>"#,
        x + 22.0,
        x + 28.0,
        ly + 4.0
    );
    x += 95.0;
    let _ = write!(
        s,
        r##"<rect x="{x:.1}" y="{:.1}" width="18" height="12" fill="url(#hatch)" stroke="#666"/><text x="{:.1}" y="{:.1}" font-size="11">infeasible (max g &gt; 0)</text>"##,
        ly - 6.0,
        x + 24.0,
        ly + 4.0
    );
    if has_failed {
        x += 160.0;
        let _ = write!(
            s,
            r##"<rect x="{x:.1}" y="{:.1}" width="18" height="12" fill="#8c8c8c"/><text x="{:.1}" y="{:.1}" font-size="11">evaluation failed</text>"##,
            ly - 6.0,
            x + 24.0,
            ly + 4.0
        );
    }
    let notes = [
        format!(
            "x₂ fixed at the optimum's · colours {}{}{}",
            if truncated {
                "truncated at the 95th percentile of feasible costs"
            } else {
                "over all feasible costs"
            },
            if levels.is_empty() {
                String::new()
            } else {
                format!(
                    " · thin grey: max g = {}",
                    levels
                        .iter()
                        .map(|v| fmt_tick(*v))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            },
            if l.zoom.is_some() {
                " · dashed: zoom window"
            } else {
                ""
            }
        ),
        format!("cost f: {}", l.cost_name),
    ];
    for (k, note) in notes.iter().enumerate() {
        let _ = write!(
            s,
            r##"<text x="{LEFT}" y="{:.1}" font-size="10" fill="#444">{}</text>"##,
            H - 24.0 + 12.0 * k as f64,
            esc(note)
        );
    }
}
