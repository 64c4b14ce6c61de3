//! One panel of `neurosym-train plot`: a two-line title, axes in metres with a grid, the K
//! samples (or the per-person modes) of one model, the observed tracks and the ground truth, and a legend in the corner
//! with the fewest points.

use anyhow::Result;
use neurosym_core::modes::Mode;
use neurosym_core::track::Point;
use neurosym_core::window::SceneWindow;
use neurosym_nets::predictor::Prediction;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::plot_text::{FAMILY, TITLE_LINE, draw_title, tick};

/// What one panel shows.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    /// The window (observed and future frames).
    pub window: &'a SceneWindow,
    /// Observed frames.
    pub obs_len: usize,
    /// The model's K samples.
    pub prediction: &'a Prediction,
    /// The samples' colour.
    pub colour: RGBColor,
    /// Title lines (model and window; its scores).
    pub title: Vec<String>,
    /// The samples' legend entry.
    pub samples_label: String,
    /// Lower-left and upper-right corner of the data to show (metres); widened to the plot's
    /// aspect so that a metre is as long along x as along y.
    pub viewport: (Point, Point),
    /// Per agent, the modes to draw instead of the samples (line width and opacity grow with
    /// the confidence); `None` draws the samples.
    pub modes: Option<Vec<Vec<Mode>>>,
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Outer margin of a panel, pixels.
const MARGIN: u32 = 6;
/// Height of the tick labels and the x axis description under the plot, pixels.
const X_LABEL_AREA: u32 = 36;
/// Width of the tick labels and the y axis description left of the plot, pixels.
const Y_LABEL_AREA: u32 = 48;
/// The ground truth's colour.
const GREEN: RGBColor = RGBColor(44, 160, 44);

/// Draws `panel` into `area`.
pub fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let inner = area.margin(MARGIN, MARGIN, MARGIN, MARGIN);
    let title_height = panel.title.len() as u32 * TITLE_LINE + 6;
    let (title_area, chart_area) = inner.split_vertically(title_height);
    draw_title(&title_area, &panel.title)?;
    let (w, h) = chart_area.dim_in_pixel();
    let plot_px = (
        w.saturating_sub(Y_LABEL_AREA + MARGIN).max(1),
        h.saturating_sub(X_LABEL_AREA).max(1),
    );
    let (lo, hi) = fit_aspect(panel.viewport, plot_px);
    let mut chart = ChartBuilder::on(&chart_area)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .margin_right(MARGIN)
        .build_cartesian_2d(lo[0]..hi[0], lo[1]..hi[1])?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .max_light_lines(1)
        .label_style((FAMILY, 11))
        .axis_desc_style((FAMILY, 12))
        .bold_line_style(RGBColor(210, 210, 210))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    match &panel.modes {
        Some(modes) => draw_modes(&mut chart, panel, modes)?,
        None => draw_samples(&mut chart, panel)?,
    }
    draw_tracks(&mut chart, panel)?;
    chart
        .configure_series_labels()
        .position(emptiest_corner(&panel_points(panel), (lo, hi)))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .label_font((FAMILY, 11))
        .draw()?;
    Ok(())
}

/// The K samples of every agent, from its last observed position, as thin translucent lines;
/// the first one carries the legend entry.
fn draw_samples<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, panel: &Panel) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (w, pred) = (panel.window, panel.prediction);
    let style = panel.colour.mix(0.35).stroke_width(1);
    for a in 0..w.num_agents() {
        for s in 0..pred.samples {
            let start = w.pos(panel.obs_len - 1, a);
            let path = (0..pred.horizon).map(|t| pred.at(s, t, a));
            draw_path(chart, panel, start, path, style, a == 0 && s == 0)?;
        }
    }
    Ok(())
}

/// Every agent's modes from its last observed position: width 1 + 5p pixels and opacity
/// 0.25 + 0.75p for confidence p, the confidence written at the end of modes of p ≥ 0.1.
fn draw_modes<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    modes: &[Vec<Mode>],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let w = panel.window;
    for (a, agent_modes) in modes.iter().enumerate() {
        let start = w.pos(panel.obs_len - 1, a);
        for (i, mode) in agent_modes.iter().enumerate() {
            let p = mode.confidence;
            let style = panel
                .colour
                .mix(0.25 + 0.75 * p)
                .stroke_width(1 + (5.0 * p).round() as u32);
            let path = mode.path.iter().copied();
            draw_path(chart, panel, start, path, style, a == 0 && i == 0)?;
            if let (Some(end), true) = (mode.path.last(), p >= 0.1) {
                chart.draw_series(std::iter::once(Text::new(
                    format!("{p:.2}"),
                    (end[0], end[1]),
                    (FAMILY, 10).into_font().color(&BLACK),
                )))?;
            }
        }
    }
    Ok(())
}

