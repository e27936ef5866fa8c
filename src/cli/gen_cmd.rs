use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::json;

use phpush::Error;
use phpush::generate::{GenParams, Kind, generate_suite_with};
use phpush::scene::Shelf;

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
    /// Obstacles per scene: N, or a range N-M drawn uniformly (default: 3
    /// for simple, 8-14 for random, 15-25 for dense).
    #[arg(long, value_name = "N|N-M", value_parser = parse_range)]
    obstacles: Option<(usize, usize)>,
    /// Shelf inner size DEPTHxWIDTH in metres (default 0.594x0.584, the
    /// Papallas shelf).
    #[arg(long, value_name = "DEPTHxWIDTH", value_parser = parse_shelf)]
    shelf: Option<Shelf>,
    /// Cylinder radius in metres (default 0.03).
    #[arg(long)]
    radius: Option<f64>,
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Replace scene files that already exist (without it, gen refuses
    /// before writing anything).
    #[arg(long)]
    force: bool,
    /// Print `{"files": [...]}`.
    #[arg(long)]
    json: bool,
}

fn parse_range(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("'{s}' is not N or N-M (for example 15-25)");
    let (lo, hi) = s.split_once('-').unwrap_or((s, s));
    let lo: usize = lo.trim().parse().map_err(|_| bad())?;
    let hi: usize = hi.trim().parse().map_err(|_| bad())?;
    Ok((lo, hi))
}

fn parse_shelf(s: &str) -> Result<Shelf, String> {
    let bad = || format!("'{s}' is not DEPTHxWIDTH in metres (for example 0.594x0.584)");
    let (d, w) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    Ok(Shelf {
        depth: d.trim().parse().map_err(|_| bad())?,
        width: w.trim().parse().map_err(|_| bad())?,
    })
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    let d = GenParams::default();
    let params = GenParams {
        shelf: a.shelf.unwrap_or(d.shelf),
        radius: a.radius.unwrap_or(d.radius),
        obstacles: a.obstacles,
    };
    let scenes = generate_suite_with(a.kind, a.count, a.seed, &params)?;
    let paths: Vec<PathBuf> = scenes
        .iter()
        .map(|s| a.out.join(format!("{}.json", s.name)))
        .collect();
    if let Some(p) = paths.iter().find(|p| !a.force && p.exists()) {
        return Err(Error::invalid(
            p,
            "already exists; gen does not overwrite scenes (give --force to replace them)",
        ));
    }
    phpush::output::make_folder(&a.out)?;
    let texts = scenes
        .iter()
        .map(|s| serde_json::to_string_pretty(s).map(|t| t + "\n"))
        .collect::<Result<Vec<String>, _>>()
        .map_err(|e| Error::Input(format!("could not encode scene: {e}")))?;
    room_for(&a.out, texts.iter().map(String::len).sum())?;
    let mut files = Vec::new();
    for (text, path) in texts.iter().zip(&paths) {
        phpush::output::write_file(path, text.as_bytes())?;
        say!("gen", "wrote {}", path.display());
        files.push(path.display().to_string());
    }
    if a.json {
        super::print_json(&json!({ "files": files }))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The disk holding `dir` has room for `bytes` more, so a large suite is
/// refused before its first file rather than left half-written.
#[cfg(unix)]
fn room_for(dir: &std::path::Path, bytes: usize) -> phpush::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let Ok(c) = std::ffi::CString::new(dir.as_os_str().as_bytes()) else {
        return Ok(());
    };
    // SAFETY: `c` is a NUL-terminated path and `st` a zeroed out-parameter.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 {
        return Ok(());
    }
    let free = st.f_bavail as u128 * st.f_frsize as u128;
    if (bytes as u128) <= free {
        return Ok(());
    }
    Err(Error::invalid(
        dir,
        format!(
            "the scenes take {:.1} MB and the disk holding this folder has {:.1} MB free",
            bytes as f64 / 1e6,
            free as f64 / 1e6
        ),
    ))
}

#[cfg(not(unix))]
fn room_for(_: &std::path::Path, _: usize) -> phpush::Result<()> {
    Ok(())
}
