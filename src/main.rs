//! The `siloflow` binary: runs the command line of the engine a scenario's `dimension` names
//! (2-D by default), both built from the one source in `src/`.

fn main() {
    let code = match siloflow2d::app::cli::dimension_of_args() {
        3 => siloflow3d::app::main(),
        _ => siloflow2d::app::main(),
    };
    std::process::exit(code);
}