/// One sample or mode: a line from `start` (the agent's last observed position) through `path`
/// in `style`; the `first` one carries the samples' legend entry.
fn draw_path<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    start: Point,
    path: impl Iterator<Item = Point>,
    style: ShapeStyle,
    first: bool,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let line = std::iter::once(start).chain(path).map(|q| (q[0], q[1]));
    let series = chart.draw_series(LineSeries::new(line, style))?;
    if first {
        let legend = panel.colour.stroke_width(2);
        series
            .label(panel.samples_label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], legend));
    }
    Ok(())
}

/// The observed tracks (black, a dot at the last observed position) and the ground-truth futures
/// (green), on top of the samples; the first agent's carry the legend entries.
fn draw_tracks<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, panel: &Panel) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (w, obs_len) = (panel.window, panel.obs_len);
    for a in 0..w.num_agents() {
        let gt = (obs_len - 1..w.seq_len())
            .map(|t| w.pos(t, a))
            .map(|q| (q[0], q[1]));
        let gt = chart.draw_series(LineSeries::new(gt, GREEN.stroke_width(3)))?;
        if a == 0 {
            gt.label("ground truth")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], GREEN.stroke_width(3)));
        }
        let obs = (0..obs_len).map(|t| w.pos(t, a)).map(|q| (q[0], q[1]));
        let obs = chart.draw_series(LineSeries::new(obs, BLACK.stroke_width(3)))?;
        if a == 0 {
            obs.label("observed")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.stroke_width(3)));
        }
        let last = w.pos(obs_len - 1, a);
        chart.draw_series(std::iter::once(Circle::new(
            (last[0], last[1]),
            4,
            BLACK.filled(),
        )))?;
    }
    Ok(())
}

/// Every point the panel draws.
fn panel_points(panel: &Panel) -> Vec<Point> {
    panel
        .window
        .positions
        .iter()
        .chain(&panel.prediction.positions)
        .copied()
        .collect()
}

/// `viewport` widened along x or y, about its centre, so that its aspect is that of `px`
/// (width, height in pixels): equal metres per pixel on both axes.
pub fn fit_aspect((lo, hi): (Point, Point), px: (u32, u32)) -> (Point, Point) {
    let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
    let per_px = (w / px.0 as f64).max(h / px.1 as f64);
    let (w, h) = (per_px * px.0 as f64, per_px * px.1 as f64);
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    (
        [c[0] - w / 2.0, c[1] - h / 2.0],
        [c[0] + w / 2.0, c[1] + h / 2.0],
    )
}

/// The corner of `(lo, hi)` whose quarter-sized box (a third of each side) holds the fewest of
/// `points`; the first of upper left, upper right, lower left, lower right on ties.
pub fn emptiest_corner(points: &[Point], (lo, hi): (Point, Point)) -> SeriesLabelPosition {
    let (third_x, third_y) = ((hi[0] - lo[0]) / 3.0, (hi[1] - lo[1]) / 3.0);
    let corners = [
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::LowerLeft, false, false),
        (SeriesLabelPosition::LowerRight, true, false),
    ];
    let count = |right: bool, upper: bool| {
        points
            .iter()
            .filter(|p| {
                let in_x = if right {
                    p[0] > hi[0] - third_x
                } else {
                    p[0] < lo[0] + third_x
                };
                let in_y = if upper {
                    p[1] > hi[1] - third_y
                } else {
                    p[1] < lo[1] + third_y
                };
                in_x && in_y
            })
            .count()
    };
    let mut best = (SeriesLabelPosition::UpperLeft, usize::MAX);
    for (pos, right, upper) in corners {
        let n = count(right, upper);
        if n < best.1 {
            best = (pos, n);
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_aspect_widens_the_short_side_about_the_centre() {
        // A 4 m square in a 200 x 100 px plot becomes 8 m wide, 4 m high.
        let (lo, hi) = fit_aspect(([0.0, 0.0], [4.0, 4.0]), (200, 100));
        assert_eq!((lo, hi), ([-2.0, 0.0], [6.0, 4.0]));
        // And 4 m wide, 8 m high in a 100 x 200 px plot.
        let (lo, hi) = fit_aspect(([0.0, 0.0], [4.0, 4.0]), (100, 200));
        assert_eq!((lo, hi), ([0.0, -2.0], [4.0, 6.0]));
    }

    #[test]
    fn the_legend_goes_to_the_corner_without_points() {
        let view = ([0.0, 0.0], [9.0, 9.0]);
        let upper_left = [0.5, 8.5];
        let upper_right = [8.5, 8.5];
        let lower_left = [0.5, 0.5];
        let lower_right = [8.5, 0.5];
        let pos = |pts: &[Point]| emptiest_corner(pts, view);
        use SeriesLabelPosition::*;
        assert_eq!(pos(&[upper_left, lower_left, lower_right]), UpperRight);
        assert_eq!(pos(&[upper_left, upper_right, lower_right]), LowerLeft);
        assert_eq!(pos(&[upper_right, lower_left, upper_left]), LowerRight);
        assert_eq!(
            pos(&[upper_right, lower_left, lower_right, [4.5, 4.5]]),
            UpperLeft
        );
    }
}
