//! `imp lsp`: run the language server on stdin and stdout (see `crate::lsp`).

use std::process::ExitCode;

/// Arguments of `imp lsp`.
#[derive(clap::Args, Debug)]
pub struct LspArgs {
    /// Accepted for editors that pass it; stdio is the only transport.
    #[arg(long)]
    pub stdio: bool,
}

/// Serves until the client sends `exit`. Exit code 0 after `shutdown`, 1 without it.
pub fn run(_args: &LspArgs) -> ExitCode {
    let (conn, threads) = crate::lsp::transport::stdio();
    let result = crate::lsp::serve(&conn);
    drop(conn);
    // The reader thread may be blocked on stdin; it ends with the process.
    drop(threads);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("imp lsp: {e}");
            ExitCode::from(1)
        }
    }
}
