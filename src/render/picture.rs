use glam::DVec2;
use plotters::prelude::*;
use serde_json::Value;

use super::{DISC_VERTICES, PALETTE, REGION_RGB, TARGET_RGB, THUMB_VERTICES, draw_err};
use crate::analysis::{Analysis, TopologyParams};
use crate::error::Result;
use crate::plan_file::{SavedAction, SavedPlan};
use crate::scene::{Config, Scene};
use crate::topology::Components;

/// What a picture shows of a plan: each push's waypoints and the state after it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanPicture {
    /// Arm tip waypoints of each push, in order.
    pub pushes: Vec<Vec<DVec2>>,
    /// The configuration after each push (reference physics), if recorded.
    pub states: Vec<Config>,
    /// Per push, `"jammed"` or `"stalled"` when the evaluator said so.
    pub marks: Vec<Option<&'static str>>,
    /// Per action, the obstacle a pick takes (`None` for a push).
    pub picks: Vec<Option<usize>>,
    /// The `scene_hash` of the scene the plan was made for, if recorded.
    pub scene_hash: Option<String>,
}

impl PlanPicture {
    /// Reads the `actions` of a `phpush solve --json` document.
    pub fn from_solve_json(doc: &Value) -> std::result::Result<Self, String> {
        Ok(Self::from_saved(&SavedPlan::from_value(doc.clone())?))
    }

    /// The picture of a saved plan.
    pub fn from_saved(plan: &SavedPlan) -> Self {
        PlanPicture {
            pushes: plan.actions.iter().map(SavedAction::points).collect(),
            states: plan.states(),
            marks: plan
                .actions
                .iter()
                .map(|a| {
                    if a.jammed {
                        Some("jammed")
                    } else if a.stalled {
                        Some("stalled")
                    } else {
                        None
                    }
                })
                .collect(),
            scene_hash: plan.scene_hash.clone(),
            picks: plan
                .actions
                .iter()
                .map(|a| a.grasp.map(|g| g.object))
                .collect(),
        }
    }
}

/// An action's legend line: "push k" or "pick k (obstacle i)", with the
/// evaluator's mark.
fn action_label(p: &PlanPicture, k: usize) -> String {
    let what = match p.picks.get(k).copied().flatten() {
        Some(i) => format!("pick {} (obstacle {i})", k + 1),
        None => format!("push {}", k + 1),
    };
    match p.marks.get(k).copied().flatten() {
        Some(m) => format!("{what} ({m})"),
        None => what,
    }
}

const MAIN_H: u32 = 640;
const THUMB_H: u32 = 260;
const WIDTH: u32 = 1400;

/// Draws `scene` as an SVG document: walls and open edge, obstacles and the
/// target, the path region, the clusters at `radius` (default: min R_{ν,h})
/// with the closest one's rectangle, the persistence diagram, and with a plan
/// its numbered sweeps and the state after each push.
pub fn render_scene(
    scene: &Scene,
    radius: Option<f64>,
    plan: Option<&PlanPicture>,
) -> Result<String> {
    let cfg = scene.config();
    let an = Analysis::new(scene, &cfg, &TopologyParams::default());
    let radius = radius.or_else(|| an.candidates.first().copied());
    let thumbs = plan.map_or(0, |p| p.states.len());
    let height = MAIN_H + if thumbs > 0 { THUMB_H } else { 0 };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let (top, bottom) = root.split_vertically(MAIN_H);
        let (left, right) = top.split_horizontally(WIDTH * 3 / 5);
        scene_panel(&left, scene, &cfg, &an, radius, plan)?;
        diagram_panel(&right, scene, &an, radius)?;
        if let Some(p) = plan.filter(|p| !p.states.is_empty()) {
            let cells = bottom.split_evenly((1, p.states.len().min(6)));
            for (k, (cell, state)) in cells.iter().zip(&p.states).enumerate() {
                let what = if p.picks.get(k).copied().flatten().is_some() {
                    "pick"
                } else {
                    "push"
                };
                thumb_panel(cell, scene, state, &format!("after {what} {}", k + 1))?;
            }
        }
        root.present().map_err(draw_err)?;
    }
    Ok(svg)
}

