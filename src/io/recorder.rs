//! The recorder thread: the only part of siloflow that knows Rerun.
//!
//! It owns the `RecordingStream`, receives plain [`Message`]s from the simulation thread over a
//! bounded crossbeam channel (the simulation waits when the recorder falls behind; nothing is
//! dropped), and logs: the walls as static line strips (the gate on the timeline, cleared when
//! it opens), the particles as 2-D points with radii and colours by size on the `sim_time`
//! timeline, scalar plots (kinetic energy, particle count, discharged count, largest
//! overlap/radius, largest contact force) and text events, with markers where an arch formed or
//! broke. The default layout ([`crate::io::blueprint`]) puts the silo beside its close-up,
//! force-network and overlap views where the scene asks for them, and the plots.
//!
//! A 2-D scene is logged as 2-D archetypes. Rerun's 2-D view draws y downwards, so everything
//! under `silo/` is then logged as (x, -y): the silo appears upright, and a reader of the
//! `.rrd` negates y to get the simulation's coordinates back. A 3-D scene is logged as 3-D
//! archetypes in its own coordinates (z up) and shown in a 3-D view. The stream is flushed and dropped when the channel closes, on every exit
//! path (normal end, guard stop, Ctrl-C), which writes the `.rrd` footer.

use crate::io::blueprint::{DRAW_BEANS, DRAW_CONTACTS, DRAW_MARKS, DRAW_RESTING, RING_M};
use crate::io::colours::bean_colour;
use crate::io::slice::Slice;
use crate::io::snapshot::{Frame, Message, SceneInfo};
use crossbeam_channel::Receiver;
use std::path::PathBuf;

/// Where the recording goes.
#[derive(Clone, Debug)]
pub enum Target {
    /// An `.rrd` file.
    File(PathBuf),
    /// The file, and a live viewer at this gRPC address (`rerun+http://HOST:PORT/proxy`).
    FileAndConnect(PathBuf, String),
    /// The file, and a viewer spawned from `rerun` on the PATH.
    FileAndSpawn(PathBuf),
}

/// What the recorder did.
#[derive(Clone, Debug, Default)]
pub struct RecorderReport {
    /// Frames logged.
    pub frames: u64,
}

/// Sets the `sim_time` timeline; negative times (the settling before the gate opens) are kept,
/// which `set_duration_secs` would refuse.
fn set_sim_time(rec: &rerun::RecordingStream, t: f64) {
    rec.set_time(
        "sim_time",
        rerun::TimeCell::from_duration_nanos((t * 1e9).round() as i64),
    );
}

/// A point as the 2-D view draws it: (x, -y).
fn flip(p: [f32; 3]) -> [f32; 2] {
    [p[0], -p[1]]
}

struct Logger {
    rec: rerun::RecordingStream,
    /// The scene's dimension: 2-D or 3-D archetypes.
    dim: usize,
    gate: Option<usize>,
    gate_drawn: bool,
    arch_drawn: bool,
    marks_drawn: bool,
    pressure_named: bool,
    /// Whether the outlet close-up is drawn (its resting beans are logged).
    outlet: bool,
    /// The mid-plane slice of a 3-D scene.
    slice: Option<Slice>,
    scene: Option<SceneInfo>,
}

impl Logger {
    /// Points at `pts` (m) with radii (m) and colours, as 2-D or 3-D points.
    /// `order` is the 2-D draw order (higher is drawn above).
    fn points(
        &self,
        path: &str,
        pts: &[[f32; 3]],
        radii: impl IntoIterator<Item = f32>,
        colours: impl IntoIterator<Item = [u8; 4]>,
        order: f32,
    ) -> rerun::RecordingStreamResult<()> {
        let radii: Vec<f32> = radii.into_iter().collect();
        let colours: Vec<[u8; 4]> = colours.into_iter().collect();
        if self.dim == 3 {
            let p = rerun::Points3D::new(pts.iter().copied());
            self.rec
                .log(path, &p.with_radii(radii).with_colors(colours))
        } else {
            let p = rerun::Points2D::new(pts.iter().map(|&p| flip(p)));
            let p = p.with_radii(radii).with_colors(colours);
            self.rec.log(path, &p.with_draw_order(order))
        }
    }

