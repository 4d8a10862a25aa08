//! The default viewer layout of a recording (Rerun blueprint), and the views that teach and
//! debug:
//!
//! - **silo**: the beans in strata or size colours, the walls, the arch (no contact lines, which
//!   would hide the beans); a 3-D scene also gets its **mid-plane slice** ([`crate::io::slice`]),
//!   the beans near the vertical mid-plane as 2-D disks, as an experiment's glass wall shows;
//! - **outlet close-up** (2-D scenes whose outlet an arch detector watches): the same entities,
//!   framed on the outlet by visual bounds, with the resting beans ringed and the arch chain
//!   above;
//! - **force network** (`[view] force_network = true`): the contact lines drawn above the beans,
//!   which are faded by a colour override of this view only;
//! - **overlaps** (`[view] overlap_mark_ratio`): the contacts past the threshold marked above
//!   faded beans, beside the plot of the largest overlap per frame;
//! - the plots (a marker on the discharged count where an arch formed or broke) and one
//!   wall-pressure plot per measured wall.
//!
//! The Rust blueprint API (0.36.3) sets visual bounds on graph views only, so the close-up's
//! bounds are logged by hand as the view's `VisualBounds2D` property, into the same blueprint
//! store, before the activation command.

use crate::io::snapshot::SceneInfo;
use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel,
    Spatial2DView, Spatial3DView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::log::LogMsg;

/// Colour of the beans behind the force network and the overlap marks: faded grey.
const FADED: [u8; 4] = [175, 175, 175, 90];

/// Draw order of the beans (Rerun's default for 2-D points is 30).
pub const DRAW_BEANS: f32 = 30.0;
/// Draw order of the resting beans' rings in the close-up: below the beans, so each resting
/// bean keeps its colour inside a blue ring.
pub const DRAW_RESTING: f32 = 25.0;
/// How much wider than its bean a resting bean's ring is (m).
pub const RING_M: f32 = 0.0007;
/// Draw order of the contact lines, above the (faded) beans.
pub const DRAW_CONTACTS: f32 = 40.0;
/// Draw order of the arch and the overlap marks, above everything else.
pub const DRAW_MARKS: f32 = 50.0;

/// The layout, and the visual bounds (view coordinates: x, then the view's y, which is -y in
/// the simulation) of the views that frame a region.
struct Layout {
    blueprint: Blueprint,
    bounds: Vec<(String, [f64; 4])>,
}

/// The blueprint path of a view (`view/<id>`), where its properties are logged.
fn view_path(v: &ContainerLike) -> Option<String> {
    match v {
        ContainerLike::View(v) => Some(v.blueprint_path().to_string()),
        _ => None,
    }
}

/// A 2-D view of `silo/` whose beans are faded so that what is drawn above them shows.
fn faded_view(name: &str, leave_out: &[&str]) -> Spatial2DView {
    let mut contents = vec!["$origin/**".to_string()];
    contents.extend(leave_out.iter().map(|e| format!("- $origin/{e}/**")));
    Spatial2DView::new(name)
        .with_origin("silo")
        .with_contents(contents)
        .with_override(
            "silo/particles",
            &rerun::Points2D::update_fields()
                .with_colors([FADED])
                .with_draw_order(DRAW_BEANS),
        )
}

