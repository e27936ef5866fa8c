//! Everything the CLI prints on stdout, checked: a failed write (a full
//! disk, a closed descriptor) is an error that ends the command with exit 2
//! and a message on stderr, never a panic or a silent exit 0. A closed pipe
//! (`phpush ... | head`) still ends the process quietly by SIGPIPE (main).

use std::io::Write;

use phpush::Error;

/// Writes `text` on stdout and flushes it.
pub(crate) fn print(text: &str) -> phpush::Result<()> {
    stream(|w| w.write_all(text.as_bytes()))
}

/// Writes `text` and a newline on stdout.
pub(crate) fn line(text: impl std::fmt::Display) -> phpush::Result<()> {
    print(&format!("{text}\n"))
}

/// Streams what `fill` writes on stdout, buffered; a failed write is an
/// error naming standard output.
pub(crate) fn stream(
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> phpush::Result<()> {
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    fill(&mut out)
        .and_then(|()| out.flush())
        .map_err(|source| Error::Io {
            path: "standard output".into(),
            source,
        })
}
