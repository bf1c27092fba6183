//! mirage's command line with this crate's `Invert` beside the built-in nodes: every subcommand
//! (`run`, `check`, `test`, `nodes`, …) knows it.

fn main() -> std::process::ExitCode {
    let mut registry = mirage::Registry::with_builtins();
    registry.register(mirage_plugin_example::invert()).expect("`Invert` is not a built-in kind");
    mirage::cli::main_with(registry)
}
