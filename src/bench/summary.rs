//! The paper's table: one row per scene folder, planner and noise level.

use std::collections::{BTreeMap, HashSet};

use serde::Serialize;

use crate::report::SolveReport;

use super::keys::condition;

/// A σ that sorts, for grouping rows by noise level.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sigma(f64);

impl Eq for Sigma {}

impl PartialOrd for Sigma {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Sigma {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// One row of the paper's table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The scene folder.
    pub folder: String,
    /// The planner.
    pub planner: String,
    /// Noise (mm, σ_p/σ_a or one number) and loop of the runs, as [`condition`].
    pub condition: String,
    /// σ_p (m), for the robustness chart.
    pub sigma: f64,
    /// The trials replanned after every push.
    pub closed_loop: bool,
    /// Scenes in the row.
    pub scenes: usize,
    /// Success on the run's evaluator (`evaluator`).
    pub success_rate: f64,
    /// The evaluator that judged `success_rate`.
    pub evaluator: String,
    /// Success judged by rapier2d.
    pub success_2d: Option<f64>,
    /// Success judged by rapier3d.
    pub success_3d: Option<f64>,
    /// Share of plans on which the two verdicts agree.
    pub verdicts_agree: Option<f64>,
    /// Mean success rate of the trials under noise (when every line has them).
    pub success_under_noise: Option<f64>,
    /// Trials run per plan, when all lines ran the same number.
    pub trials: Option<u64>,
    /// Mean pushes over the successes.
    pub mean_actions: Option<f64>,
    /// Scenes of the folder that every planner of the table solved, at
    /// this noise level and loop.
    pub common_scenes: usize,
    /// Mean pushes over those scenes: planners compared on the same
    /// scenes, which `mean_actions` is not when one solves harder ones.
    pub mean_actions_common: Option<f64>,
    /// Mean planning time (s).
    pub mean_planning_s: f64,
    /// Median planning time (s).
    pub median_planning_s: f64,
    /// Mean simulated execution time over the successes (s).
    pub mean_execution_s: Option<f64>,
}

fn mean(xs: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, sum) = xs.fold((0usize, 0.0), |(n, s), x| (n + 1, s + x));
    (n > 0).then(|| sum / n as f64)
}

/// The table per scene folder and planner, in `planners` order (others
/// after them); lines without a folder are left out.
pub fn summarise(lines: &[SolveReport], planners: &[String]) -> Vec<Row> {
    type Group<'a> = Vec<&'a SolveReport>;
    let mut groups: BTreeMap<(String, usize, Sigma, String), Group> = BTreeMap::new();
    for l in lines {
        let Some(f) = &l.folder else { continue };
        let order = planners
            .iter()
            .position(|x| *x == l.planner)
            .unwrap_or(usize::MAX);
        let c = condition(l.noise, l.closed_loop);
        groups
            .entry((f.clone(), order, Sigma(l.noise.pose), c))
            .or_default()
            .push(l);
    }
    let common = solved_by_all(&groups);
    groups
        .into_iter()
        .map(|((folder, _, sigma, condition), g)| {
            let both = &common[&(folder.clone(), condition.clone())];
            row(folder, sigma.0, condition, &g, both)
        })
        .collect()
}

/// Per folder and condition, the scenes that every planner's group there
/// solved.
fn solved_by_all<'a>(
    groups: &BTreeMap<(String, usize, Sigma, String), Vec<&'a SolveReport>>,
) -> BTreeMap<(String, String), HashSet<&'a str>> {
    let mut common: BTreeMap<(String, String), HashSet<&'a str>> = BTreeMap::new();
    for ((folder, _, _, condition), g) in groups {
        let solved: HashSet<&str> = g
            .iter()
            .filter(|v| v.success)
            .map(|v| v.scene.as_str())
            .collect();
        common
            .entry((folder.clone(), condition.clone()))
            .and_modify(|c| c.retain(|s| solved.contains(s)))
            .or_insert(solved);
    }
    common
}

/// The row of one group; `both` holds the scenes every planner of its
/// folder and condition solved.
fn row(
    folder: String,
    sigma: f64,
    condition: String,
    g: &[&SolveReport],
    both: &HashSet<&str>,
) -> Row {
    let n = g.len() as f64;
    let ok: Vec<&&SolveReport> = g.iter().filter(|v| v.success).collect();
    let mut plan: Vec<f64> = g.iter().map(|v| v.planning_time_s).collect();
    plan.sort_by(f64::total_cmp);
    let share = |f: &dyn Fn(&SolveReport) -> bool| g.iter().filter(|v| f(v)).count() as f64 / n;
    let rates: Vec<f64> = g.iter().filter_map(|v| v.success_rate()).collect();
    let trials: HashSet<usize> = g
        .iter()
        .filter_map(|v| Some(v.trials.as_ref()?.trials))
        .collect();
    Row {
        condition,
        sigma,
        closed_loop: g[0].closed_loop,
        success_under_noise: (rates.len() == g.len())
            .then(|| mean(rates.into_iter()))
            .flatten(),
        trials: (trials.len() == 1)
            .then(|| trials.into_iter().next().map(|t| t as u64))
            .flatten(),
        evaluator: g[0].evaluator.clone(),
        success_2d: Some(share(&|v| v.verdicts.two_d.success)),
        success_3d: Some(share(&|v| v.verdicts.three_d.success)),
        verdicts_agree: Some(share(&|v| {
            v.verdicts.two_d.success == v.verdicts.three_d.success
        })),
        planner: g[0].planner.clone(),
        folder,
        scenes: g.len(),
        success_rate: ok.len() as f64 / n,
        mean_actions: mean(ok.iter().map(|v| v.actions.len() as f64)),
        common_scenes: both.len(),
        mean_actions_common: mean(
            g.iter()
                .filter(|v| both.contains(v.scene.as_str()))
                .map(|v| v.actions.len() as f64),
        ),
        mean_planning_s: mean(plan.iter().copied()).unwrap_or(0.0),
        median_planning_s: plan.get(plan.len() / 2).copied().unwrap_or(0.0),
        mean_execution_s: mean(ok.iter().map(|v| v.execution_time_s)),
    }
}

