//! The report files of a bench run: the table as Markdown and the bar
//! charts of the paper's Figs. 10–12, with a robustness chart when the run
//! covers several noise levels, and the page that holds them all with the
//! plans ([`report_page`](super::report_page)).

use std::collections::HashMap;
use std::path::Path;

use crate::error::Result;
use crate::output::write_file;
use crate::render::{BarChart, LineChart, bar_chart, line_chart};
use crate::report::SolveReport;

use super::calibration::{Calibration, calibration_markdown};
use super::page::{PageScene, report_page};
use super::summary::{Row, table_markdown};

/// A chart's file stem, title, y label, the axis' top where it has one,
/// and the value it takes from a row.
type ChartSpec = (
    &'static str,
    &'static str,
    &'static str,
    Option<f64>,
    fn(&Row) -> Option<f64>,
);

/// Writes DIR/report.md and the four bar charts of the paper's Figs. 10–12,
/// with the calibration of `plan_probability_3d` where there is one, and
/// DIR/report.html: all of it with a card per line of `lines` (`rows` is
/// their table; `scenes` maps a line's `scene` to its scene).
pub fn write_report(
    dir: &Path,
    rows: &[Row],
    planners: &[String],
    calibration: Option<&Calibration>,
    lines: &[SolveReport],
    scenes: &HashMap<String, PageScene>,
) -> Result<()> {
    crate::output::make_folder(dir)?;
    let mut folders: Vec<String> = rows.iter().map(|r| r.folder.clone()).collect();
    folders.dedup();
    let series: Vec<String> = planners
        .iter()
        .filter(|p| rows.iter().any(|r| &r.planner == *p))
        .cloned()
        .collect();
    let charts: [ChartSpec; 4] = [
        ("success", "Success rate", "success (%)", Some(100.0), |r| {
            Some(100.0 * r.success_rate)
        }),
        (
            "actions",
            "Mean actions over successes",
            "pushes",
            None,
            |r| r.mean_actions,
        ),
        (
            "planning",
            "Mean planning time",
            "planning time (s)",
            None,
            |r| Some(r.mean_planning_s),
        ),
        (
            "execution",
            "Mean execution time over successes",
            "execution time (s)",
            None,
            |r| r.mean_execution_s,
        ),
    ];
    let mut md = format!("# Benchmark report\n\n{}\n", table_markdown(rows));
    let mut svgs: Vec<(String, String)> = Vec::new();
    for (file, title, y_label, y_max, value) in charts {
        let values = folders
            .iter()
            .map(|f| {
                series
                    .iter()
                    .map(|p| {
                        rows.iter()
                            .find(|r| &r.folder == f && &r.planner == p)
                            .and_then(value)
                    })
                    .collect()
            })
            .collect();
        let chart = BarChart {
            title: title.into(),
            y_label: y_label.into(),
            groups: folders.clone(),
            series: series.clone(),
            values,
            y_max,
        };
        let path = dir.join(format!("{file}.svg"));
        let svg = bar_chart(&chart)?;
        write_file(&path, svg.as_bytes())?;
        svgs.push((title.into(), svg));
        md += &format!("\n![{title}]({file}.svg)\n");
    }
    if let Some(chart) = robustness_chart(rows, planners) {
        let path = dir.join("robustness.svg");
        let svg = line_chart(&chart)?;
        write_file(&path, svg.as_bytes())?;
        svgs.push((chart.title.clone(), svg));
        md += "\n![Success against noise](robustness.svg)\n";
    }
    if let Some(c) = calibration {
        let path = dir.join("calibration.svg");
        let chart = calibration_chart(c);
        let svg = line_chart(&chart)?;
        write_file(&path, svg.as_bytes())?;
        svgs.push((chart.title.clone(), svg));
        md += &format!(
            "\n![Predicted against observed success](calibration.svg)\n\n{}",
            calibration_markdown(c)
        );
    }
    let path = dir.join("report.md");
    write_file(&path, md.as_bytes())?;
    let page = dir.join("report.html");
    let html = report_page("phpush benchmark report", lines, rows, &svgs, scenes);
    write_file(&page, html.as_bytes())?;
    crate::log::note(
        "bench",
        format!("report: {} and {}", path.display(), page.display()),
    );
    Ok(())
}

/// Each bin's observed trial success against its mean `plan_probability_3d`,
/// beside the diagonal a calibrated prediction lies on.
fn calibration_chart(c: &Calibration) -> LineChart {
    let plans = c
        .bins
        .iter()
        .map(|b| (100.0 * b.predicted, 100.0 * b.observed))
        .collect();
    LineChart {
        title: "Predicted (plan_probability_3d) against observed success".into(),
        x_label: "predicted (%)".into(),
        y_label: "observed in trials (%)".into(),
        series: vec![
            ("calibrated".into(), vec![(0.0, 0.0), (100.0, 100.0)]),
            ("plans, by bin".into(), plans),
        ],
    }
}

/// Success against σ per planner, open and closed loop, over every folder
/// (weighted by scenes): the trials' success under noise, or the nominal
/// success where no trials ran (σ = 0, open loop). `None` unless the rows
/// cover more than one σ.
fn robustness_chart(rows: &[Row], planners: &[String]) -> Option<LineChart> {
    let mut sigmas: Vec<f64> = rows.iter().map(|r| r.sigma).collect();
    sigmas.sort_by(f64::total_cmp);
    sigmas.dedup();
    if sigmas.len() < 2 {
        return None;
    }
    let mut series = Vec::new();
    for p in planners {
        for closed in [false, true] {
            let pts: Vec<(f64, f64)> = sigmas
                .iter()
                .filter_map(|&s| {
                    let at: Vec<&Row> = rows
                        .iter()
                        .filter(|r| &r.planner == p && r.closed_loop == closed && r.sigma == s)
                        .collect();
                    let n: usize = at.iter().map(|r| r.scenes).sum();
                    let ok: f64 = at
                        .iter()
                        .map(|r| r.scenes as f64 * r.success_under_noise.unwrap_or(r.success_rate))
                        .sum();
                    (n > 0).then(|| (s * 1e3, 100.0 * ok / n as f64))
                })
                .collect();
            if !pts.is_empty() {
                let name = if closed {
                    format!("{p} (closed loop)")
                } else {
                    p.clone()
                };
                series.push((name, pts));
            }
        }
    }
    Some(LineChart {
        title: "Success under noise".into(),
        x_label: "σ_p = σ_a (mm)".into(),
        y_label: "success (%)".into(),
        series,
    })
}