fn rgb(c: (u8, u8, u8)) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn disc(c: DVec2, r: f64, n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            (c.x + r * a.cos(), c.y + r * a.sin())
        })
        .collect()
}

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A chart with equal metres per pixel on both axes, the shelf and a margin in view.
fn shelf_chart<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    scene: &Scene,
    caption: &str,
    font: u32,
) -> Result<Chart<'a, 'b>> {
    let (d, w) = (scene.shelf.depth, scene.shelf.width);
    let (pw, ph) = area.dim_in_pixel();
    // The main panel keeps room left of the opening for its legend.
    let (x0, x1) = (if font > 14 { -0.42 } else { -0.06 }, d + 0.04);
    let (y0, y1) = (-0.04, w + 0.04);
    // Widen whichever span is short so metres per pixel match.
    let (sx, sy) = ((x1 - x0) / pw as f64, (y1 - y0) / ph as f64);
    let (xs, ys) = if sx > sy {
        let extra = (sx * ph as f64 - (y1 - y0)) / 2.0;
        ((x0, x1), (y0 - extra, y1 + extra))
    } else {
        let extra = (sy * pw as f64 - (x1 - x0)) / 2.0;
        ((x0 - extra, x1 + extra), (y0, y1))
    };
    ChartBuilder::on(area)
        .caption(caption, ("sans-serif", font))
        .margin(8)
        .x_label_area_size(if font > 14 { 36 } else { 0 })
        .y_label_area_size(if font > 14 { 48 } else { 0 })
        .build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)
        .map_err(draw_err)
}

fn walls(chart: &mut Chart, scene: &Scene, width: u32) -> Result<()> {
    let (d, w) = (scene.shelf.depth, scene.shelf.width);
    let wall = ShapeStyle::from(&BLACK).stroke_width(width);
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (d, 0.0), (d, w), (0.0, w)],
            wall,
        )))
        .map_err(draw_err)?
        .label("walls (S, back, N)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], wall));
    let open = ShapeStyle::from(&BLACK.mix(0.4)).stroke_width(1);
    let dashes: Vec<_> = (0..20)
        .map(|k| {
            let y = w * k as f64 / 20.0;
            PathElement::new(vec![(0.0, y), (0.0, y + w / 40.0)], open)
        })
        .collect();
    chart.draw_series(dashes).map_err(draw_err)?;
    Ok(())
}

