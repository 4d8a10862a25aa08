//! Plain messages from the simulation thread to the recorder thread. No Rerun type appears
//! here: the recorder turns these into its own archetypes, and a build without Rerun just
//! drains them.

/// A wall as the recorder draws it.
#[derive(Clone, Debug)]
pub struct WallGeom {
    /// Wall name.
    pub name: String,
    /// Its outline (m), in 3-D coordinates ([`crate::math::project`]; z = 0 in 2-D).
    pub points: Vec<[f32; 3]>,
    /// A mesh wall's triangles (m), drawn by their edges; empty for any other wall.
    pub triangles: Vec<[[f32; 3]; 3]>,
}

/// Static description of the scene, sent once first.
#[derive(Clone, Debug)]
pub struct SceneInfo {
    /// Scenario name.
    pub scenario: String,
    /// Spatial dimension of the engine (2 or 3).
    pub dimension: usize,
    /// Description and figure reference.
    pub description: String,
    /// Walls.
    pub walls: Vec<WallGeom>,
    /// Diameter of each size class (m), for colours and the legend.
    pub class_diameters: Vec<f32>,
    /// Walls whose pressure is measured (one plot each).
    pub pressure_walls: Vec<String>,
    /// Segments per measured wall.
    pub pressure_segments: usize,
    /// Whether particles are coloured by stratum once assigned.
    pub strata: bool,
    /// Whether an arch detector watches an outlet (the arch plot and marks).
    pub arch: bool,
    /// The outlet watched for arches, for the close-up view (2-D scenes with a detector).
    pub outlet: Option<OutletView>,
    /// Whether frames carry the contact force network (the force-network view).
    pub force_network: bool,
    /// Overlap / smaller radius above which contacts are marked (the overlap view), if set.
    pub overlap_mark_ratio: Option<f32>,
}

/// The outlet as the close-up view frames it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutletView {
    /// Centre of the outlet (m), in 3-D coordinates (z = 0 in 2-D).
    pub centre: [f32; 3],
    /// Outlet width (m).
    pub width: f32,
    /// Speed below which a bean near the outlet is drawn as resting (m/s).
    pub rest_speed_m_s: f32,
}

impl OutletView {
    /// The close-up region in simulation coordinates (m): `[x_min, x_max, y_min, y_max]`, 3
    /// outlet widths either side of the centre, from 0.75 widths below the outlet to 3.5 above.
    pub fn region(&self) -> [f32; 4] {
        let (c, w) = (self.centre, self.width);
        [
            c[0] - 3.0 * w,
            c[0] + 3.0 * w,
            c[1] - 0.75 * w,
            c[1] + 3.5 * w,
        ]
    }

    /// Whether a centre (m) lies in [`OutletView::region`].
    pub fn contains(&self, p: [f32; 3]) -> bool {
        let [x0, x1, y0, y1] = self.region();
        (x0..=x1).contains(&p[0]) && (y0..=y1).contains(&p[1])
    }
}

/// One output frame of the simulation.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Simulated time (s); negative while the fill settles.
    pub t: f64,
    /// Step count.
    pub step: u64,
    /// Stable particle ids.
    pub ids: Vec<u32>,
    /// Centre positions (m), in 3-D coordinates (z = 0 in 2-D).
    pub pos: Vec<[f32; 3]>,
    /// Radii (m).
    pub radius: Vec<f32>,
    /// Each bean's body x axis (unit, [`crate::math::body_axis`]) in 3-D coordinates, for the
    /// spin marks of a 3-D scene's slice; empty in 2-D.
    pub axis: Vec<[f32; 3]>,
    /// Size class of each particle.
    pub class: Vec<u16>,
    /// Stratum of each particle (0 none yet, 1 or 2).
    pub stratum: Vec<u8>,
    /// Kinetic energy, translational plus rotational (J).
    pub kinetic_energy: f64,
    /// Particles in the domain.
    pub count: usize,
    /// Particles discharged so far.
    pub discharged: usize,
    /// Largest overlap / radius over all contacts.
    pub max_overlap_ratio: f64,
    /// Whether each wall is active (the gate opens).
    pub wall_active: Vec<bool>,
    /// 1 while an arch blocks the outlet, else 0 (None without a detector).
    pub arch_state: Option<u8>,
    /// The arch's particle centres (m), in chain order; empty when flowing.
    pub arch_points: Vec<[f32; 3]>,
    /// The arch's particle radii (m).
    pub arch_radii: Vec<f32>,
    /// Force network: segments between touching centres (m) (empty unless enabled).
    pub contacts: Vec<[[f32; 3]; 2]>,
    /// Normal force of each contact segment (N).
    pub contact_force: Vec<f32>,
    /// Midpoints of contacts whose overlap passes the mark threshold (m).
    pub overlap_marks: Vec<[f32; 3]>,
    /// Centres (m) of the beans in the outlet close-up slower than its rest speed.
    pub resting_points: Vec<[f32; 3]>,
    /// Their radii (m).
    pub resting_radii: Vec<f32>,
}

/// A message to the recorder.
#[derive(Clone, Debug)]
pub enum Message {
    /// Scene description, first.
    Scene(SceneInfo),
    /// An output frame (boxed: the other messages are small).
    Frame(Box<Frame>),
    /// Wall pressures averaged since the previous frame.
    Pressure {
        /// Time (s).
        t: f64,
        /// Per measured wall.
        walls: Vec<crate::measure::pressure::WallPressureFrame>,
    },
    /// An arch formed (flow stopped at `t`) or collapsed (at `t`), with the discharged count
    /// then: a marker on the plots.
    Arch {
        /// Time of formation or collapse (s).
        t: f64,
        /// True when formed, false when broken.
        formed: bool,
        /// Beans discharged by then.
        discharged: usize,
    },
    /// A text event at simulated time `t` (s).
    Event {
        /// Time (s).
        t: f64,
        /// What happened.
        text: String,
        /// Severity: "INFO", "WARN" or "ERROR".
        level: &'static str,
    },
}
