//! Strict scenario parsing: each mistake names its key and line, and says what to do.

extern crate siloflow2d as siloflow;

use siloflow::config::Scenario;

const GOOD: &str = r#"
[time]
dt_s = 5e-6
duration_s = 0.1

[silo]
width_m = 0.4
height_m = 1.2
hopper_angle_deg = 45
outlet_width_m = 0.06

[particles]
density_kg_m3 = 1033
classes = [{ diameter_m = 0.006, count = 100 }]

[particles.fill]
method = "lattice"
settle_s = 0.1

[materials.particle_particle]
damping = { restitution = 0.5 }

[materials.particle_wall]
damping = { restitution = 0.5 }
"#;

fn err(src: &str) -> siloflow::config::ScenarioError {
    Scenario::from_str(src, "t").expect_err("should be refused")
}

#[test]
fn good_file_parses_with_table1_defaults() {
    let s = Scenario::from_str(GOOD, "t").unwrap();
    assert_eq!(s.pp.kn, 2.8322e4);
    assert_eq!(s.pw.mu, 0.35);
    assert_eq!(s.build_world().particles.len(), 100);
}

#[test]
fn unknown_key_without_unit_is_named_with_its_line() {
    let e = err(&GOOD.replace("width_m = 0.4", "width = 0.4"));
    assert_eq!(e.line, Some(7), "{e}");
    assert!(e.message.contains("unknown field `width`"), "{e}");
    assert!(e.message.contains("unit"), "{e}");
    assert!(e.key.starts_with("silo"), "{e}");
}

#[test]
fn wrong_type_is_named() {
    let e = err(&GOOD.replace("outlet_width_m = 0.06", "outlet_width_m = \"wide\""));
    assert_eq!(e.line, Some(10), "{e}");
    assert_eq!(e.key, "silo.outlet_width_m", "{e}");
    assert!(e.message.contains("expected f64"), "{e}");
    let e = err(&GOOD.replace("dt_s = 5e-6", "dt_s = \"small\""));
    assert_eq!((e.key.as_str(), e.line), ("time.dt_s", Some(3)), "{e}");
    assert!(e.message.contains("auto"), "{e}");
    let e = err(&GOOD.replace("dt_s = 5e-6", "dt_s = true"));
    assert_eq!(e.key, "time.dt_s", "{e}");
    assert!(e.message.contains("boolean"), "{e}");
}

#[test]
fn dt_auto_meets_the_accuracy_target_and_the_stability_limit() {
    let s = Scenario::from_str(
        &GOOD.replace(
            "dt_s = 5e-6",
            "dt_s = \"auto\"\nauto_steps_per_contact = 50",
        ),
        "t",
    )
    .unwrap();
    let rep = siloflow::config::check::check(&s);
    assert!(rep.is_stable());
    assert!((s.dt - (rep.min_contact_time / 50.0).min(0.5 * rep.stable_dt.unwrap())).abs() < 1e-18);
    assert!(rep.min_contact_time / s.dt >= 50.0 - 1e-9);
}

#[test]
fn dt_auto_with_the_spread_target_takes_its_steps_per_contact_and_refuses_both() {
    let spread = siloflow::config::time_step::SPREAD_STEPS_PER_CONTACT;
    let s = Scenario::from_str(
        &GOOD.replace("dt_s = 5e-6", "dt_s = \"auto\"\nauto_accuracy = \"spread\""),
        "t",
    )
    .unwrap();
    let rep = siloflow::config::check::check(&s);
    let want = (rep.min_contact_time / spread).min(0.5 * rep.stable_dt.unwrap());
    assert!((s.dt - want).abs() < 1e-18, "{} against {want}", s.dt);
    for (extra, says) in [
        (
            "auto_accuracy = \"spread\"\nauto_steps_per_contact = 20",
            "drop auto_steps_per_contact",
        ),
        ("auto_accuracy = \"coarse\"", "\"fine\""),
    ] {
        let e = err(&GOOD.replace("dt_s = 5e-6", &format!("dt_s = \"auto\"\n{extra}")));
        assert_eq!(e.key, "time.auto_accuracy", "{e}");
        assert!(e.message.contains(says), "{e}");
    }
    let e = err(&GOOD.replace("dt_s = 5e-6", "dt_s = 5e-6\nauto_accuracy = \"spread\""));
    assert_eq!(e.key, "time.dt_s", "{e}");
}

