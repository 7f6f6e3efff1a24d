//! Figures of the paper reproduction (`reports/fagan2012/`): grids of map panels on one
//! colour scale (strain fields at given strokes, Figs. 4 and 6; material lines, Fig. 7;
//! velocity in the corner, Fig. 9) and one force chart for several cases and both
//! methods (Fig. 8). PNG only, sized for the web.

use anyhow::Result;
use ecap_compare::field::{FieldMap, Grid};
use ecap_compare::figures::{FONT, Figure, draw_die, draw_map, e2s};
use ecap_scene::{Die, Vec2};
use plotters::coord::Shift;
use plotters::prelude::*;

const TITLE_H: u32 = 44;
const BAR_W: u32 = 190;
const X_LABEL: u32 = 38;
const Y_LABEL: u32 = 48;
const CAPTION: u32 = 26;
const MARGIN: u32 = 8;

/// The colour scale of a map figure (compare's, with its colour bar).
pub use ecap_compare::figures::ColourScale as Scale;

/// One map panel: a field on a grid, the billet outline, optional polylines, arrows and
/// highlighted cells.
#[derive(Default)]
pub struct MapPanel {
    /// Panel caption.
    pub title: String,
    /// The field (`None`: the message is shown instead).
    pub map: Option<FieldMap>,
    /// Shown when there is no map.
    pub empty_message: String,
    /// The billet outline (closed loop).
    pub outline: Vec<Vec2>,
    /// Polylines with colour and width (material lines, fitted directions).
    pub lines: Vec<(Vec<Vec2>, RGBColor, u32)>,
    /// Arrows: start point and vector, both mm.
    pub arrows: Vec<(Vec2, Vec2)>,
    /// Grid cells drawn in `highlight_colour` instead of the scale (e.g. near-stagnant material).
    pub highlight: Vec<bool>,
}

/// Panels in a grid of `cols` columns on one colour scale, die drawn in each.
pub struct MapGridFigure<'a> {
    /// Figure title.
    pub title: String,
    /// Panels, row-major.
    pub panels: Vec<MapPanel>,
    /// Columns.
    pub cols: usize,
    /// The shared colour scale.
    pub scale: Scale,
    /// Colour of highlighted cells.
    pub highlight_colour: RGBColor,
    /// The die.
    pub die: &'a Die,
    /// Per-panel dies, cycling over the panels (empty: `die` everywhere).
    pub dies: Vec<&'a Die>,
    /// Plotted region, mm.
    pub extent: [Vec2; 2],
    /// Width of one panel, px.
    pub panel_w: u32,
}

impl MapGridFigure<'_> {
    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.cols.max(1)).max(1)
    }

    fn panel_h(&self) -> u32 {
        let [lo, hi] = self.extent;
        let plot_w = (self.panel_w - Y_LABEL - 2 * MARGIN) as f64;
        let plot_h = plot_w * (hi[1] - lo[1]) / (hi[0] - lo[0]).max(1e-9);
        plot_h.round() as u32 + X_LABEL + CAPTION + 2 * MARGIN
    }

    /// A grid over the extent with about two pixels per cell (the same for every panel).
    pub fn grid(extent: [Vec2; 2], panel_w: u32) -> Grid {
        let plot_w = (panel_w - Y_LABEL - 2 * MARGIN) as f64;
        let spacing = (extent[1][0] - extent[0][0]) / (0.5 * plot_w);
        Grid::covering(extent, spacing, 400_000)
    }
}

impl Figure for MapGridFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (self.panel_w * self.cols as u32 + BAR_W, self.panel_h() * self.rows() as u32 + TITLE_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e2s)?;
        let (title, body) = root.split_vertically(TITLE_H);
        title.draw_text(&self.title, &(FONT, 20).into_text_style(&title), (10, 12)).map_err(e2s)?;
        let (maps, bar) = body.split_horizontally(self.panel_w * self.cols as u32);
        let areas = maps.split_evenly((self.rows(), self.cols));
        let [lo, hi] = self.extent;
        let die_ext = 1.5 * lo[0].abs().max(lo[1].abs()).max(hi[0].abs()).max(hi[1].abs());
        for (k, (panel, area)) in self.panels.iter().zip(areas.iter()).enumerate() {
            let die = if self.dies.is_empty() { self.die } else { self.dies[k % self.dies.len()] };
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FONT, 15))
                .margin(MARGIN)
                .x_label_area_size(X_LABEL)
                .y_label_area_size(Y_LABEL)
                .build_cartesian_2d(lo[0]..hi[0], lo[1]..hi[1])
                .map_err(e2s)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("x (mm)")
                .y_desc("y (mm)")
                .x_labels(6)
                .y_labels(6)
                .label_style((FONT, 12))
                .axis_desc_style((FONT, 13))
                .draw()
                .map_err(e2s)?;
            let hl = &panel.highlight;
            let colour = |k: usize, v: f64| {
                if hl.get(k).copied().unwrap_or(false) { self.highlight_colour } else { self.scale.colour(v) }
            };
            draw_map(&mut chart, panel.map.as_ref(), colour, &panel.empty_message, 14)?;
            if panel.outline.len() >= 3 {
                chart
                    .draw_series(LineSeries::new(
                        ecap_compare::figures::closed(&panel.outline),
                        RGBColor(60, 60, 60).stroke_width(1),
                    ))
                    .map_err(e2s)?;
            }
            for (l, c, w) in &panel.lines {
                chart
                    .draw_series(LineSeries::new(l.iter().map(|p| (p[0], p[1])), c.stroke_width(*w)))
                    .map_err(e2s)?;
            }
            for (p, v) in &panel.arrows {
                let len = (v[0] * v[0] + v[1] * v[1]).sqrt();
                if len <= 1e-9 {
                    continue;
                }
                let tip = [p[0] + v[0], p[1] + v[1]];
                let head = (0.35 * len).min(0.6);
                let (ux, uy) = (v[0] / len, v[1] / len);
                let (c, s) = (0.5f64.cos() * head, 0.5f64.sin() * head);
                let l1 = (tip[0] - c * ux + s * uy, tip[1] - c * uy - s * ux);
                let l2 = (tip[0] - c * ux - s * uy, tip[1] - c * uy + s * ux);
                let style = BLACK.stroke_width(1);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(p[0], p[1]), (tip[0], tip[1]), l1, (tip[0], tip[1]), l2],
                        style,
                    )))
                    .map_err(e2s)?;
            }
            draw_die(&mut chart, die, die_ext, false)?;
        }
        ecap_compare::figures::draw_colour_bar(&bar, &self.scale)
    }
}

/// A white-to-dark-blue sequential map for speeds, `t` in [0, 1].
pub fn speed_map(t: f64) -> RGBColor {
    const C: [(f64, f64, f64); 5] = [
        (250.0, 250.0, 250.0),
        (198.0, 219.0, 239.0),
        (107.0, 174.0, 214.0),
        (33.0, 113.0, 181.0),
        (8.0, 48.0, 107.0),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (C.len() - 1) as f64;
    let i = (x.floor() as usize).min(C.len() - 2);
    let f = x - i as f64;
    let m = |a: f64, b: f64| (a + f * (b - a)).round().clamp(0.0, 255.0) as u8;
    RGBColor(m(C[i].0, C[i + 1].0), m(C[i].1, C[i + 1].1), m(C[i].2, C[i + 1].2))
}
