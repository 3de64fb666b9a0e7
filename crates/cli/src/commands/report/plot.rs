//! Line and scatter panels of the report, drawn with plotters' SVG backend: its axes, tick
//! placement (1-2-5 × 10ᵏ steps, or decades on a log axis) and mesh. The SVG backend writes
//! `<text>` elements and needs no font: plotters is built without `ttf` and without bitmap
//! backends, so no system library is involved.
//!
//! A figure is a grid of panels. Each panel is drawn by plotters into its own SVG document
//! and placed with a `translate`; its frame and its legend are written beside it so that
//! tests and scripts can find them: `<rect id="plot-area-N">` is the plot area of panel N and
//! `<g id="legend-N">` its legend (a white box with a grey border, first child `<rect>`). The
//! legend always sits right of the plot area, outside it, so it never covers data or a limit
//! line. Ranges are widened to whole ticks on y (a linear y axis starts and ends on a tick),
//! x keeps the data's range; a range that starts just above zero starts at zero; a fixed
//! range (the top view's) is kept as given. Lines break at non-finite points.

use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use std::fmt::Write as _;

/// Paul Tol's bright scheme (colour-blind safe): data series.
pub(super) const PALETTE: [RGBColor; 6] = [
    RGBColor(0x44, 0x77, 0xaa),
    RGBColor(0xee, 0x66, 0x77),
    RGBColor(0x22, 0x88, 0x33),
    RGBColor(0xcc, 0xbb, 0x44),
    RGBColor(0x66, 0xcc, 0xee),
    RGBColor(0xaa, 0x33, 0x77),
];
/// Hard limits (joint limits, speed limits): dark red, dashed.
pub(super) const LIMIT: RGBColor = RGBColor(0xbb, 0x22, 0x22);
/// Limits less the mapper's margin: orange, dashed.
pub(super) const MARGIN: RGBColor = RGBColor(0xee, 0x77, 0x33);
/// Room, walls and other scenery: dark grey.
pub(super) const SCENERY: RGBColor = RGBColor(0x44, 0x44, 0x44);

/// Title band above the plot area, px.
const TITLE_H: u32 = 30;
/// Left of the y label area, px.
const LEFT: u32 = 8;
/// The y axis' tick labels and its description, px.
const Y_LABELS: u32 = 74;
/// The x axis' tick labels and its description, px.
const X_LABELS: u32 = 46;
/// Below the x label area, px.
const BOTTOM: u32 = 4;
/// Right of the plot area without a legend: room for half the last x tick label, px.
const RIGHT: u32 = 36;
/// Gap between the plot area and the legend, px.
const LEGEND_GAP: u32 = 28;
/// Legend row height and text size, px.
const LEGEND_ROW: u32 = 18;
const LABEL_PX: f64 = 12.0;
const TITLE_PX: f64 = 14.0;

/// A text style of `px` pixels: plotters' SVG backend writes `font-size` as size / 1.24.
fn font(px: f64) -> TextStyle<'static> {
    ("sans-serif", px * 1.24).into_font().into()
}

/// A generous estimate of the width of `s` at `px` pixels (DejaVu Sans' digits are 0.64 em,
/// most letters narrower).
pub(super) fn text_width(s: &str, px: f64) -> f64 {
    s.chars().count() as f64 * 0.64 * px
}

/// A marker of a scatter or of a line with markers.
#[derive(Clone, Copy, Debug)]
pub(super) enum Marker {
    Circle,
    Triangle,
    Cross,
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug)]
pub(super) enum Style {
    /// A solid line.
    Line,
    /// A dashed line (limits).
    Dashed,
    /// A solid line with a marker every `every` points.
    Marked(Marker, usize),
    /// Markers only, every `every` points.
    Points(Marker, usize),
}

/// One series: its legend name (empty: not in the legend), colour, style, line width and
/// points (a non-finite point breaks the line).
#[derive(Debug)]
pub(super) struct Series {
    pub(super) name: String,
    pub(super) color: RGBColor,
    pub(super) style: Style,
    pub(super) width: u32,
    pub(super) points: Vec<(f64, f64)>,
}