#[test]
fn negative_size_is_refused() {
    let e = err(&GOOD.replace("diameter_m = 0.006", "diameter_m = -0.006"));
    assert_eq!(e.key, "particles.classes.0.diameter_m");
    assert_eq!(e.line, Some(14), "{e}");
    assert!(e.message.contains("positive"));
}

#[test]
fn a_rolling_friction_outside_zero_to_one_is_refused_with_its_key_and_value() {
    let good = GOOD.replace(
        "[materials.particle_wall]\n",
        "[materials.particle_wall]\nrolling_friction = 0.05\n",
    );
    assert_eq!(Scenario::from_str(&good, "t").unwrap().pw.mu_r, 0.05);
    assert_eq!(Scenario::from_str(GOOD, "t").unwrap().pp.mu_r, 0.0);
    for bad in ["-0.05", "1.5"] {
        let e = err(&good.replace(
            "rolling_friction = 0.05",
            &format!("rolling_friction = {bad}"),
        ));
        assert_eq!(e.key, "materials.particle_wall.rolling_friction", "{e}");
        assert_eq!(e.line, Some(24), "{e}");
        assert!(e.message.contains(&format!("got {bad}")), "{e}");
        assert!(
            e.message.contains("from 0 (no rolling resistance) to 1"),
            "{e}"
        );
    }
}

#[test]
fn an_unknown_material_name_is_refused_with_the_known_ones() {
    let e = err(&GOOD.replace(
        "[materials.particle_particle]",
        "[materials]\nname = \"sand\"\n\n[materials.particle_particle]",
    ));
    assert_eq!(e.key, "materials.name", "{e}");
    assert_eq!(e.line, Some(21), "{e}");
    assert!(e.message.contains("unknown material \"sand\""), "{e}");
    assert!(e.message.contains("\"paper_table1\", \"soybean\""), "{e}");
}

#[test]
fn outlet_wider_than_silo_is_refused() {
    let e = err(&GOOD.replace("outlet_width_m = 0.06", "outlet_width_m = 0.5"));
    assert_eq!(e.key, "silo.outlet_width_m");
    assert_eq!(e.line, Some(10));
    assert!(e.message.contains("narrower"), "{e}");
}

#[test]
fn a_fast_wall_slide_is_refused_and_a_slow_one_moves_only_the_side_walls() {
    let slide = |v: &str| {
        GOOD.replace(
            "outlet_width_m = 0.06",
            &format!("outlet_width_m = 0.06\nwall_slide_m_s = {v}"),
        )
    };
    let e = err(&slide("2.5"));
    assert_eq!(e.key, "silo.wall_slide_m_s", "{e}");
    assert!(
        e.message.contains("2.5") && e.message.contains("mm/s"),
        "{e}"
    );
    let s = Scenario::from_str(&slide("0.002"), "t").unwrap();
    for w in &s.all_walls().list {
        let up = if w.name.ends_with("_wall") {
            0.002
        } else {
            0.0
        };
        assert_eq!((w.vel.x, w.vel.y), (0.0, up), "{}", w.name);
    }
}

#[test]
fn particles_that_cannot_fit_are_refused() {
    let e = err(&GOOD.replace("count = 100", "count = 100000"));
    assert_eq!(e.key, "particles.classes");
    assert!(e.message.contains("do not fit"), "{e}");
}

#[test]
fn missing_damping_says_which_readings_exist() {
    let e = err(&GOOD.replace(
        "[materials.particle_wall]\ndamping = { restitution = 0.5 }",
        "",
    ));
    assert_eq!(e.key, "materials.particle_wall.damping");
    assert!(
        e.message.contains("gamma_per_s") && e.message.contains("eta_n_s_per_m"),
        "{e}"
    );
}

#[test]
fn two_damping_readings_at_once_are_refused() {
    let e = err(&GOOD.replacen(
        "damping = { restitution = 0.5 }",
        "damping = { restitution = 0.5, gamma_per_s = 3.0 }",
        1,
    ));
    assert_eq!(e.key, "materials.particle_particle.damping");
    assert_eq!(e.line, Some(21), "{e}");
}

#[test]
fn restitution_out_of_range_is_refused() {
    let e = err(&GOOD.replacen("restitution = 0.5", "restitution = 1.5", 1));
    assert_eq!(e.key, "materials.particle_particle.damping.restitution");
}

