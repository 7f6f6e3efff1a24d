//! Figures of the colliding rings: each run's particles at its frame times coloured by
//! pressure (one scale for every run), and the rebound velocity and pieces over time.

use ecap_compare::figures::{ColourScale, FONT, Figure, diverging, draw_colour_bar, e2s};
use ecap_sph::rings::{RingsRun, RingsSample};
use plotters::coord::Shift;
use plotters::prelude::*;

const PANEL_W: u32 = 420;
const PANEL_H: u32 = 300;
const BAR_W: u32 = 190;
const TITLE_H: u32 = 40;
const COLUMNS: usize = 3;

/// One run's frames, three to a row, particles coloured by pressure.
pub struct RingsSnapshotFigure<'a> {
    /// The run.
    pub run: &'a RingsRun,
    /// Figure title.
    pub title: String,
    /// Colour range ±p_max, MPa.
    pub p_max: f64,
}

impl RingsSnapshotFigure<'_> {
    fn rows(&self) -> usize {
        self.run.frames.len().div_ceil(COLUMNS).max(1)
    }

    /// The plotted box: every frame's particles, padded, with equal x and y scales.
    fn extent(&self) -> ([f64; 2], [f64; 2]) {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in
            self.run.frames.iter().flat_map(|f| &f.position).filter(|p| p[0].is_finite() && p[1].is_finite())
        {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if !lo[0].is_finite() {
            return ([-1.0, 1.0], [-1.0, 1.0]);
        }
        let c = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let aspect = (PANEL_W - 70) as f64 / (PANEL_H - 80) as f64;
        let half_y = (0.5 * (hi[1] - lo[1])).max(0.5 * (hi[0] - lo[0]) / aspect) * 1.05;
        let half_x = half_y * aspect;
        ([c[0] - half_x, c[0] + half_x], [c[1] - half_y, c[1] + half_y])
    }
}

impl Figure for RingsSnapshotFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (PANEL_W * COLUMNS as u32 + BAR_W, PANEL_H * self.rows() as u32 + TITLE_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e2s)?;
        let (title, body) = root.split_vertically(TITLE_H);
        title.draw_text(&self.title, &(FONT, 18).into_text_style(&title), (12, 10)).map_err(e2s)?;
        let (maps, bar) = body.split_horizontally(PANEL_W * COLUMNS as u32);
        let scale = ColourScale {
            min: -self.p_max,
            max: self.p_max,
            map: diverging,
            label: "pressure (MPa, + compression)".into(),
        };
        let (xr, yr) = self.extent();
        let dot =
            (0.35 * self.run.spacing_mm * (PANEL_W - 70) as f64 / (xr[1] - xr[0])).clamp(1.0, 4.0) as i32;
        let areas = maps.split_evenly((self.rows(), COLUMNS));
        for (f, area) in self.run.frames.iter().zip(areas.iter()) {
            let mut chart = ChartBuilder::on(area)
                .caption(format!("t = {:.0} µs", 1e6 * f.time_s), (FONT, 16))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(40)
                .build_cartesian_2d(xr[0]..xr[1], yr[0]..yr[1])
                .map_err(e2s)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(5)
                .y_labels(5)
                .label_style((FONT, 12))
                .draw()
                .map_err(e2s)?;
            chart
                .draw_series(
                    f.position
                        .iter()
                        .zip(&f.pressure)
                        .filter(|(p, _)| p[0].is_finite())
                        .map(|(p, &pr)| Circle::new((p[0], p[1]), dot, scale.colour(pr).filled())),
                )
                .map_err(e2s)?;
        }
        draw_colour_bar(&bar, &scale)
    }
}

/// One run's history.
pub struct HistoryCurve<'a> {
    /// Variant name (legend).
    pub name: &'a str,
    /// Its samples.
    pub samples: &'a [RingsSample],
}

/// The left ring's velocity over its impact speed (left) and the pieces of both rings
/// (right) against time, one line per variant.
pub struct RingsHistoryFigure<'a> {
    /// The variants.
    pub curves: Vec<HistoryCurve<'a>>,
}

const LINE_COLOURS: [RGBColor; 4] =
    [RGBColor(44, 160, 44), RGBColor(214, 39, 40), RGBColor(31, 119, 180), RGBColor(255, 127, 14)];

impl Figure for RingsHistoryFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1300, 500)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e2s)?;
        let panels = root.split_evenly((1, 2));
        let t_max =
            self.curves.iter().flat_map(|c| c.samples.iter().map(|s| 1e6 * s.time_s)).fold(1e-9, f64::max);
        let pieces_max =
            self.curves.iter().flat_map(|c| c.samples.iter().map(|s| s.pieces)).max().unwrap_or(2);
        type Quantity = (&'static str, fn(&RingsSample) -> f64, (f64, f64), SeriesLabelPosition);
        let quantities: [Quantity; 2] = [
            (
                "left ring velocity / impact speed",
                |s| s.left_velocity_ratio,
                (-1.1, 1.1),
                SeriesLabelPosition::LowerLeft,
            ),
            (
                "pieces of both rings (2: whole)",
                |s| s.pieces as f64,
                (0.0, pieces_max as f64 + 1.0),
                SeriesLabelPosition::UpperLeft,
            ),
        ];
        for (area, (label, value, range, legend)) in panels.iter().zip(quantities) {
            let mut chart = ChartBuilder::on(area)
                .caption(label, (FONT, 18))
                .margin(14)
                .x_label_area_size(45)
                .y_label_area_size(55)
                .build_cartesian_2d(0.0..t_max, range.0..range.1)
                .map_err(e2s)?;
            chart
                .configure_mesh()
                .x_desc("time (µs)")
                .y_desc(label)
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .draw()
                .map_err(e2s)?;
            for (k, c) in self.curves.iter().enumerate() {
                let colour = LINE_COLOURS[k % LINE_COLOURS.len()];
                chart
                    .draw_series(LineSeries::new(
                        c.samples.iter().map(|s| (1e6 * s.time_s, value(s))),
                        colour.stroke_width(2),
                    ))
                    .map_err(e2s)?
                    .label(c.name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.85))
                .label_font((FONT, 13))
                .position(legend)
                .draw()
                .map_err(e2s)?;
        }
        Ok(())
    }
}
