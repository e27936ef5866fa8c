use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::json;

use phpush::Error;
use phpush::generate::{Kind, generate_suite};

/// Writes `count` scenes as `KIND-NNN.json` into `--out`; scene i comes from
/// seed S + i alone and records it.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which family of scenes.
    #[arg(long, value_enum)]
    kind: Kind,
    /// How many scenes.
    #[arg(long, default_value_t = 10)]
    count: usize,
    /// Base seed S.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Print `{"files": [...]}`.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    std::fs::create_dir_all(&a.out).map_err(|e| Error::io(&a.out, e))?;
    let mut files = Vec::new();
    for scene in generate_suite(a.kind, a.count, a.seed) {
        let path = a.out.join(format!("{}.json", scene.name));
        let text = serde_json::to_string_pretty(&scene)
            .map_err(|e| Error::Input(format!("could not encode scene: {e}")))?;
        std::fs::write(&path, text + "\n").map_err(|e| Error::io(&path, e))?;
        eprintln!("wrote {}", path.display());
        files.push(path.display().to_string());
    }
    if a.json {
        super::print_json(&json!({ "files": files }));
    }
    Ok(ExitCode::SUCCESS)
}
