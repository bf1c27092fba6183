//! The stock `mirage` command line: the built-in node kinds (see `mirage::cli`).

fn main() -> std::process::ExitCode {
    mirage::cli::main_with(mirage::Registry::with_builtins())
}
