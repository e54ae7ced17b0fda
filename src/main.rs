//! The `imp` command: check, compile, analyze and run impedance task scripts.

fn main() -> std::process::ExitCode {
    imp::cli::main()
}
