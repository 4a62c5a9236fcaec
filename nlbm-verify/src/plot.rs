//! Figures with plotters, drawn from the run's CSV tables alone. Text is
//! rendered with the embedded DejaVu Sans font (no system fonts needed).

use crate::error::Error;
use crate::io::Table;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Once;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Style {
    /// A line.
    Line,
    /// Markers.
    Points,
    /// A dashed-looking thin line with markers.
    LinePoints,
}

/// One curve: column `y` against column `x` of `table`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// CSV path relative to the output folder.
    pub table: String,
    /// Column of abscissae.
    pub x: String,
    /// Column of ordinates.
    pub y: String,
    /// Legend.
    pub label: String,
    /// Drawing style.
    pub style: Style,
}

/// One colour map panel: column `value` at points (`x`, `y`) of a table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Panel {
    /// Column of values.
    pub value: String,
    /// Panel title.
    pub title: String,
}

/// A figure to render.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Figure {
    /// Curves on shared axes.
    Lines {
        /// PNG path relative to the output folder.
        file: String,
        /// Caption.
        title: String,
        /// Axis labels, with units.
        x_label: String,
        /// Axis labels, with units.
        y_label: String,
        /// Plot log10 of x.
        log_x: bool,
        /// Plot log10 of y.
        log_y: bool,
        /// Curves.
        series: Vec<Series>,
    },
    /// Colour maps side by side on a shared colour scale.
    Maps {
        /// PNG path relative to the output folder.
        file: String,
        /// Caption.
        title: String,
        /// CSV path relative to the output folder.
        table: String,
        /// Column of x.
        x: String,
        /// Column of y.
        y: String,
        /// Axis labels, with units.
        x_label: String,
        /// Axis labels, with units.
        y_label: String,
        /// Colour-scale label, with unit.
        unit: String,
        /// One panel per value column.
        panels: Vec<Panel>,
    },
}

impl Figure {
    /// The PNG path relative to the output folder.
    pub fn file(&self) -> &str {
        match self {
            Figure::Lines { file, .. } | Figure::Maps { file, .. } => file,
        }
    }

    /// The caption.
    pub fn title(&self) -> &str {
        match self {
            Figure::Lines { title, .. } | Figure::Maps { title, .. } => title,
        }
    }
}

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // the embedded font is valid TrueType; a failure here would only
        // lose text, never a number
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

type Err = Error;

/// A drawing library's error, in its own words.
fn e<E: std::fmt::Debug>(x: E) -> Err {
    Error::Draw(format!("{x:?}"))
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// Draws `fig` into `out/<fig.file>` from the tables under `out`.
///
/// # Errors
/// A missing table or column, or a drawing error.
pub fn draw(fig: &Figure, out: &Path) -> Result<(), Err> {
    register_font();
    let mut tables: HashMap<String, Table> = HashMap::new();
    let mut load = |rel: &str| -> Result<Table, Err> {
        if let Some(t) = tables.get(rel) {
            return Ok(t.clone());
        }
        let t = Table::read(&out.join(rel))?;
        tables.insert(rel.to_string(), t.clone());
        Ok(t)
    };
    match fig {
        Figure::Lines {
            file,
            title,
            x_label,
            y_label,
            log_x,
            log_y,
            series,
        } => {
            let mut data = Vec::new();
            for s in series {
                let t = load(&s.table)?;
                data.push(line_points(&t, s, *log_x, *log_y)?);
            }
            let axes = Axes {
                title,
                x_label: &axis_label(x_label, *log_x),
                y_label: &axis_label(y_label, *log_y),
            };
            written(&out.join(file), |tmp| draw_lines(tmp, &axes, series, &data))
        }
        Figure::Maps {
            file,
            title,
            table,
            x,
            y,
            x_label,
            y_label,
            unit,
            panels,
        } => {
            let t = load(table)?;
            let grid = Grid::of(&t, x, y, panels)?;
            let axes = Axes {
                title,
                x_label,
                y_label,
            };
            written(&out.join(file), |tmp| {
                draw_maps(tmp, &axes, unit, panels, &grid)
            })
        }
    }
}

/// The title and axis labels of a figure.
struct Axes<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
}

/// `label`, as `log10 label` on a log axis.
fn axis_label(label: &str, log: bool) -> String {
    if log {
        format!("log10 {label}")
    } else {
        label.to_string()
    }
}

/// Draws into a temporary file beside `path` with `paint`, then renames it
/// into place: the figure is written whole or not at all.
fn written(path: &Path, paint: impl FnOnce(&Path) -> Result<(), Err>) -> Result<(), Err> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(e)?;
    }
    let tmp = path.with_extension("partial.png");
    paint(&tmp)?;
    std::fs::rename(&tmp, path).map_err(e)
}

/// The finite points `(x, y)` of a series (log10 on a log axis; a value
/// that is not positive there is left out).
fn line_points(t: &Table, s: &Series, log_x: bool, log_y: bool) -> Result<Vec<(f64, f64)>, Err> {
    let tr = |v: f64, log: bool| {
        if log {
            if v > 0.0 {
                v.log10()
            } else {
                f64::NAN
            }
        } else {
            v
        }
    };
    let xs = t.column(&s.x)?;
    let ys = t.column(&s.y)?;
    Ok(xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (tr(*x, log_x), tr(*y, log_y)))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect())
}