impl Series {
    pub(super) fn new(name: &str, color: RGBColor, style: Style, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.to_string(),
            color,
            style,
            width: 1,
            points,
        }
    }

    /// A horizontal dashed line at `y` over `[x0, x1]`.
    pub(super) fn level(name: &str, color: RGBColor, y: f64, x: [f64; 2]) -> Self {
        Self::new(name, color, Style::Dashed, vec![(x[0], y), (x[1], y)])
    }

    pub(super) fn width(mut self, w: u32) -> Self {
        self.width = w;
        self
    }
}

/// An axis: its description (with the unit), its scale and, optionally, a fixed range.
#[derive(Clone, Debug)]
pub(super) struct Axis {
    pub(super) label: String,
    pub(super) log: bool,
    pub(super) range: Option<[f64; 2]>,
    /// Ticks on whole numbers only (e.g. leg numbers).
    pub(super) integer: bool,
}

impl Axis {
    pub(super) fn linear(label: &str) -> Self {
        Self {
            label: label.to_string(),
            log: false,
            range: None,
            integer: false,
        }
    }

    pub(super) fn log(label: &str) -> Self {
        Self {
            log: true,
            ..Self::linear(label)
        }
    }

    pub(super) fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some([lo, hi]);
        self
    }

    pub(super) fn integer(mut self) -> Self {
        self.integer = true;
        self
    }
}

/// One panel: title, axes, series in drawing order (later on top), and whether it has a
/// legend.
#[derive(Debug)]
pub(super) struct Panel {
    pub(super) title: String,
    pub(super) x: Axis,
    pub(super) y: Axis,
    pub(super) series: Vec<Series>,
    pub(super) legend: bool,
}

/// A 1-2-5 × 10ᵏ step giving about `target` intervals over `span` (at least 1 for integer
/// axes).
pub(super) fn nice_step(span: f64, target: usize, integer: bool) -> f64 {
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag);
    if integer {
        step.max(1.0)
    } else {
        step
    }
}

/// A tick label with the decimals `step` needs, a typographic minus.
pub(super) fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    };
    s.replace('-', "−")
}

/// A decade's label: plain for 10⁻³..10⁴, else `1e−6`.
fn decade_label(v: f64) -> String {
    let k = v.log10().round() as i32;
    if (-3..=4).contains(&k) {
        tick_label(10f64.powi(k), 10f64.powi(k.min(0)))
    } else {
        format!("1e{k}").replace('-', "−")
    }
}

/// The finite extent of the points of `series` along `pick` (`positive` only: for a log axis).
fn extent(series: &[Series], pick: fn(&(f64, f64)) -> f64, positive: bool) -> Option<[f64; 2]> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in series
        .iter()
        .flat_map(|s| s.points.iter().map(pick))
        .filter(|v| v.is_finite() && (!positive || *v > 0.0))
    {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (lo <= hi).then_some([lo, hi])
}

/// An axis' drawn range and the number of ticks plotters is asked for.
struct Resolved {
    lo: f64,
    hi: f64,
    ticks: usize,
    step: f64,
}

