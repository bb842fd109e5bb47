//! PNG charts (plotters, DejaVu Sans built in, so no system fonts are needed): lines against
//! mission time, top and side views of runs, latency histograms.

use std::path::Path;

use nalgebra::Vector3;
use plotters::prelude::*;

use crate::Error;
use crate::error::ChartFault;
use crate::experiment::metrics::Series;

const SIZE: (u32, u32) = (1000, 600);
/// Okabe and Ito's colours, told apart by colour-blind readers too; lines past the fourth
/// take them again.
const COLOURS: [RGBColor; 4] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
];

/// Makes the charts' font available; call before drawing.
pub fn register_font() -> Result<(), Error> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| Error::Font)
}

/// What a drawing error of the chart at `path` becomes.
fn failed(path: &Path) -> impl Fn(ChartFault) -> Error + '_ {
    move |source| Error::Chart {
        path: path.to_path_buf(),
        source,
    }
}

/// A chart of lines on `root`: its caption, axes over `x` and `y`, and their labels.
type Lines<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn lines_chart<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
    (x, x_desc): (std::ops::Range<f64>, &str),
    (y, y_desc): (std::ops::Range<f64>, &str),
) -> Result<Lines<'a, 'b>, ChartFault> {
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 28))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 16))
        .draw()?;
    Ok(chart)
}

/// The legend of the lines drawn so far.
fn legend<'a, 'b: 'a>(chart: &mut Lines<'a, 'b>) -> Result<(), ChartFault> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
}

