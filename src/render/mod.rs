//! Pictures: a scene with its path region, clusters, persistence diagram and
//! plan, and bar charts of benchmark results, as SVG drawn with plotters.

mod chart;
mod picture;

pub use chart::{BarChart, LineChart, bar_chart, line_chart};
pub use picture::{PlanPicture, render_scene};

use crate::error::Error;

/// Disc outlines in the main panel have this many vertices (tests count them).
pub const DISC_VERTICES: usize = 48;
/// Disc outlines in the small multiples of a plan's states.
pub const THUMB_VERTICES: usize = 20;
/// Fill of the target disc.
pub const TARGET_RGB: (u8, u8, u8) = (214, 39, 40);
/// Fill of the path region.
pub const REGION_RGB: (u8, u8, u8) = (255, 221, 87);
/// Colours of clusters, pushes and planners, in order.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (31, 119, 180),
    (44, 160, 44),
    (148, 103, 189),
    (255, 127, 14),
    (23, 190, 207),
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
];

/// Maps a plotters error into ours.
pub(crate) fn draw_err<E: std::fmt::Debug>(e: E) -> Error {
    Error::Input(format!("drawing failed: {e:?}"))
}