    /// Line strips through `strips` (m), as 2-D or 3-D strips, `static_` for what never
    /// changes.
    fn strips(
        &self,
        path: &str,
        strips: &[Vec<[f32; 3]>],
        radii: impl IntoIterator<Item = f32>,
        colours: impl IntoIterator<Item = [u8; 4]>,
        static_: bool,
        order: f32,
    ) -> rerun::RecordingStreamResult<()> {
        let radii: Vec<f32> = radii.into_iter().collect();
        let colours: Vec<[u8; 4]> = colours.into_iter().collect();
        let log = |a: &dyn rerun::AsComponents| {
            if static_ {
                self.rec.log_static(path, a)
            } else {
                self.rec.log(path, a)
            }
        };
        if self.dim == 3 {
            let s = rerun::LineStrips3D::new(strips.iter().cloned());
            log(&s.with_radii(radii).with_colors(colours))
        } else {
            let s = rerun::LineStrips2D::new(
                strips
                    .iter()
                    .map(|s| s.iter().map(|&p| flip(p)).collect::<Vec<_>>()),
            );
            log(&s
                .with_radii(radii)
                .with_colors(colours)
                .with_draw_order(order))
        }
    }

    fn scene(&mut self, s: SceneInfo) -> rerun::RecordingStreamResult<()> {
        self.dim = s.dimension;
        let fixed: Vec<Vec<[f32; 3]>> = s
            .walls
            .iter()
            .filter(|w| w.name != "gate" && !w.points.is_empty())
            .map(|w| w.points.clone())
            .collect();
        // A mesh wall's edges, each once, thin (a mesh has many).
        let mut edges: Vec<[[f32; 3]; 2]> = s
            .walls
            .iter()
            .flat_map(|w| &w.triangles)
            .flat_map(|t| (0..3).map(move |k| [t[k], t[(k + 1) % 3]]))
            .map(|[a, b]| if a < b { [a, b] } else { [b, a] })
            .collect();
        edges.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        edges.dedup();
        if !edges.is_empty() {
            let strips: Vec<Vec<[f32; 3]>> = edges.iter().map(|e| e.to_vec()).collect();
            self.strips(
                "silo/mesh",
                &strips,
                [0.0003],
                [[90, 90, 90, 255]],
                true,
                DRAW_CONTACTS,
            )?;
        }
        self.strips(
            "silo/walls",
            &fixed,
            [0.0015],
            [[40, 40, 40, 255]],
            true,
            DRAW_CONTACTS,
        )?;
        self.gate = s.walls.iter().position(|w| w.name == "gate");
        if s.dimension == 3 {
            self.slice = Slice::of_walls(&s.walls);
            if let Some(sl) = self.slice {
                // The slice view is 2-D, y down: (x, z) is logged as (x, -z).
                let cuts = sl
                    .walls(&s.walls)
                    .into_iter()
                    .map(|c| c.into_iter().map(|[x, z]| [x, -z]).collect::<Vec<_>>());
                let strips = rerun::LineStrips2D::new(cuts)
                    .with_radii([0.0015])
                    .with_colors([[40, 40, 40, 255]])
                    .with_draw_order(DRAW_CONTACTS);
                self.rec.log_static("slice/walls", &strips)?;
            }
        }
        let text = format!(
            "# {}\n\n{}\n\nSize classes: {}\n\n{}",
            s.scenario,
            s.description,
            s.class_diameters
                .iter()
                .enumerate()
                .map(|(i, d)| format!("class {i}: {:.1} mm", d * 1000.0))
                .collect::<Vec<_>>()
                .join(", "),
            if s.dimension == 3 {
                "Coordinates under `silo/` are the simulation's, in metres (z up)."
            } else {
                "Coordinates under `silo/` are (x, -y) in metres so the silo shows upright in the 2-D view (y down)."
            }
        );
        let mut text = text;
        if s.force_network {
            text.push_str(
                "\n\nForce network (`silo/contacts`): a line between the centres of each pair in \
                 contact; its width (0.3 to 1.5 mm) and colour (blue to red) are linear in F_n / \
                 F_max, where F_max is that frame's largest normal force, plotted in newtons as \
                 `plots/max_contact_force`.",
            );
        }
        if let Some(o) = s.outlet.filter(|_| s.dimension == 2) {
            text.push_str(&format!(
                "\n\nOutlet close-up: {:.3} m wide; beans slower than {} m/s ringed blue \
                 (`silo/outlet/resting`), the arch chain red.",
                o.width, o.rest_speed_m_s
            ));
        }
        self.rec
            .log_static("description", &rerun::TextDocument::from_markdown(text))?;
        crate::io::blueprint::send(&self.rec, &s)?;
        self.outlet = s.outlet.is_some() && s.dimension == 2;
        if s.arch {
            // Arch markers on the discharged count: x where one formed, o where one broke.
            for (kind, shape, colour) in [
                (
                    "formed",
                    rerun::components::MarkerShape::Cross,
                    [220, 30, 30, 255],
                ),
                (
                    "broken",
                    rerun::components::MarkerShape::Circle,
                    [30, 160, 60, 255],
                ),
            ] {
                self.rec.log_static(
                    format!("plots/discharged/arch_{kind}"),
                    &rerun::SeriesPoints::new()
                        .with_markers([shape])
                        .with_colors([colour])
                        .with_marker_sizes([6.0])
                        .with_names([format!("arch {kind}")]),
                )?;
            }
        }
        self.scene = Some(s);
        Ok(())
    }