/// The axis ranges of the points `data`, padded by 5 %.
fn line_ranges(data: &[Vec<(f64, f64)>]) -> ((f64, f64), (f64, f64)) {
    let all: Vec<&(f64, f64)> = data.iter().flatten().collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in &all {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    if all.is_empty() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = |a: f64, b: f64| {
        let d = if b > a {
            0.05 * (b - a)
        } else {
            0.5 * a.abs().max(1e-12)
        };
        (a - d, b + d)
    };
    (pad(x0, x1), pad(y0, y1))
}

/// A line plot of `series` (points `data`) into `tmp`.
fn draw_lines(
    tmp: &Path,
    axes: &Axes,
    series: &[Series],
    data: &[Vec<(f64, f64)>],
) -> Result<(), Err> {
    let ((x0, x1), (y0, y1)) = line_ranges(data);
    let root = BitMapBackend::new(tmp, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(axes.title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(axes.x_label)
        .y_desc(axes.y_label)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    for (k, (s, pts)) in series.iter().zip(data).enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        match s.style {
            Style::Line => {
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                    .map_err(e)?
                    .label(&s.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
            Style::Points | Style::LinePoints => {
                if s.style == Style::LinePoints {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), c.stroke_width(1)))
                        .map_err(e)?;
                }
                chart
                    .draw_series(pts.iter().map(|p| Circle::new(*p, 4, c.filled())))
                    .map_err(e)?
                    .label(&s.label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
}

/// The cells of a map figure: centres, values per panel, cell size and
/// the common colour range.
struct Grid {
    xs: Vec<f64>,
    ys: Vec<f64>,
    vals: Vec<Vec<f64>>,
    /// Distinct finite centres along x and y, sorted.
    ux: Vec<f64>,
    uy: Vec<f64>,
    dx: f64,
    dy: f64,
    vmin: f64,
    vmax: f64,
}

impl Grid {
    fn of(t: &Table, x: &str, y: &str, panels: &[Panel]) -> Result<Self, Err> {
        let xs = t.column(x)?;
        let ys = t.column(y)?;
        let vals: Vec<Vec<f64>> = panels
            .iter()
            .map(|p| t.column(&p.value))
            .collect::<Result<_, _>>()?;
        let uniq = |v: &[f64]| {
            let mut u: Vec<f64> = v.iter().copied().filter(|c| c.is_finite()).collect();
            u.sort_by(f64::total_cmp);
            u.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            u
        };
        let (ux, uy) = (uniq(&xs), uniq(&ys));
        let dx = if ux.len() > 1 { ux[1] - ux[0] } else { 1.0 };
        let dy = if uy.len() > 1 { uy[1] - uy[0] } else { 1.0 };
        let finite = vals.iter().flatten().copied().filter(|v| v.is_finite());
        let (vmin, vmax) = finite.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        let (vmin, vmax) = if vmin < vmax {
            (vmin, vmax)
        } else {
            (vmin - 1.0, vmin + 1.0)
        };
        Ok(Self {
            xs,
            ys,
            vals,
            ux,
            uy,
            dx,
            dy,
            vmin,
            vmax,
        })
    }

    /// The plotted ranges: the centres' extent plus half a cell.
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        (
            (
                self.ux.first().copied().unwrap_or(0.0) - self.dx / 2.0,
                self.ux.last().copied().unwrap_or(1.0) + self.dx / 2.0,
            ),
            (
                self.uy.first().copied().unwrap_or(0.0) - self.dy / 2.0,
                self.uy.last().copied().unwrap_or(1.0) + self.dy / 2.0,
            ),
        )
    }
}

/// Maps side by side, one per panel, with a colour bar of `unit`, into
/// `tmp`.
fn draw_maps(tmp: &Path, axes: &Axes, unit: &str, panels: &[Panel], g: &Grid) -> Result<(), Err> {
    let w = 520 * panels.len() as u32 + 120;
    let root = BitMapBackend::new(tmp, (w, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(axes.title, ("sans-serif", 22)).map_err(e)?;
    let (maps, bar) = root.split_horizontally(w - 120);
    let areas = maps.split_evenly((1, panels.len()));
    let ((x0, x1), (y0, y1)) = g.ranges();
    let (dx, dy) = (g.dx, g.dy);
    for ((area, p), v) in areas.iter().zip(panels).zip(&g.vals) {
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, ("sans-serif", 17))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(axes.x_label)
            .y_desc(axes.y_label)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(e)?;
        chart
            .draw_series(
                g.xs.iter()
                    .zip(&g.ys)
                    .zip(v)
                    .filter(|((_, _), c)| c.is_finite())
                    .map(|((xc, yc), c)| {
                        let col = ViridisRGB.get_color_normalized(*c, g.vmin, g.vmax);
                        Rectangle::new(
                            [
                                (xc - dx / 2.0, yc - dy / 2.0),
                                (xc + dx / 2.0, yc + dy / 2.0),
                            ],
                            col.filled(),
                        )
                    }),
            )
            .map_err(e)?;
    }
    colour_bar(&bar, unit, g.vmin, g.vmax)?;
    root.present().map_err(e)
}

/// The colour bar of a map figure, `vmin..vmax` in `unit`.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    unit: &str,
    vmin: f64,
    vmax: f64,
) -> Result<(), Err> {
    let mut cb = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(40)
        .margin_right(10)
        .y_label_area_size(70)
        .caption(unit, ("sans-serif", 13))
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(e)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(e)?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = vmin + (vmax - vmin) * k as f64 / steps as f64;
        let b = vmin + (vmax - vmin) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            ViridisRGB.get_color_normalized(a, vmin, vmax).filled(),
        )
    }))
    .map_err(e)?;
    Ok(())
}
