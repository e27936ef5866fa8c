//! The `phpush` command line. Exit codes: 0 ok, 1 a failed plan or check,
//! 2 bad input or usage. JSON goes to stdout, logs to stderr.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // A closed pipe (`phpush ... | head`) ends the process quietly, as in other
    // Unix tools, instead of panicking inside println!.
    #[cfg(unix)]
    // SAFETY: called before any other thread exists; only restores the default.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    quiet_vulkan_loader();
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            use std::io::Write;
            // Exit 2 says it even where stderr cannot.
            let _ = writeln!(std::io::stderr(), "phpush: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// Mesa's Vulkan loader prints "error: XDG_RUNTIME_DIR is invalid or not set"
/// (four times, with phpush's own error prefix) when that variable is unset
/// or names no directory, even when `--backend auto` ends on the CPU. Point it,
/// for this process only and only then, at a private directory of its own.
fn quiet_vulkan_loader() {
    let usable =
        std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir());
    if usable {
        return;
    }
    #[cfg(unix)]
    // SAFETY: getuid has no preconditions.
    let uid = unsafe { libc::getuid() };
    #[cfg(not(unix))]
    let uid = 0;
    let dir = std::env::temp_dir().join(format!("phpush-runtime-{uid}"));
    let made = {
        #[cfg(unix)]
        {
            use std::os::unix::fs::DirBuilderExt;
            std::fs::DirBuilder::new()
                .mode(0o700)
                .recursive(true)
                .create(&dir)
        }
        #[cfg(not(unix))]
        {
            std::fs::create_dir_all(&dir)
        }
    };
    if made.is_ok() {
        // SAFETY: called first thing in main, before any other thread exists.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    }
}