    fn frame(&mut self, f: Frame) -> rerun::RecordingStreamResult<()> {
        set_sim_time(&self.rec, f.t);
        if let (Some(g), Some(scene)) = (self.gate, &self.scene) {
            let active = f.wall_active.get(g).copied().unwrap_or(false);
            if active != self.gate_drawn || f.step == 0 {
                if active {
                    let w = [scene.walls[g].points.clone()];
                    self.strips(
                        "silo/gate",
                        &w,
                        [0.0015],
                        [[200, 40, 40, 255]],
                        false,
                        DRAW_CONTACTS,
                    )?;
                } else {
                    self.rec.log("silo/gate", &rerun::Clear::flat())?;
                }
                self.gate_drawn = active;
            }
        }
        let colours: Vec<[u8; 4]> = f
            .class
            .iter()
            .zip(&f.stratum)
            .map(|(&c, &s)| bean_colour(c, s))
            .collect();
        if let Some(sl) = self.slice {
            let near = sl.beans(&f.pos, &f.radius);
            let p = rerun::Points2D::new(near.iter().map(|&i| [f.pos[i][0], -f.pos[i][2]]))
                .with_radii(near.iter().map(|&i| f.radius[i]))
                .with_colors(near.iter().map(|&i| colours[i]))
                .with_draw_order(DRAW_BEANS);
            self.rec.log("slice/particles", &p)?;
            // Spin marks: on each bean a line from its centre along its body x axis as the
            // slice plane shows it (shorter as the axis turns out of the plane), so a rolling
            // bean is seen to turn, as marked beans behind a glass wall are.
            if f.axis.len() == f.pos.len() {
                let marks = near.iter().map(|&i| {
                    let (c, a, r) = (f.pos[i], f.axis[i], 0.85 * f.radius[i]);
                    [[c[0], -c[2]], [c[0] + r * a[0], -(c[2] + r * a[2])]]
                });
                let s = rerun::LineStrips2D::new(marks)
                    .with_radii([0.0003])
                    .with_colors([[25, 25, 25, 255]])
                    .with_draw_order(DRAW_CONTACTS);
                self.rec.log("slice/spin", &s)?;
            }
        }
        let radii = f.radius.iter().copied();
        self.points("silo/particles", &f.pos, radii, colours, DRAW_BEANS)?;
        self.rec.log(
            "plots/kinetic_energy",
            &rerun::Scalars::single(f.kinetic_energy),
        )?;
        self.rec
            .log("plots/particles", &rerun::Scalars::single(f.count as f64))?;
        self.rec.log(
            "plots/discharged",
            &rerun::Scalars::single(f.discharged as f64),
        )?;
        self.rec.log(
            "plots/max_overlap_ratio",
            &rerun::Scalars::single(f.max_overlap_ratio),
        )?;
        if let Some(a) = f.arch_state {
            self.rec
                .log("plots/arch_state", &rerun::Scalars::single(a as f64))?;
            if f.arch_points.is_empty() {
                if self.arch_drawn {
                    self.rec.log("silo/arch", &rerun::Clear::recursive())?;
                    if self.slice.is_some() {
                        self.rec.log("slice/arch", &rerun::Clear::recursive())?;
                    }
                    self.arch_drawn = false;
                }
            } else {
                let radii = f.arch_radii.iter().map(|r| r * 1.1);
                let red = std::iter::repeat_n([220, 30, 30, 255], f.arch_points.len());
                self.points(
                    "silo/arch/particles",
                    &f.arch_points,
                    radii,
                    red,
                    DRAW_MARKS,
                )?;
                let chain = [f.arch_points.clone()];
                let white = [[255; 4]];
                self.strips(
                    "silo/arch/chain",
                    &chain,
                    [0.0008],
                    white,
                    false,
                    DRAW_MARKS,
                )?;
                if self.slice.is_some() {
                    // The dome inside a 3-D heap: its beans projected onto the slice, above
                    // the slice's own beans.
                    let p = rerun::Points2D::new(f.arch_points.iter().map(|p| [p[0], -p[2]]))
                        .with_radii(f.arch_radii.iter().map(|r| r * 1.1))
                        .with_colors([[220, 30, 30, 255]])
                        .with_draw_order(DRAW_MARKS);
                    self.rec.log("slice/arch", &p)?;
                }
                self.arch_drawn = true;
            }
        }
        if !f.contacts.is_empty() {
            let fmax = f.contact_force.iter().cloned().fold(1e-9f32, f32::max);
            let colours: Vec<[u8; 4]> = f
                .contact_force
                .iter()
                .map(|&c| {
                    let x = (c / fmax).clamp(0.0, 1.0);
                    [
                        (60.0 + 195.0 * x) as u8,
                        (60.0 * (1.0 - x)) as u8,
                        (200.0 * (1.0 - x)) as u8,
                        255,
                    ]
                })
                .collect();
            let radii: Vec<f32> = f
                .contact_force
                .iter()
                .map(|&c| 0.0003 + 0.0012 * (c / fmax).clamp(0.0, 1.0))
                .collect();
            let segs: Vec<Vec<[f32; 3]>> = f.contacts.iter().map(|s| s.to_vec()).collect();
            self.strips("silo/contacts", &segs, radii, colours, false, DRAW_CONTACTS)?;
            self.rec.log(
                "plots/max_contact_force",
                &rerun::Scalars::single(fmax as f64),
            )?;
        }
        if self.outlet {
            let n = f.resting_points.len();
            let blue = std::iter::repeat_n([30, 90, 230, 255], n);
            let radii = f.resting_radii.iter().map(|r| r + RING_M);
            self.points(
                "silo/outlet/resting",
                &f.resting_points,
                radii,
                blue,
                DRAW_RESTING,
            )?;
        }
        if !f.overlap_marks.is_empty() || self.marks_drawn {
            let n = f.overlap_marks.len();
            let magenta = std::iter::repeat_n([255, 0, 255, 255], n);
            let radii = std::iter::repeat_n(0.0015, n);
            self.points(
                "silo/overlaps",
                &f.overlap_marks,
                radii,
                magenta,
                DRAW_MARKS,
            )?;
            self.marks_drawn = !f.overlap_marks.is_empty();
        }
        Ok(())
    }