/// One line per planner against mission time, with an optional horizontal limit.
pub fn against_time(
    path: &Path,
    title: &str,
    y_label: &str,
    lines: &[(&str, &[(f64, f64)])],
    limit: Option<(&str, f64)>,
) -> Result<(), Error> {
    let fail = failed(path);
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(&fail)?;
    let points = lines.iter().flat_map(|(_, l)| l.iter());
    let t_max = points.clone().map(|p| p.0).fold(1.0, f64::max);
    let y_max = points
        .map(|p| p.1)
        .chain(limit.map(|l| l.1))
        .fold(1.0, f64::max)
        * 1.1;
    let mut chart = lines_chart(
        &root,
        title,
        (0.0..t_max, "mission time (s)"),
        (0.0..y_max, y_label),
    )
    .map_err(&fail)?;
    for ((name, line), colour) in lines.iter().zip(COLOURS.iter().copied().cycle()) {
        chart
            .draw_series(LineSeries::new(
                line.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(&fail)?
            .label(*name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    if let Some((name, value)) = limit {
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, value), (t_max, value)],
                8,
                6,
                BLACK.stroke_width(2),
            ))
            .map_err(&fail)?
            .label(name)
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    legend(&mut chart).map_err(&fail)?;
    root.present().map_err(&fail)
}

/// Which two axes a view shows.
#[derive(Debug, Clone, Copy)]
pub enum View {
    /// x right, y up.
    Top,
    /// x right, depth (z, positive down) down.
    Side,
}

impl View {
    fn project(self, p: &Vector3<f64>) -> (f64, f64) {
        match self {
            View::Top => (p.x, p.y),
            View::Side => (p.x, -p.z),
        }
    }

    fn labels(self) -> (&'static str, &'static str) {
        match self {
            View::Top => ("x (m)", "y (m)"),
            View::Side => ("x (m)", "-z, up (m)"),
        }
    }
}

/// One series against a swept parameter: `(x, least, median, greatest)` at each value.
pub type Spread = Vec<(f64, f64, f64, f64)>;

/// A figure against a swept parameter: for each named series, a line through the medians
/// and a bar from the least to the greatest value over the seeds at each parameter value
/// (`(x, least, median, greatest)`).
pub fn against_parameter(
    path: &Path,
    y_label: &str,
    x_label: &str,
    series: &[(String, Spread)],
) -> Result<(), Error> {
    let fail = failed(path);
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(&fail)?;
    let points = series.iter().flat_map(|(_, p)| p.iter());
    let x_min = points.clone().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let x_max = points
        .clone()
        .map(|p| p.0)
        .fold(f64::NEG_INFINITY, f64::max);
    let (x_min, x_max) = if x_min.is_finite() {
        let pad = ((x_max - x_min) * 0.1).max(0.5);
        (x_min - pad, x_max + pad)
    } else {
        (0.0, 1.0)
    };
    let y_max = points.map(|p| p.3).fold(1.0, f64::max) * 1.1;
    let mut chart = lines_chart(
        &root,
        y_label,
        (x_min..x_max, x_label),
        (0.0..y_max, y_label),
    )
    .map_err(&fail)?;
    for ((name, values), colour) in series.iter().zip(COLOURS) {
        chart
            .draw_series(LineSeries::new(
                values.iter().map(|p| (p.0, p.2)),
                colour.stroke_width(2),
            ))
            .map_err(&fail)?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart
            .draw_series(values.iter().map(|&(x, lo, mid, hi)| {
                ErrorBar::new_vertical(x, lo, mid, hi, colour.stroke_width(2), 10)
            }))
            .map_err(&fail)?;
    }
    legend(&mut chart).map_err(&fail)?;
    root.present().map_err(&fail)
}

/// One panel per run: the obstacles (grey), the trajectory and the tether when the
/// inspection ended.
pub fn views(
    path: &Path,
    view: View,
    obstacles: &[Vector3<f64>],
    runs: &[(&str, &Series)],
) -> Result<(), Error> {
    let fail = failed(path);
    let root =
        BitMapBackend::new(path, (SIZE.0 * runs.len() as u32 / 2 + 200, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(&fail)?;
    let every = obstacles
        .iter()
        .chain(runs.iter().flat_map(|(_, s)| s.trajectory.iter()))
        .map(|p| view.project(p));
    let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
    for (x, y) in every {
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    let pad = 0.3;
    let (x_range, y_range) = (lo.0 - pad..hi.0 + pad, lo.1 - pad..hi.1 + pad);
    let (x_label, y_label) = view.labels();
    for (area, (name, series)) in root.split_evenly((1, runs.len())).iter().zip(runs) {
        let mut chart = ChartBuilder::on(area)
            .caption(*name, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(x_range.clone(), y_range.clone())
            .map_err(&fail)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(&fail)?;
        chart
            .draw_series(
                obstacles
                    .iter()
                    .map(|p| Circle::new(view.project(p), 1, RGBColor(170, 170, 170).filled())),
            )
            .map_err(&fail)?;
        chart
            .draw_series(LineSeries::new(
                series.trajectory.iter().map(|p| view.project(p)),
                COLOURS[0].stroke_width(1),
            ))
            .map_err(&fail)?
            .label("trajectory")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], COLOURS[0].stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                series
                    .tether_at_inspection_end
                    .iter()
                    .map(|p| view.project(p)),
                RED.stroke_width(3),
            ))
            .map_err(&fail)?
            .label("tether at the last waypoint")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RED.stroke_width(3)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(&fail)?;
    }
    root.present().map_err(&fail)
}

/// Obstacle points for the views: voxel centres inside the map's surfaces, thinned to at
/// most `limit`.
pub fn obstacle_points(grid: &react_sdf::sdf::SdfGrid, limit: usize) -> Vec<Vector3<f64>> {
    let [nx, ny, _] = grid.dims.map(|d| d as usize);
    let inside: Vec<usize> = (0..grid.values.len())
        .filter(|&i| grid.values[i] < 0.0)
        .collect();
    let stride = inside.len().div_ceil(limit.max(1)).max(1);
    inside
        .into_iter()
        .step_by(stride)
        .map(|i| {
            let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
            Vector3::from(grid.origin)
                + Vector3::new(x as f64, y as f64, z as f64) * grid.voxel_size
        })
        .collect()
}

/// A histogram of `values` (µs) in `bins` equal bins, with the count on a log scale so the
/// tail shows.
pub fn histogram(path: &Path, title: &str, values: &[f64], bins: usize) -> Result<(), Error> {
    let fail = failed(path);
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(&fail)?;
    let max = values.iter().copied().fold(1.0, f64::max);
    let width = max / bins as f64;
    let mut counts = vec![0u64; bins];
    for v in values {
        counts[((v / width) as usize).min(bins - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 28))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..max, (1u64..top * 2).log_scale())
        .map_err(&fail)?;
    chart
        .configure_mesh()
        .x_desc("latency (µs)")
        .y_desc("ticks")
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(&fail)?;
    chart
        .draw_series(
            counts
                .iter()
                .enumerate()
                .filter(|(_, c)| **c > 0)
                .map(|(i, &c)| {
                    let x = i as f64 * width;
                    Rectangle::new([(x, 1), (x + width, c.max(1))], COLOURS[0].filled())
                }),
        )
        .map_err(&fail)?;
    root.present().map_err(&fail)
}
