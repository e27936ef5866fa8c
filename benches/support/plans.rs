//! Plans read back from result lines, for the benches that replay them.
use std::path::Path;

use phpush::planner::Action;
use phpush::report::SolveReport;
use phpush::scene::{Scene, load_scene};

/// One result line's plan: its scene, planner, folder and pushes.
pub struct SavedRun {
    /// The scene file as the line names it.
    pub scene_file: String,
    /// The scene.
    pub scene: Scene,
    /// The planner's name.
    pub planner: String,
    /// The folder the line's scene came from (its parent directory's name
    /// where the line has none).
    pub folder: String,
    /// The pushes.
    pub actions: Vec<Action>,
}

/// Every line of `results`, with its scene loaded; exits with a message on
/// the first line or scene it cannot read.
pub fn read_runs(results: &Path) -> Vec<SavedRun> {
    let text = std::fs::read_to_string(results).unwrap_or_else(|e| {
        eprintln!("{}: {e}", results.display());
        std::process::exit(2)
    });
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let r: SolveReport = serde_json::from_str(l).unwrap_or_else(|e| {
                eprintln!("{} line {}: {e}", results.display(), i + 1);
                std::process::exit(2)
            });
            let scene = load_scene(Path::new(&r.scene)).unwrap_or_else(|e| {
                eprintln!("{} line {}: {e}", results.display(), i + 1);
                std::process::exit(2)
            });
            let folder = r.folder.clone().unwrap_or_else(|| {
                Path::new(&r.scene)
                    .parent()
                    .and_then(|p| p.file_name())
                    .map_or_else(String::new, |f| f.to_string_lossy().into_owned())
            });
            SavedRun {
                actions: r.actions.iter().map(|a| a.action()).collect(),
                scene_file: r.scene,
                scene,
                planner: r.planner,
                folder,
            }
        })
        .collect()
}

/// The value at quantile `q` of `v` (sorted here), 0 for none.
pub fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}