fn scene_panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    scene: &Scene,
    cfg: &Config,
    an: &Analysis,
    radius: Option<f64>,
    plan: Option<&PlanPicture>,
) -> Result<()> {
    let r_txt = radius.map_or("whole region".into(), |r| format!("r = {r:.3} m"));
    let title = format!(
        "{}: path region, clusters at {r_txt}, φ = {:.3} rad",
        // XML cannot hold control characters, escaped or not.
        scene.name.replace(char::is_control, "\u{fffd}"),
        an.region.angle()
    );
    let mut chart = shelf_chart(area, scene, &title, 18)?;
    chart
        .configure_mesh()
        .x_desc("x, depth (m)")
        .y_desc("y, width (m)")
        .disable_mesh()
        .draw()
        .map_err(draw_err)?;
    walls(&mut chart, scene, 3)?;
    let poly: Vec<(f64, f64)> = an.region.polygon().iter().map(|p| (p.x, p.y)).collect();
    let region_fill = rgb(REGION_RGB).mix(0.45).filled();
    chart
        .draw_series(std::iter::once(Polygon::new(poly, region_fill)))
        .map_err(draw_err)?
        .label("path region Π(X)")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], region_fill));
    // Clusters of the region's obstacles at r, one colour each; others grey.
    let points: Vec<DVec2> = an.blockers.iter().map(|&i| cfg.obstacles[i]).collect();
    let comps = Components::at_radius(&points, radius.unwrap_or(f64::INFINITY));
    let mut colour = vec![RGBColor(190, 190, 190); cfg.obstacles.len()];
    for (g, members) in comps.groups.iter().enumerate() {
        for &k in members {
            colour[an.blockers[k]] = rgb(PALETTE[g % PALETTE.len()]);
        }
    }
    let r = scene.object_radius;
    for (i, p) in cfg.present() {
        let p = &p;
        chart
            .draw_series(std::iter::once(Polygon::new(
                disc(*p, r, DISC_VERTICES),
                colour[i].filled(),
            )))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{i}"),
                (p.x - 0.006, p.y + 0.008),
                ("sans-serif", 11),
            )))
            .map_err(draw_err)?;
    }
    let target = rgb(TARGET_RGB).filled();
    chart
        .draw_series(std::iter::once(Polygon::new(
            disc(cfg.target, r, DISC_VERTICES),
            target,
        )))
        .map_err(draw_err)?
        .label("target")
        .legend(move |(x, y)| Circle::new((x + 9, y), 5, target));
    chart
        .draw_series(std::iter::once(Text::new(
            "target",
            (cfg.target.x - 0.02, cfg.target.y - r - 0.02),
            ("sans-serif", 13),
        )))
        .map_err(draw_err)?;
    let closest = comps.closest(&points, an.region.gripper);
    if let Some(rect) = closest.and_then(|m| crate::topology::crccc(&points, m, &an.region.frame)) {
        let corners = [
            (rect.min.x, rect.min.y),
            (rect.max.x, rect.min.y),
            (rect.max.x, rect.max.y),
            (rect.min.x, rect.max.y),
            (rect.min.x, rect.min.y),
        ];
        let path: Vec<(f64, f64)> = corners
            .iter()
            .map(|&(x, y)| an.region.frame.to_world(DVec2::new(x, y)))
            .map(|p| (p.x, p.y))
            .collect();
        let style = ShapeStyle::from(&BLACK).stroke_width(2);
        chart
            .draw_series(std::iter::once(PathElement::new(path, style)))
            .map_err(draw_err)?
            .label("R(X, r): rectangle of the closest cluster")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
    }
    if let Some(p) = plan {
        for (k, wps) in p.pushes.iter().enumerate() {
            let c = rgb(PALETTE[k % PALETTE.len()]);
            let style = ShapeStyle::from(&c).stroke_width(3);
            chart
                .draw_series(LineSeries::new(wps.iter().map(|w| (w.x, w.y)), style))
                .map_err(draw_err)?
                .label(action_label(p, k))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
            // A pick rings the cylinder it takes, where it stood, and dots
            // the grasp.
            if let Some(&Some(object)) = p.picks.get(k) {
                let before = k.checked_sub(1).and_then(|i| p.states.get(i));
                let at = before.unwrap_or(cfg).obstacles.get(object).copied();
                if let (Some(c0), Some(g)) = (at, wps.get(1)) {
                    let ring = disc(c0, r + 0.006, DISC_VERTICES);
                    let closed = ring.iter().copied().chain(ring.first().copied());
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            closed.collect::<Vec<_>>(),
                            style,
                        )))
                        .map_err(draw_err)?;
                    chart
                        .draw_series(std::iter::once(Circle::new((g.x, g.y), 4, c.filled())))
                        .map_err(draw_err)?;
                }
            }
            // A jam or stall is marked with a cross where the sweep ends.
            let end = wps.len().checked_sub(2).and_then(|i| wps.get(i));
            if let (Some(m), Some(e)) = (p.marks.get(k).copied().flatten(), end) {
                let red = ShapeStyle::from(&RED).stroke_width(3);
                let d = 0.015;
                chart
                    .draw_series([
                        PathElement::new(vec![(e.x - d, e.y - d), (e.x + d, e.y + d)], red),
                        PathElement::new(vec![(e.x - d, e.y + d), (e.x + d, e.y - d)], red),
                    ])
                    .map_err(draw_err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        m.to_string(),
                        (e.x + d, e.y + d),
                        ("sans-serif", 16).into_font().color(&RED),
                    )))
                    .map_err(draw_err)?;
            }
            if let Some(w) = wps.get(2) {
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{}", k + 1),
                        (w.x + 0.01, w.y),
                        ("sans-serif", 16).into_font().color(&c),
                    )))
                    .map_err(draw_err)?;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

