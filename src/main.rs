//! The `siloflow` binary: a thin wrapper over [`siloflow::cli::main`].

fn main() {
    std::process::exit(siloflow::cli::main());
}
