//! Sweep files: the shipped ones expand and every point parses; bad files are refused with
//! the key, the value and the fix.

extern crate siloflow2d as siloflow;

use siloflow::app::sweep::expand::Sweep;
use siloflow::app::sweep::spec::show;
use siloflow::config::Scenario;
use std::path::{Path, PathBuf};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// Writes a sweep file (over scenarios/default.toml unless it names its own) and loads it.
fn load(name: &str, body: &str) -> Result<Sweep, String> {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep_files");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    let base = repo("scenarios/default.toml");
    let text = if body.contains("scenario =") {
        body.to_string()
    } else {
        format!("scenario = {:?}\n{body}", base.display().to_string())
    };
    std::fs::write(&path, text).unwrap();
    Sweep::load(&path).map_err(|e| e.to_string())
}

#[test]
fn shipped_sweeps_expand_and_every_point_parses() {
    let clog = Sweep::load(&repo("sweeps/clogging.toml")).unwrap();
    assert_eq!(clog.spec.name, "clogging");
    assert_eq!(clog.points.len(), 15);
    let vals = |s: &Sweep, i: usize| s.points[i].values.iter().map(show).collect::<Vec<_>>();
    assert_eq!(vals(&clog, 0), ["0.04", "1"]);
    assert_eq!(vals(&clog, 6), ["0.06", "2"]);
    assert_eq!(vals(&clog, 14), ["0.08", "5"]);
    for k in ["arch_count", "clogged", "first_arch_formed_s"] {
        assert!(clog.spec.keys.iter().any(|x| x == k), "{k}");
    }
    let bev = Sweep::load(&repo("sweeps/beverloo.toml")).unwrap();
    assert_eq!(bev.points.len(), 21);
    assert!(bev.spec.keys.iter().any(|x| x == "mean_flow_rate_kg_s"));
    for s in [&clog, &bev] {
        for p in &s.points {
            let scn = Scenario::from_str(&p.scenario, "point")
                .unwrap_or_else(|e| panic!("{} point {}: {e}", s.spec.name, p.index));
            let want: f64 = show(&p.values[0]).parse().unwrap();
            let silo = scn.silo.as_ref().expect("a silo");
            assert_eq!(silo.outlet_width, want, "point {}", p.index);
        }
    }
    // beverloo's [set]: 1,500 beans and 10 s in every point.
    let scn = Scenario::from_str(&bev.points[20].scenario, "p").unwrap();
    assert_eq!(scn.duration, 10.0);
    assert_eq!(scn.initial_particles().len(), 1500);
    // clogging's [set]: the spread dt (4.8x the paper's) and a stop once an arch held 10 s.
    let scn = Scenario::from_str(&clog.points[0].scenario, "p").unwrap();
    assert!((scn.dt / 5.2711e-6 - 4.83).abs() < 0.05, "dt {}", scn.dt);
    assert_eq!(scn.arch.and_then(|a| a.stop_when_held_s), Some(10.0));
}

#[test]
fn grid_and_zip_give_the_points_in_order() {
    let g = load(
        "grid",
        "[axes]\n\"silo.outlet_width_m\" = [0.04, 0.05]\nparticles.seed = [1, 2, 3]\n",
    )
    .unwrap();
    let v: Vec<String> = g
        .points
        .iter()
        .map(|p| p.values.iter().map(show).collect::<Vec<_>>().join(" "))
        .collect();
    assert_eq!(
        v,
        ["0.04 1", "0.04 2", "0.04 3", "0.05 1", "0.05 2", "0.05 3"]
    );
    let z = load(
        "zip",
        "combine = \"zip\"\n[set]\n\"time.duration_s\" = 0.5\n[axes.silo]\noutlet_width_m = [0.04, 0.05]\nhopper_angle_deg = [30, 60]\n",
    )
    .unwrap();
    assert_eq!(z.points.len(), 2);
    let scn = Scenario::from_str(&z.points[1].scenario, "p").unwrap();
    assert_eq!(scn.duration, 0.5);
    assert!(z.points[1]
        .scenario
        .contains("hopper_angle_deg = 60  # a sweep axis"));
    // A whole inline table as the value, and a key inside an array of inline tables.
    let t = load(
        "tables",
        "[axes]\n\"materials.particle_particle.damping\" = [{ restitution = 0.5 }, { gamma_per_s = 130 }]\n\"particles.classes.1.count\" = [10]\n",
    )
    .unwrap();
    assert_eq!(t.points.len(), 2);
    assert!(t.points[0]
        .scenario
        .contains("damping = { restitution = 0.5 }"));
    assert!(t.points[1]
        .scenario
        .contains("{ diameter_m = 0.0075, count = 10 }"));
}

