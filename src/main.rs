//! The `siloflow` binary: runs the command line of the engine a scenario's `dimension` names
//! (2-D by default), both built from the one source in `src/`.

fn main() {
    // A sweep (the 2-D app's) reads its 3-D points with the 3-D engine.
    siloflow2d::app::sweep::expand::read_3d_with(read_3d_point);
    let code = match siloflow2d::app::cli::dimension_of_args() {
        3 => siloflow3d::app::main(),
        _ => siloflow2d::app::main(),
    };
    std::process::exit(code);
}

/// A 3-D sweep point read by the 3-D engine: `Ok(stable)`, or its scenario error.
fn read_3d_point(src: &str, name: &str) -> Result<bool, siloflow2d::config::ScenarioError> {
    let scn = siloflow3d::config::Scenario::from_str(src, name).map_err(|e| {
        siloflow2d::config::ScenarioError {
            key: e.key,
            line: e.line,
            message: e.message,
        }
    })?;
    Ok(siloflow3d::config::check::check(&scn).is_stable())
}