fn diagram_panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    scene: &Scene,
    an: &Analysis,
    radius: Option<f64>,
) -> Result<()> {
    let h = scene.min_gap();
    let top = an.deaths.iter().copied().fold(h, f64::max) * 1.25 + 0.02;
    let mut chart = ChartBuilder::on(area)
        .caption("H0 persistence diagram of the blockers", ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.01..top, 0.0..top)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("birth (m)")
        .y_desc("death (m)")
        .draw()
        .map_err(draw_err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (top, top)],
            BLACK.mix(0.3),
        )))
        .map_err(draw_err)?;
    let hline = |y: f64, c: RGBColor| {
        PathElement::new(
            vec![(-0.01, y), (top, y)],
            ShapeStyle::from(&c).stroke_width(1),
        )
    };
    let grey = RGBColor(120, 120, 120);
    chart
        .draw_series(std::iter::once(hline(h, grey)))
        .map_err(draw_err)?
        .label(format!("h = {h:.4} m"))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey));
    let blue = rgb(PALETTE[0]);
    chart
        .draw_series(
            an.deaths
                .iter()
                .map(|&d| Circle::new((0.0, d), 4, blue.filled())),
        )
        .map_err(draw_err)?
        .label("finite bars (0, d)")
        .legend(move |(x, y)| Circle::new((x + 9, y), 4, blue.filled()));
    let orange = rgb(PALETTE[3]);
    chart
        .draw_series(
            an.persistent
                .iter()
                .map(|&d| Circle::new((0.0, d), 8, orange.stroke_width(2))),
        )
        .map_err(draw_err)?
        .label("persistent radii R_ν")
        .legend(move |(x, y)| Circle::new((x + 9, y), 6, orange.stroke_width(2)));
    let green = rgb(PALETTE[1]);
    chart
        .draw_series(an.candidates.iter().map(|&d| hline(d, green)))
        .map_err(draw_err)?
        .label("candidates R_ν,h")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], green));
    if let Some(r) = radius {
        chart
            .draw_series(std::iter::once(Text::new(
                format!("drawn at r = {r:.3}"),
                (0.01, r + top * 0.02),
                ("sans-serif", 13),
            )))
            .map_err(draw_err)?;
    }
    if !an.blockers.is_empty() {
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                (0.0, top * 0.96),
                6,
                blue.filled(),
            )))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                "∞ (essential bar)",
                (0.006, top * 0.975),
                ("sans-serif", 13),
            )))
            .map_err(draw_err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

fn thumb_panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    scene: &Scene,
    state: &Config,
    title: &str,
) -> Result<()> {
    let mut chart = shelf_chart(area, scene, title, 14)?;
    walls(&mut chart, scene, 2)?;
    let region = crate::region::path_region(scene, state);
    let poly: Vec<(f64, f64)> = region.polygon().iter().map(|p| (p.x, p.y)).collect();
    chart
        .draw_series(std::iter::once(Polygon::new(
            poly,
            rgb(REGION_RGB).mix(0.35).filled(),
        )))
        .map_err(draw_err)?;
    let r = scene.object_radius;
    let grey = RGBColor(150, 150, 150).filled();
    chart
        .draw_series(
            state
                .present()
                .map(|(_, p)| Polygon::new(disc(p, r, THUMB_VERTICES), grey)),
        )
        .map_err(draw_err)?;
    chart
        .draw_series(std::iter::once(Polygon::new(
            disc(state.target, r, THUMB_VERTICES),
            rgb(TARGET_RGB).filled(),
        )))
        .map_err(draw_err)?;
    Ok(())
}