#[test]
fn a_3d_point_needs_the_binary_that_links_the_3d_engine() {
    // This test links the 2-D engine only; the `siloflow` binary registers the 3-D reader
    // (tests/sweep_runs.rs runs a 3-D sweep through it).
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep_files");
    std::fs::create_dir_all(&dir).unwrap();
    let base = dir.join("pair3.toml");
    std::fs::write(
        &base,
        "dimension = 3\n[time]\ndt_s = 1e-5\nduration_s = 0.01\n\
         [materials.particle_particle]\ndamping = { restitution = 0.5 }\n\
         [materials.particle_wall]\ndamping = { restitution = 0.5 }\n\
         [[bodies]]\ndiameter_m = 0.006\nposition_m = [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let e = load(
        "three_d",
        &format!("scenario = {:?}\n", base.display().to_string()),
    )
    .expect_err("a 3-D point read without the 3-D engine");
    assert!(
        e.contains("3-D engine") && e.contains("`siloflow` binary"),
        "{e}"
    );
}

#[test]
fn a_state_fill_is_found_from_the_points_folder() {
    // The base scenario's state_file is relative to the base's folder; a point's scenario.toml
    // is written elsewhere, so its state_file names the state from the base's folder.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep_files/state_base");
    std::fs::create_dir_all(&dir).unwrap();
    let base = dir.join("from_state.toml");
    std::fs::write(
        &base,
        "[time]\ndt_s = 5.2711e-6\nduration_s = 0.1\n\
         [silo]\nwidth_m = 0.1\nheight_m = 0.2\nhopper_angle_deg = 45\noutlet_width_m = 0.04\n\
         [particles]\ndensity_kg_m3 = 1033\nseed = 1\n\
         classes = [{ diameter_m = 0.006, count = 20 }]\n\
         [particles.fill]\nmethod = \"state\"\nstate_file = \"settled.state.json\"  # beside\n\
         [materials.particle_particle]\ndamping = { restitution = 0.5 }\n\
         [materials.particle_wall]\ndamping = { restitution = 0.5 }\n",
    )
    .unwrap();
    let s = load(
        "state",
        &format!(
            "scenario = {:?}\n[axes]\n\"silo.outlet_width_m\" = [0.04, 0.05]\n",
            base.display().to_string()
        ),
    )
    .unwrap();
    let want = std::fs::canonicalize(&dir)
        .unwrap()
        .join("settled.state.json");
    for p in &s.points {
        let line = format!("state_file = {:?}  # beside\n", want.display().to_string());
        assert!(
            p.scenario.contains(&line),
            "point {}: {}",
            p.index,
            p.scenario
        );
    }
}

#[test]
fn bad_sweep_files_name_the_key_the_value_and_the_fix() {
    let cases: [(&str, &str, &[&str]); 9] = [
        ("unknown", "colour = 1\n", &["`colour`", "line 2", "unknown key"]),
        (
            "schema",
            "[axes]\n\"silo.outlet_wdth_m\" = [0.04]\n",
            &["axes.silo.outlet_wdth_m", "point 0", "unknown field `outlet_wdth_m`", "schema"],
        ),
        (
            "zip",
            "combine = \"zip\"\n[axes]\n\"silo.outlet_width_m\" = [0.04, 0.05]\n\"particles.seed\" = [1, 2, 3]\n",
            &["axes.particles.seed", "has 2", "has 3", "combine = \"grid\""],
        ),
        (
            "value",
            "[axes]\n\"silo.outlet_width_m\" = [0.04, 0.5]\n",
            &["point 1", "silo.outlet_width_m = 0.5", "narrower than the silo"],
        ),
        (
            "not_a_list",
            "[axes]\n\"silo.outlet_width_m\" = 0.04\n",
            &["a list of values", "[0.04, ...]"],
        ),
        (
            "twice",
            "[set]\n\"particles.seed\" = 2\n[axes]\nparticles.seed = [1]\n",
            &["`particles.seed` is given twice", "[set]", "[axes]"],
        ),
        (
            "inside",
            "[axes]\n\"silo.width_m.x\" = [1]\n",
            &["`silo.width_m` is float", "not a table"],
        ),
        (
            "keys",
            "[output]\nkeys = [\"flow_rate\"]\n",
            &["output.keys", "\"flow_rate\" is not a summary key", "mean_flow_rate_kg_s"],
        ),
        (
            "scenario",
            "scenario = \"no/such.toml\"\n",
            &["`scenario`", "no/such.toml", "relative to the sweep file"],
        ),
    ];
    for (name, body, wants) in cases {
        let e = load(name, body)
            .err()
            .unwrap_or_else(|| panic!("{name}: accepted"));
        for w in wants {
            assert!(e.contains(w), "{name}: `{w}` not in: {e}");
        }
    }
}