fn layout(scene: &SceneInfo) -> Layout {
    let mut bounds = Vec::new();
    let silo: ContainerLike = if scene.dimension == 3 {
        Spatial3DView::new("silo").with_origin("silo").into()
    } else {
        Spatial2DView::new("silo")
            .with_origin("silo")
            .with_contents([
                "$origin/**",
                "- $origin/contacts/**",
                "- $origin/overlaps/**",
                "- $origin/outlet/**",
            ])
            .into()
    };
    let mut cols = vec![silo];
    let mut shares = vec![2.0];
    if scene.dimension == 3 {
        cols.push(
            Spatial2DView::new("mid-plane slice: beans within a diameter of the plane; dome red")
                .with_origin("slice")
                .into(),
        );
        shares.push(1.2);
    }
    if scene.force_network && scene.dimension == 2 {
        cols.push(
            faded_view(
                "force network: line width and colour by normal force (scale in the description)",
                &["overlaps", "outlet"],
            )
            .into(),
        );
        shares = vec![1.0, 1.0];
    }
    let mut middle = Vec::new();
    if let Some(o) = scene.outlet.filter(|_| scene.dimension == 2) {
        let v: ContainerLike =
            Spatial2DView::new("outlet close-up: resting beans ringed blue, arch red")
                .with_origin("silo")
                .with_contents([
                    "$origin/**",
                    "- $origin/contacts/**",
                    "- $origin/overlaps/**",
                ])
                .into();
        let [x0, x1, y0, y1] = o.region();
        if let Some(p) = view_path(&v) {
            // The 2-D view draws y downwards: the region's y is negated.
            bounds.push((p, [x0 as f64, x1 as f64, -y1 as f64, -y0 as f64]));
        }
        middle.push(v);
    }
    if let Some(r) = scene.overlap_mark_ratio.filter(|_| scene.dimension == 2) {
        let name = format!(
            "overlaps: contacts past {:.1} % of the smaller radius (magenta)",
            100.0 * r
        );
        middle.push(faded_view(&name, &["contacts", "outlet"]).into());
    }
    if !middle.is_empty() {
        cols.push(Vertical::new(middle).into());
        shares.push(1.5);
    }
    let mut plots = vec![
        TimeSeriesView::new("discharged (x: arch formed, o: arch broken)")
            .with_origin("plots/discharged")
            .into(),
        TimeSeriesView::new("particles")
            .with_origin("plots/particles")
            .into(),
        TimeSeriesView::new("kinetic energy (J)")
            .with_origin("plots/kinetic_energy")
            .into(),
        TimeSeriesView::new("max overlap / radius")
            .with_origin("plots/max_overlap_ratio")
            .into(),
    ];
    if scene.force_network {
        plots.push(
            TimeSeriesView::new("largest contact force (N): the network's full scale")
                .with_origin("plots/max_contact_force")
                .into(),
        );
    }
    if scene.arch {
        plots.push(
            TimeSeriesView::new("arch over the outlet (1 = arched)")
                .with_origin("plots/arch_state")
                .into(),
        );
    }
    cols.push(Vertical::new(plots).into());
    shares.push(1.0);
    if !scene.pressure_walls.is_empty() {
        shares.push(1.0);
        cols.push(
            Vertical::new(scene.pressure_walls.iter().map(|w| {
                TimeSeriesView::new(format!("{w}: normal pressure (Pa) per segment"))
                    .with_origin(format!("pressure/{w}/normal"))
                    .into()
            }))
            .into(),
        );
    }
    // The side panels and the time panel start collapsed (the views get the window; each opens
    // with one click); time follows the newest data, so a live run is watched as it goes and a
    // file opens at its end.
    let blueprint = Blueprint::new(Horizontal::new(cols).with_column_shares(shares))
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_timeline("sim_time")
                .with_play_state(PlayState::Following),
        );
    Layout { blueprint, bounds }
}

/// Sends the default layout of `scene` to `rec`, made active and default.
pub fn send(rec: &rerun::RecordingStream, scene: &SceneInfo) -> rerun::RecordingStreamResult<()> {
    let Layout { blueprint, bounds } = layout(scene);
    let activation = BlueprintActivation {
        make_active: true,
        make_default: true,
    };
    if bounds.is_empty() {
        return blueprint.send(rec, activation);
    }
    // Render the blueprint into memory, add the bounds to its store, then send it all.
    let app = rec
        .store_info()
        .map(|i| i.application_id().clone())
        .unwrap_or_else(|| "siloflow".into());
    let (mem, storage) = rerun::RecordingStreamBuilder::new(app.clone()).memory()?;
    let mem_id = mem.store_info().map(|i| i.store_id.clone());
    blueprint.send(&mem, activation)?;
    let mut msgs: Vec<LogMsg> = storage
        .take()
        .into_iter()
        .filter(|m| Some(m.store_id()) != mem_id.as_ref())
        .collect();
    let cmd = msgs
        .iter()
        .position(|m| matches!(m, LogMsg::BlueprintActivationCommand(_)))
        .map(|pos| msgs.remove(pos));
    let Some(LogMsg::BlueprintActivationCommand(cmd)) = cmd else {
        // Not the message sequence this is written for: the layout without its bounds.
        return layout(scene).blueprint.send(rec, activation);
    };
    let (bp, bp_storage) = rerun::RecordingStreamBuilder::new(app)
        .recording_id(cmd.blueprint_id.recording_id().clone())
        .blueprint()
        .memory()?;
    bp.set_time_sequence("blueprint", 0);
    for (path, [x0, x1, y0, y1]) in bounds {
        let range = rerun::datatypes::Range2D {
            x_range: rerun::datatypes::Range1D([x0, x1]),
            y_range: rerun::datatypes::Range1D([y0, y1]),
        };
        bp.log(
            format!("{path}/VisualBounds2D"),
            &rerun::external::re_sdk_types::blueprint::archetypes::VisualBounds2D::new(range),
        )?;
    }
    msgs.extend(
        bp_storage
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(..))),
    );
    rec.send_blueprint(msgs, cmd);
    Ok(())
}