    fn pressure(
        &mut self,
        t: f64,
        walls: Vec<crate::measure::pressure::WallPressureFrame>,
    ) -> rerun::RecordingStreamResult<()> {
        set_sim_time(&self.rec, t);
        for w in walls {
            // One entity per wall and component, one series per segment (named segNN).
            for (kind, vals) in [("normal", &w.normal_pa), ("shear", &w.shear_pa)] {
                let path = format!("pressure/{}/{kind}", w.wall);
                if !self.pressure_named {
                    let names: Vec<String> =
                        (0..vals.len()).map(|i| format!("seg{i:02}")).collect();
                    self.rec
                        .log_static(path.clone(), &rerun::SeriesLines::new().with_names(names))?;
                }
                self.rec
                    .log(path, &rerun::Scalars::new(vals.iter().map(|&v| v as f64)))?;
            }
        }
        self.pressure_named = true;
        Ok(())
    }
}

fn open(target: &Target) -> Result<rerun::RecordingStream, String> {
    // Frames come a few per second of wall time: batch up to 5 s (or 8 MiB) per chunk, so a long
    // recording is not made of one small chunk per entity per frame.
    let batching = rerun::log::ChunkBatcherConfig {
        flush_tick: std::time::Duration::from_secs(5),
        flush_num_bytes: 8 * 1024 * 1024,
        ..rerun::log::ChunkBatcherConfig::DEFAULT
    };
    let builder = rerun::RecordingStreamBuilder::new("siloflow").batcher_config(batching);
    let file_sink = |p: &PathBuf| {
        rerun::sink::FileSink::new(p).map_err(|e| format!("cannot write {}: {e}", p.display()))
    };
    let res = match target {
        Target::File(p) => builder
            .save(p)
            .map_err(|e| format!("cannot write {}: {e}", p.display())),
        Target::FileAndConnect(p, addr) => {
            let uri = addr.parse().map_err(|e| format!("--connect {addr}: {e}"))?;
            builder
                .set_sinks((file_sink(p)?, rerun::sink::GrpcSink::new(uri)))
                .map_err(|e| e.to_string())
        }
        Target::FileAndSpawn(p) => {
            rerun::spawn(&Default::default())
                .map_err(|e| format!("--spawn: cannot start the viewer: {e}"))?;
            let uri = format!(
                "rerun+http://127.0.0.1:{}/proxy",
                rerun::DEFAULT_SERVER_PORT
            )
            .parse()
            .map_err(|e| format!("{e}"))?;
            builder
                .set_sinks((file_sink(p)?, rerun::sink::GrpcSink::new(uri)))
                .map_err(|e| e.to_string())
        }
    };
    res
}