/// The table's column headers, in order; [`table_cells`] gives a row's
/// cells and the first three columns are text.
pub const TABLE_COLUMNS: [&str; 14] = [
    "folder",
    "planner",
    "noise (mm)",
    "scenes",
    "success",
    "3d",
    "2d",
    "verdicts agree",
    "success under noise",
    "mean actions",
    "actions where all solve",
    "mean planning (s)",
    "median planning (s)",
    "mean execution (s)",
];

/// A row's cells under [`TABLE_COLUMNS`]: each one's text and, where it
/// shows a number, that number (what the report page sorts by).
pub fn table_cells(r: &Row) -> [(String, Option<f64>); 14] {
    let opt = |v: Option<f64>, p: usize| (v.map_or("–".to_string(), |x| format!("{x:.p$}")), v);
    let pct = |v: Option<f64>| {
        (
            v.map_or("–".to_string(), |x| format!("{:.0}%", 100.0 * x)),
            v,
        )
    };
    let text = |s: &str| (s.to_string(), None);
    [
        text(&r.folder),
        text(&r.planner),
        text(&r.condition),
        (r.scenes.to_string(), Some(r.scenes as f64)),
        (
            format!("{:.0}% ({})", 100.0 * r.success_rate, r.evaluator),
            Some(r.success_rate),
        ),
        pct(r.success_3d),
        pct(r.success_2d),
        pct(r.verdicts_agree),
        match (r.success_under_noise, r.trials) {
            (Some(x), Some(k)) => (format!("{:.0}% ({k} trials)", 100.0 * x), Some(x)),
            (x, _) => pct(x),
        },
        opt(r.mean_actions, 2),
        (
            r.mean_actions_common.map_or("–".to_string(), |x| {
                format!("{x:.2} ({})", r.common_scenes)
            }),
            r.mean_actions_common,
        ),
        opt(Some(r.mean_planning_s), 3),
        opt(Some(r.median_planning_s), 3),
        opt(r.mean_execution_s, 1),
    ]
}

/// The table as Markdown text.
pub fn table_markdown(rows: &[Row]) -> String {
    let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
    let mut out = line(TABLE_COLUMNS.iter().map(|c| c.to_string()).collect());
    let align: Vec<&str> = (0..TABLE_COLUMNS.len())
        .map(|k| if k < 3 { "---" } else { "---:" })
        .collect();
    out += &format!("|{}|\n", align.join("|"));
    for r in rows {
        out += &line(table_cells(r).into_iter().map(|c| c.0).collect());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A results line for `scene` by `planner`: solved in `pushes` pushes,
    /// or failed.
    fn line(scene: &str, planner: &str, pushes: Option<usize>) -> SolveReport {
        let mut v: serde_json::Value =
            serde_json::from_str(include_str!("../../tests/data/result_line.json")).unwrap();
        let push = v["actions"][0].clone();
        v["scene"] = scene.into();
        v["planner"] = planner.into();
        v["success"] = pushes.is_some().into();
        v["actions"] = vec![push; pushes.unwrap_or(1)].into();
        serde_json::from_value(v).unwrap()
    }

    #[test]
    fn actions_where_all_solve_count_only_the_scenes_every_planner_solved() {
        let lines = [
            line("a", "p", Some(1)),
            line("b", "p", Some(3)),
            line("c", "p", None),
            line("a", "q", Some(2)),
            line("b", "q", None),
            line("c", "q", Some(4)),
        ];
        let rows = summarise(&lines, &["p".into(), "q".into()]);
        let got: Vec<_> = rows
            .iter()
            .map(|r| (r.mean_actions, r.common_scenes, r.mean_actions_common))
            .collect();
        // Only scene a is solved by both: 1 push by p, 2 by q.
        assert_eq!(got, [(Some(2.0), 1, Some(1.0)), (Some(3.0), 1, Some(2.0))]);
        // Alone, a planner's common scenes are its own successes.
        let alone = summarise(&lines[..3], &["p".into()]);
        assert_eq!(
            (alone[0].common_scenes, alone[0].mean_actions_common),
            (2, Some(2.0))
        );
    }
}
