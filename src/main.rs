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
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