/// Opens the recording (so an unwritable path fails before the simulation starts) and returns
/// the recorder thread. The thread ends, flushing and closing the recording, when every sender
/// of `rx` is gone.
pub fn spawn(
    target: Target,
    rx: Receiver<Message>,
) -> Result<std::thread::JoinHandle<Result<RecorderReport, String>>, String> {
    let rec = open(&target)?;
    Ok(std::thread::Builder::new()
        .name("recorder".into())
        .spawn(move || {
            let mut lg = Logger {
                rec,
                dim: 2,
                gate: None,
                gate_drawn: false,
                arch_drawn: false,
                marks_drawn: false,
                pressure_named: false,
                outlet: false,
                slice: None,
                scene: None,
            };
            let mut report = RecorderReport::default();
            let mut err = None;
            for msg in rx.iter() {
                if err.is_some() {
                    continue; // keep draining so the simulation never blocks
                }
                let r = match msg {
                    Message::Scene(s) => lg.scene(s),
                    Message::Frame(f) => {
                        report.frames += 1;
                        lg.frame(*f)
                    }
                    Message::Pressure { t, walls } => lg.pressure(t, walls),
                    Message::Arch {
                        t,
                        formed,
                        discharged,
                    } => {
                        set_sim_time(&lg.rec, t);
                        let kind = if formed { "formed" } else { "broken" };
                        lg.rec.log(
                            format!("plots/discharged/arch_{kind}"),
                            &rerun::Scalars::single(discharged as f64),
                        )
                    }
                    Message::Event { t, text, level } => {
                        set_sim_time(&lg.rec, t);
                        lg.rec
                            .log("events", &rerun::TextLog::new(text).with_level(level))
                    }
                };
                if let Err(e) = r {
                    err = Some(e.to_string());
                }
            }
            let flushed = lg.rec.flush_blocking();
            drop(lg);
            match (err, flushed) {
                (Some(e), _) => Err(format!("recording error: {e}")),
                (None, Err(e)) => Err(format!("recording flush error: {e}")),
                (None, Ok(())) => Ok(report),
            }
        })
        .expect("recorder thread"))
}