fn resolve(axis: &Axis, data: Option<[f64; 2]>, round_out: bool, target: usize) -> Resolved {
    if axis.log {
        let [lo, hi] = axis.range.or(data).unwrap_or([1.0, 10.0]);
        let (a, b) = (
            lo.log10().floor(),
            hi.log10().ceil().max(lo.log10().floor() + 1.0),
        );
        // A hair beyond the decades, so that plotters labels both ends.
        return Resolved {
            lo: 10f64.powf(a) * (1.0 - 1e-9),
            hi: 10f64.powf(b) * (1.0 + 1e-9),
            ticks: ((b - a) as usize + 1).min(target + 1),
            step: 1.0,
        };
    }
    let [mut lo, mut hi] = axis.range.or(data).unwrap_or([0.0, 1.0]);
    if hi - lo <= 1e-12 * hi.abs().max(1.0) {
        lo -= 0.5;
        hi += 0.5;
    }
    // A range that starts near zero starts at zero (plan time, distances).
    if axis.range.is_none() && lo > 0.0 && lo < 0.1 * (hi - lo) {
        lo = 0.0;
    }
    let step = nice_step(hi - lo, target, axis.integer);
    if round_out && axis.range.is_none() {
        lo = (lo / step - 1e-9).floor() * step;
        hi = (hi / step + 1e-9).ceil() * step;
    }
    let first = (lo / step - 1e-9).ceil();
    let last = (hi / step + 1e-9).floor();
    Resolved {
        lo,
        hi,
        ticks: (last - first) as usize + 1,
        step,
    }
}

/// Where a panel's plot area is and what goes around it.
struct Layout {
    w: u32,
    h: u32,
    legend_w: u32,
}

impl Layout {
    fn right(&self) -> u32 {
        if self.legend_w > 0 {
            LEGEND_GAP + self.legend_w + 8
        } else {
            RIGHT
        }
    }

    /// The plot area's size.
    fn plot(&self) -> (u32, u32) {
        (
            self.w.saturating_sub(LEFT + Y_LABELS + self.right()).max(1),
            self.h.saturating_sub(TITLE_H + X_LABELS + BOTTOM).max(1),
        )
    }
}

/// The legend width of `p` (0 without a legend).
fn legend_width(p: &Panel) -> u32 {
    if !p.legend {
        return 0;
    }
    let widest = p
        .series
        .iter()
        .filter(|s| !s.name.is_empty())
        .map(|s| text_width(&s.name, LABEL_PX))
        .fold(0.0, f64::max);
    if widest == 0.0 {
        0
    } else {
        (widest + 44.0).ceil() as u32
    }
}

/// The size a panel needs around a plot area of `plot` px.
pub(super) fn panel_size_for_plot(p: &Panel, plot: (u32, u32)) -> (u32, u32) {
    let l = Layout {
        w: 0,
        h: 0,
        legend_w: legend_width(p),
    };
    (
        plot.0 + LEFT + Y_LABELS + l.right(),
        plot.1 + TITLE_H + X_LABELS + BOTTOM,
    )
}

/// The SVG body of the inside of one `<svg>` document written by plotters.
fn inner(svg: &str) -> &str {
    let start = svg
        .find("<svg")
        .and_then(|i| svg[i..].find('>').map(|j| i + j + 1))
        .unwrap_or(0);
    let end = svg.rfind("</svg>").unwrap_or(svg.len());
    &svg[start..end]
}

fn draw_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("cannot draw a report figure: {e:?}")
}

fn shape(color: RGBColor, width: u32) -> ShapeStyle {
    color.stroke_width(width)
}

/// Draw the series and mesh on a built chart.
fn draw_series<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    p: &Panel,
) -> anyhow::Result<()>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    for s in &p.series {
        let style = shape(s.color, s.width);
        let runs = s
            .points
            .split(|q| !(q.0.is_finite() && q.1.is_finite()))
            .filter(|r| !r.is_empty());
        for run in runs {
            match s.style {
                // A lone point has no line (it still gets its marker).
                _ if run.len() < 2 => {}
                Style::Line | Style::Marked(..) => {
                    chart
                        .draw_series(LineSeries::new(run.iter().copied(), style))
                        .map_err(draw_err)?;
                }
                Style::Dashed => {
                    chart
                        .draw_series(DashedLineSeries::new(run.iter().copied(), 7, 4, style))
                        .map_err(draw_err)?;
                }
                Style::Points(..) => {}
            }
            if let Style::Marked(m, every) | Style::Points(m, every) = s.style {
                let pts = run.iter().copied().step_by(every.max(1));
                match m {
                    Marker::Circle => chart
                        .draw_series(pts.map(|q| Circle::new(q, 3, style)))
                        .map(|_| ()),
                    Marker::Triangle => chart
                        .draw_series(pts.map(|q| TriangleMarker::new(q, 4, style)))
                        .map(|_| ()),
                    Marker::Cross => chart
                        .draw_series(pts.map(|q| Cross::new(q, 3, style)))
                        .map(|_| ()),
                }
                .map_err(draw_err)?;
            }
        }
    }
    Ok(())
}

