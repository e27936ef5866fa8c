//! How well `plan_probability_3d` predicts the trials: plans binned by
//! their predicted share, each bin's mean prediction beside the trials'
//! observed success.

use crate::report::SolveReport;

/// One bin of predictions in [lo, hi).
#[derive(Clone, Debug, PartialEq)]
pub struct Bin {
    /// Lower edge of the predicted share.
    pub lo: f64,
    /// Upper edge (the last bin holds 1.0 too).
    pub hi: f64,
    /// Plans in the bin.
    pub plans: usize,
    /// Their mean `plan_probability_3d`.
    pub predicted: f64,
    /// Their trials' pooled success rate.
    pub observed: f64,
}

/// The bins, and the same over every plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The bins with plans in them, lowest first.
    pub bins: Vec<Bin>,
    /// Every plan with a prediction and trials.
    pub overall: Bin,
}

/// The calibration of the lines that have both a `plan_probability_3d` and
/// trials, in `bins` equal bins over [0, 1]; `None` without any.
pub fn calibration(lines: &[SolveReport], bins: usize) -> Option<Calibration> {
    let pairs: Vec<(f64, usize, usize)> = lines
        .iter()
        .filter_map(|l| {
            let t = l.trials.as_ref()?;
            Some((l.plan_probability_3d?, t.successes, t.trials))
        })
        .collect();
    if pairs.is_empty() || bins == 0 {
        return None;
    }
    let bin = |lo: f64, hi: f64, of: &[&(f64, usize, usize)]| {
        let plans = of.len();
        let predicted = of.iter().map(|p| p.0).sum::<f64>() / plans.max(1) as f64;
        let (ok, all) = of.iter().fold((0, 0), |(a, b), p| (a + p.1, b + p.2));
        Bin {
            lo,
            hi,
            plans,
            predicted,
            observed: ok as f64 / all.max(1) as f64,
        }
    };
    let width = 1.0 / bins as f64;
    let index = |p: f64| ((p / width) as usize).min(bins - 1);
    let binned = (0..bins)
        .map(|k| {
            let of: Vec<_> = pairs.iter().filter(|p| index(p.0) == k).collect();
            bin(k as f64 * width, (k + 1) as f64 * width, &of)
        })
        .filter(|b| b.plans > 0)
        .collect();
    let all: Vec<_> = pairs.iter().collect();
    Some(Calibration {
        bins: binned,
        overall: bin(0.0, 1.0, &all),
    })
}

/// The calibration as a Markdown table.
pub fn calibration_markdown(c: &Calibration) -> String {
    let mut md = String::from(
        "| predicted (plan_probability_3d) | plans | mean predicted | observed in trials |\n|---|---:|---:|---:|\n",
    );
    let row = |name: String, b: &Bin| {
        format!(
            "| {name} | {} | {:.1}% | {:.1}% |\n",
            b.plans,
            100.0 * b.predicted,
            100.0 * b.observed
        )
    };
    for b in &c.bins {
        md += &row(format!("{:.1}–{:.1}", b.lo, b.hi), b);
    }
    md += &row("all".into(), &c.overall);
    md
}
