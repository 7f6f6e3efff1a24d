//! The stability figure: the stroke each variant reached, coloured by outcome.

use ecap_compare::figures::{FONT, Figure, e2s};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One stability variant's bar.
#[derive(Clone, Debug)]
pub struct StabilityBar {
    /// Variant name.
    pub name: String,
    /// Stroke reached / stroke.
    pub fraction: f64,
    /// Outcome label: `completed` or the failure reason's first words.
    pub outcome: String,
    /// Whether it completed.
    pub completed: bool,
    /// Tip-height error against the baseline (completed runs).
    pub tip_error: Option<f64>,
}

/// Stroke reached per variant, horizontal bars coloured by outcome.
pub struct StabilityFigure {
    /// Case name for the title.
    pub case: String,
    /// The variants, top to bottom.
    pub bars: Vec<StabilityBar>,
}

const OUTCOME_COLOURS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

impl Figure for StabilityFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 120 + 42 * self.bars.len() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e2s)?;
        let n = self.bars.len().max(1);
        let mut outcomes: Vec<String> = Vec::new();
        for b in &self.bars {
            if !b.completed && !outcomes.contains(&b.outcome) {
                outcomes.push(b.outcome.clone());
            }
        }
        let mut chart = ChartBuilder::on(root)
            .caption(format!("{}: stroke reached by each stability variant", self.case), (FONT, 20))
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(230)
            .build_cartesian_2d(0.0..1.25f64, (0..n - 1).into_segmented())
            .map_err(e2s)?;
        let names: Vec<String> = self.bars.iter().map(|b| b.name.clone()).collect();
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_desc("stroke reached / stroke")
            .y_labels(n)
            .y_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) => names.get(n - 1 - *i).cloned().unwrap_or_default(),
                _ => String::new(),
            })
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .draw()
            .map_err(e2s)?;
        let green = RGBColor(44, 160, 44);
        let bar_colour = |b: &StabilityBar| {
            if b.completed {
                green
            } else {
                let k = outcomes.iter().position(|o| *o == b.outcome).unwrap_or(0);
                OUTCOME_COLOURS[k % OUTCOME_COLOURS.len()]
            }
        };
        for (k, b) in self.bars.iter().enumerate() {
            // First variant at the top.
            let i = n - 1 - k;
            let c = bar_colour(b);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(0.0, SegmentValue::Exact(i)), (b.fraction.clamp(0.0, 1.0), SegmentValue::Exact(i + 1))],
                    c.mix(0.85).filled(),
                )))
                .map_err(e2s)?;
            let text = match (b.completed, b.tip_error) {
                (true, Some(e)) => format!("completed, tip error {:.1} %", 100.0 * e),
                (true, None) => "completed".to_string(),
                (false, _) => format!("{:.0} %: {}", 100.0 * b.fraction, b.outcome),
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    text,
                    (b.fraction.clamp(0.0, 1.0) + 0.01, SegmentValue::CenterOf(i)),
                    (FONT, 12),
                )))
                .map_err(e2s)?;
        }
        Ok(())
    }
}
