//! The shipped 3-D sweep (`sweeps/beverloo3d.toml`): every point parses on the 3-D engine. A
//! file of its own: the sweep reads 3-D points with the reader the binary registers, and
//! registering it here would change what `sweep_files.rs` checks without it.

extern crate siloflow2d as siloflow;

use siloflow::app::sweep::expand::Sweep;
use siloflow::app::sweep::spec::show;
use std::path::Path;

#[test]
fn the_3d_beverloo_sweep_expands_and_every_point_parses_on_the_3d_engine() {
    // 3,000 beans in a flat cylinder, five outlets x two seeds.
    siloflow::app::sweep::expand::read_3d_with(|src, name| {
        let scn = siloflow3d::config::Scenario::from_str(src, name).map_err(|e| {
            siloflow::config::ScenarioError {
                key: e.key,
                line: e.line,
                message: e.message,
            }
        })?;
        Ok(siloflow3d::config::check::check(&scn).is_stable())
    });
    let bev3 =
        Sweep::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/beverloo3d.toml")).unwrap();
    assert_eq!(bev3.points.len(), 10);
    for p in &bev3.points {
        let scn = siloflow3d::config::Scenario::from_str(&p.scenario, "point")
            .unwrap_or_else(|e| panic!("beverloo3d point {}: {e}", p.index));
        assert_eq!(siloflow3d::config::dimension_of(&p.scenario), 3);
        let want: f64 = show(&p.values[0]).parse().unwrap();
        let silo = scn.silo.as_ref().expect("a silo");
        assert_eq!(silo.outlet_radius(), 0.5 * want, "point {}", p.index);
        assert_eq!(silo.hopper_height(), 0.0, "a flat bottom");
        assert_eq!(scn.initial_particles().len(), 3000);
    }
}