/// Build the chart on `area` with `x` and `y` (coordinate specs), draw mesh and series, and
/// return the plot area's pixel rectangle (x0, y0, x1, y1).
#[allow(clippy::too_many_arguments)] // the pieces of one chart
fn chart<DB, XR, YR>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    layout: &Layout,
    p: &Panel,
    x: XR,
    y: YR,
    ticks: (usize, usize),
    fmt_x: &dyn Fn(&f64) -> String,
    fmt_y: &dyn Fn(&f64) -> String,
) -> anyhow::Result<(i32, i32, i32, i32)>
where
    DB: DrawingBackend,
    XR: AsRangedCoord<Value = f64>,
    YR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: ValueFormatter<f64>,
    YR::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .margin_top(TITLE_H)
        .margin_left(LEFT)
        .margin_right(layout.right())
        .margin_bottom(BOTTOM)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(x, y)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_labels(ticks.0)
        .y_labels(ticks.1)
        .x_label_formatter(fmt_x)
        .y_label_formatter(fmt_y)
        .max_light_lines(0)
        .bold_line_style(RGBColor(0xe2, 0xe2, 0xe2))
        .axis_style(SCENERY)
        .label_style(font(LABEL_PX))
        .axis_desc_style(font(LABEL_PX))
        .x_desc(p.x.label.as_str())
        .y_desc(p.y.label.as_str())
        .draw()
        .map_err(draw_err)?;
    draw_series(&mut chart, p)?;
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    Ok((xs.start, ys.start, xs.end, ys.end))
}

/// Draw panel `p` at `w`×`h` px; returns its SVG elements (no `<svg>` wrapper) with the plot
/// area and legend hooks numbered `n`.
fn panel(p: &Panel, w: u32, h: u32, n: usize) -> anyhow::Result<String> {
    let layout = Layout {
        w,
        h,
        legend_w: legend_width(p),
    };
    let (pw, ph) = layout.plot();
    let xr = resolve(
        &p.x,
        extent(&p.series, |q| q.0, p.x.log),
        false,
        (pw / 55).max(3) as usize,
    );
    let yr = resolve(
        &p.y,
        extent(&p.series, |q| q.1, p.y.log),
        true,
        (ph / 30).max(3) as usize,
    );
    let (sx, sy) = (xr.step, yr.step);
    let fmt_x = move |v: &f64| tick_label(*v, sx);
    let fmt_y = move |v: &f64| tick_label(*v, sy);
    let fmt_log = |v: &f64| decade_label(*v);
    let mut buf = String::new();
    let rect = {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.draw_text(
            &p.title,
            &font(TITLE_PX).pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Top,
            )),
            ((LEFT + Y_LABELS) as i32, 8),
        )
        .map_err(draw_err)?;
        let ticks = (xr.ticks, yr.ticks);
        let rect = match (p.x.log, p.y.log) {
            (false, false) => chart(
                &root,
                &layout,
                p,
                xr.lo..xr.hi,
                yr.lo..yr.hi,
                ticks,
                &fmt_x,
                &fmt_y,
            )?,
            (false, true) => chart(
                &root,
                &layout,
                p,
                xr.lo..xr.hi,
                (yr.lo..yr.hi).log_scale(),
                ticks,
                &fmt_x,
                &fmt_log,
            )?,
            (true, _) => anyhow::bail!("a log x axis is not supported"),
        };
        root.present().map_err(draw_err)?;
        rect
    };
    let mut out = inner(&buf).to_string();
    let (x0, y0, x1, y1) = rect;
    let _ = write!(
        out,
        r##"<rect id="plot-area-{n}" x="{x0}" y="{y0}" width="{}" height="{}" fill="none" stroke="#444444"/>"##,
        x1 - x0,
        y1 - y0
    );
    if layout.legend_w > 0 {
        out.push_str(&legend(
            p,
            layout.legend_w,
            (x1 as u32 + LEGEND_GAP, y0 as u32),
            n,
            (w, h),
        )?);
    }
    Ok(out)
}