#[test]
fn unknown_integrator_lists_the_choices() {
    let e = err(&GOOD.replace("duration_s = 0.1", "duration_s = 0.1\nintegrator = \"rk4\""));
    assert_eq!(e.key, "time.integrator");
    assert!(e.message.contains("velocity_verlet"), "{e}");
}

#[test]
fn three_d_is_refused_for_now() {
    let e = err(&format!("dimension = 3\n{GOOD}"));
    assert_eq!(e.key, "dimension");
    assert_eq!(e.line, Some(1));
}

#[test]
fn overlapping_bodies_are_refused() {
    let src = r#"
[time]
dt_s = 1e-6
duration_s = 0.1
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
[[bodies]]
diameter_m = 0.006
position_m = [0.0, 0.0]
[[bodies]]
diameter_m = 0.006
position_m = [0.004, 0.0]
"#;
    let e = err(src);
    assert_eq!(e.key, "bodies.1.position_m");
    assert_eq!(e.line, Some(14), "{e}");
}

#[test]
fn shipped_scenarios_parse_and_are_stable() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios");
    let mut seen = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            // A file that says `dimension = 3` is read by the 3-D engine.
            let src = std::fs::read_to_string(&p).unwrap();
            let (stable, report) = if siloflow::config::dimension_of(&src) == 3 {
                let s = siloflow3d::config::Scenario::from_path(&p)
                    .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                let rep = siloflow3d::config::check::check(&s);
                (rep.is_stable(), rep.to_string())
            } else {
                let s = Scenario::from_path(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                let rep = siloflow::config::check::check(&s);
                (rep.is_stable(), rep.to_string())
            };
            assert!(stable, "{}:\n{report}", p.display());
            seen += 1;
        }
    }
    assert!(seen >= 3);
}

const FLOOR: &str = r#"
[time]
dt_s = 2e-6
duration_s = 0.1
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
[[walls]]
name = "floor"
a_m = [-0.05, 0.0]
b_m = [0.05, 0.0]
"#;

#[test]
fn a_body_sunk_into_a_floor_is_refused_with_the_overlap_and_the_fix() {
    // A 7.5 mm bean 20 % of its radius into the floor.
    let e = err(&format!(
        "{FLOOR}[[bodies]]\ndiameter_m = 0.0075\nposition_m = [0.0, 0.003]\n"
    ));
    assert_eq!(e.key, "bodies.0.position_m", "{e}");
    assert_eq!(e.line, Some(15), "{e}");
    for part in [
        "wall \"floor\"",
        "0.750 mm",
        "20.0 %",
        "at most 1 %",
        "move its centre",
    ] {
        assert!(e.message.contains(part), "{part}: {e}");
    }
    // Resting on it (within the tolerance) is accepted.
    let ok = format!("{FLOOR}[[bodies]]\ndiameter_m = 0.0075\nposition_m = [0.0, 0.00375]\n");
    Scenario::from_str(&ok, "t").expect("touching the floor is fine");
}

#[test]
fn a_wall_through_the_lattice_fill_is_refused_with_the_bean() {
    let src = r#"
[time]
dt_s = 5e-6
duration_s = 0.1
[silo]
width_m = 0.2
height_m = 0.5
hopper_angle_deg = 45
outlet_width_m = 0.04
[particles]
density_kg_m3 = 1033
classes = [{ diameter_m = 0.006, count = 300 }]
[particles.fill]
method = "lattice"
settle_s = 0.1
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
[[walls]]
name = "shelf"
a_m = [0.0, 0.05]
b_m = [0.2, 0.05]
"#;
    let e = err(src);
    assert_eq!(e.key, "particles.fill", "{e}");
    for part in ["lattice bean", "wall \"shelf\"", "mm", "%", "[[walls]]"] {
        assert!(e.message.contains(part), "{part}: {e}");
    }
}

#[test]
fn a_mesh_wall_in_2d_is_refused_as_3d_only() {
    let e = err(&format!("{GOOD}\n[[walls]]\nstl = \"hopper.stl\"\n"));
    assert_eq!(e.key, "walls.0.stl", "{e}");
    assert!(
        e.message.contains("3-D") && e.message.contains("dimension = 3"),
        "{e}"
    );
}
