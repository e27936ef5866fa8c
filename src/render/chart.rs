use plotters::prelude::*;

use super::{PALETTE, draw_err};
use crate::error::Result;

/// A grouped bar chart: one group per scene folder, one bar per planner.
#[derive(Clone, Debug)]
pub struct BarChart {
    /// Title above the chart.
    pub title: String,
    /// Y axis label, with units.
    pub y_label: String,
    /// Group names (scene folders).
    pub groups: Vec<String>,
    /// Series names (planners), in legend order.
    pub series: Vec<String>,
    /// `values[group][series]`; `None` draws no bar.
    pub values: Vec<Vec<Option<f64>>>,
    /// The y axis' top, for values with one (a share's 100%); `None`: a
    /// little above the tallest bar.
    pub y_max: Option<f64>,
}

/// Height of the strip above a bar chart that holds its legend (px).
const LEGEND_STRIP: u32 = 40;

/// Draws `c` as an SVG document, planners side by side within each folder,
/// like the paper's Figs. 10–12.
pub fn bar_chart(c: &BarChart) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let root = root
            .titled(&c.title, ("sans-serif", 22))
            .map_err(draw_err)?;
        // The legend gets its own strip, so no bar runs under it and the
        // axis can end where the values do.
        let (strip, plot) = root.split_vertically(LEGEND_STRIP);
        let colours: Vec<RGBColor> = (0..c.series.len())
            .map(|s| {
                let (r, g, b) = PALETTE[s % PALETTE.len()];
                RGBColor(r, g, b)
            })
            .collect();
        draw_legend(&strip, &c.series, &colours)?;
        let tallest = c.values.iter().flatten().flatten().copied();
        let top = c
            .y_max
            .unwrap_or_else(|| tallest.fold(0.0, f64::max).max(1e-9) * 1.1);
        let slots = c.series.len() as u32 + 1;
        let width = c.groups.len() as u32 * slots;
        let mut chart = ChartBuilder::on(&plot)
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(0..width, 0.0..top)
            .map_err(draw_err)?;
        let groups = c.groups.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc("scene folder")
            .y_desc(&c.y_label)
            .x_labels(width as usize + 1)
            .x_label_formatter(&move |x: &u32| {
                // One label per group, under its middle bar.
                if x % slots == (slots - 1) / 2 {
                    groups
                        .get((x / slots) as usize)
                        .cloned()
                        .unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .draw()
            .map_err(draw_err)?;
        for (s, &colour) in colours.iter().enumerate() {
            let bars: Vec<Rectangle<(u32, f64)>> = c
                .values
                .iter()
                .enumerate()
                .filter_map(|(g, row)| {
                    let v = row.get(s).copied().flatten()?;
                    let x = g as u32 * slots + s as u32;
                    Some(Rectangle::new([(x, 0.0), (x + 1, v)], colour.filled()))
                })
                .collect();
            chart.draw_series(bars).map_err(draw_err)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(svg)
}

/// One row of swatches and names across `strip`.
fn draw_legend<DB: DrawingBackend>(
    strip: &DrawingArea<DB, plotters::coord::Shift>,
    names: &[String],
    colours: &[RGBColor],
) -> Result<()> {
    let (width, height) = strip.dim_in_pixel();
    let step = (width as i32 - 80) / names.len().max(1) as i32;
    let y = height as i32 / 2;
    for (i, (name, colour)) in names.iter().zip(colours).enumerate() {
        let x = 80 + i as i32 * step;
        strip
            .draw(&Rectangle::new(
                [(x, y - 6), (x + 14, y + 6)],
                colour.filled(),
            ))
            .map_err(draw_err)?;
        strip
            .draw(&Text::new(
                name.clone(),
                (x + 20, y - 8),
                ("sans-serif", 16),
            ))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// A line chart: one line of (x, y) points per series.
#[derive(Clone, Debug)]
pub struct LineChart {
    /// Title above the chart.
    pub title: String,
    /// X axis label, with units.
    pub x_label: String,
    /// Y axis label, with units.
    pub y_label: String,
    /// Series names and their points, sorted by x.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
}

/// Draws `c` as an SVG document, each series a line with marked points.
pub fn line_chart(c: &LineChart) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let points = c.series.iter().flat_map(|(_, p)| p.iter());
        let (x_max, y_max) = points.fold((0.0f64, 0.0f64), |(x, y), p| (x.max(p.0), y.max(p.1)));
        let mut chart = ChartBuilder::on(&root)
            .caption(&c.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..x_max.max(1e-9) * 1.05, 0.0..y_max.max(1e-9) * 1.1)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc(&c.x_label)
            .y_desc(&c.y_label)
            .draw()
            .map_err(draw_err)?;
        for (s, (name, pts)) in c.series.iter().enumerate() {
            let (r, g, b) = PALETTE[s % PALETTE.len()];
            let colour = RGBColor(r, g, b);
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
                .map_err(draw_err)?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 14, y)], colour));
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                .map_err(draw_err)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerLeft)
            .draw()
            .map_err(draw_err)?;
        root.present().map_err(draw_err)?;
    }
    Ok(svg)
}