/// The legend of `p`, `lw` wide with its top left at `at`, as `<g id="legend-N">`.
fn legend(
    p: &Panel,
    lw: u32,
    at: (u32, u32),
    n: usize,
    size: (u32, u32),
) -> anyhow::Result<String> {
    let entries: Vec<&Series> = p.series.iter().filter(|s| !s.name.is_empty()).collect();
    let lh = 8 + LEGEND_ROW * entries.len() as u32;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        let (x, y) = (at.0 as i32, at.1 as i32);
        root.draw(&Rectangle::new(
            [(x, y), (x + lw as i32, y + lh as i32)],
            WHITE.filled(),
        ))
        .map_err(draw_err)?;
        root.draw(&Rectangle::new(
            [(x, y), (x + lw as i32, y + lh as i32)],
            RGBColor(0xaa, 0xaa, 0xaa).stroke_width(1),
        ))
        .map_err(draw_err)?;
        for (i, s) in entries.iter().enumerate() {
            let cy = y + 4 + (LEGEND_ROW * i as u32 + LEGEND_ROW / 2) as i32;
            let (a, b) = (x + 8, x + 32);
            let style = shape(s.color, s.width.max(2));
            match s.style {
                Style::Line | Style::Marked(..) => root
                    .draw(&PathElement::new(vec![(a, cy), (b, cy)], style))
                    .map_err(draw_err)?,
                Style::Dashed => {
                    for k in 0..3 {
                        let x0 = a + 9 * k;
                        root.draw(&PathElement::new(vec![(x0, cy), (x0 + 6, cy)], style))
                            .map_err(draw_err)?;
                    }
                }
                Style::Points(..) => {}
            }
            if let Style::Marked(m, _) | Style::Points(m, _) = s.style {
                let c = ((a + b) / 2, cy);
                let ms = shape(s.color, s.width);
                match m {
                    Marker::Circle => root.draw(&Circle::new(c, 3, ms)),
                    Marker::Triangle => root.draw(&TriangleMarker::new(c, 4, ms)),
                    Marker::Cross => root.draw(&Cross::new(c, 3, ms)),
                }
                .map_err(draw_err)?;
            }
            root.draw_text(
                &s.name,
                &font(LABEL_PX).pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                )),
                (b + 6, cy),
            )
            .map_err(draw_err)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(format!(r#"<g id="legend-{n}">{}</g>"#, inner(&buf)))
}

/// A figure of `panels` in rows of `cols`, each panel `size` px: the SVG document.
pub(super) fn figure(panels: &[Panel], cols: usize, size: (u32, u32)) -> anyhow::Result<String> {
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (size.0 * cols as u32, size.1 * rows as u32);
    let mut body = String::new();
    for (n, p) in panels.iter().enumerate() {
        let (ox, oy) = ((n % cols) as u32 * size.0, (n / cols) as u32 * size.1);
        let _ = write!(
            body,
            r#"<g transform="translate({ox} {oy})">{}</g>"#,
            panel(p, size.0, size.1, n)?
        );
    }
    Ok(document(w, h, &body))
}

/// The SVG document of `w`×`h` px around `body`, on white.
pub(super) fn document(w: u32, h: u32, body: &str) -> String {
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif"><rect width="{w}" height="{h}" fill="white"/>{body}</svg>
"#
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `m × 10ᵏ` with m in {1, 2, 5}.
    fn is_125(step: f64) -> bool {
        let m = step / 10f64.powf(step.log10().floor());
        [1.0, 2.0, 5.0].iter().any(|c| (m - c).abs() < 1e-9)
    }

    #[test]
    fn steps_are_1_2_5_and_near_the_target() {
        for k in -60..=60 {
            let span = 1.37f64.powi(k);
            for target in 3..=10 {
                let s = nice_step(span, target, false);
                assert!(is_125(s), "{span} / {target}: {s}");
                let n = span / s;
                // Never more intervals than asked; at most 5× fewer (a step just above a
                // 1-2-5 value jumps to the next).
                assert!(
                    n <= target as f64 * (1.0 + 1e-9) && n >= target as f64 / 5.0 - 1e-9,
                    "{span} / {target}: {n} intervals"
                );
            }
        }
        assert_eq!(nice_step(3.0, 10, true), 1.0);
    }

    #[test]
    fn tick_labels_have_the_decimals_of_their_step() {
        assert_eq!(tick_label(0.30000000000000004, 0.1), "0.3");
        assert_eq!(tick_label(-0.5, 0.5), "−0.5");
        assert_eq!(tick_label(-1e-17, 0.5), "0.0");
        assert_eq!(tick_label(2000.0, 500.0), "2000");
        assert_eq!(tick_label(-150.0, 50.0), "−150");
        assert_eq!(tick_label(0.05, 0.05), "0.05");
        assert_eq!(decade_label(1e-4), "1e−4");
        assert_eq!(decade_label(0.001), "0.001");
        assert_eq!(decade_label(1000.0), "1000");
        assert_eq!(decade_label(1e6), "1e6");
    }

    #[test]
    fn ranges_round_out_to_ticks_and_fixed_ranges_stay() {
        let r = resolve(&Axis::linear("y"), Some([-187.0, 187.0]), true, 5);
        assert_eq!((r.lo, r.hi, r.step), (-200.0, 200.0, 100.0));
        assert_eq!(r.ticks, 5);
        // Near zero: from zero.
        let r = resolve(&Axis::linear("t"), Some([20.0, 2812.8]), false, 6);
        assert_eq!((r.lo, r.hi, r.step), (0.0, 2812.8, 500.0));
        let fixed = Axis::linear("x").range(-1.7, 3.8);
        let r = resolve(&fixed, Some([0.0, 1.0]), true, 5);
        assert_eq!((r.lo, r.hi), (-1.7, 3.8));
        // Log: whole decades (a hair wider, for plotters to label both ends).
        let r = resolve(&Axis::log("v"), Some([3e-3, 450.0]), true, 10);
        assert!((r.lo / 1e-3 - 1.0).abs() < 1e-6 && (r.hi / 1e3 - 1.0).abs() < 1e-6);
        assert_eq!(r.ticks, 7);
    }

    #[test]
    fn a_figure_holds_each_panel_with_its_plot_area_and_legend() {
        let panel = |n: usize| Panel {
            title: format!("panel {n}"),
            x: Axis::linear("t [s]"),
            y: Axis::log("v [m/s]"),
            series: vec![
                Series::level("limit", LIMIT, 10.0, [0.0, 9.0]),
                Series::new(
                    "data",
                    PALETTE[0],
                    Style::Marked(Marker::Triangle, 2),
                    vec![
                        (0.0, 0.5),
                        (1.0, f64::NAN),
                        (2.0, 0.01),
                        (3.0, 2.0),
                        (9.0, 0.1),
                    ],
                ),
            ],
            legend: n == 0,
        };
        let svg = figure(&[panel(0), panel(1), panel(2)], 2, (500, 240)).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<svg").count(), 1, "one document");
        for n in 0..3 {
            assert!(svg.contains(&format!("id=\"plot-area-{n}\"")), "{n}");
        }
        assert!(svg.contains("id=\"legend-0\"") && !svg.contains("id=\"legend-1\""));
        assert!(svg.contains(r#"width="1000" height="480""#));
    }
}
