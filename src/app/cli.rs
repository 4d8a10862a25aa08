//! Command line (clap): `siloflow` (default scene), `siloflow run`, `siloflow check`,
//! `siloflow mesh`, `siloflow bench`, and (2-D crate) `siloflow sweep`, `siloflow collect`, `siloflow render`
//! and `siloflow figure`.

use crate::config::check::check;
use crate::config::{Scenario, ScenarioError};
use crate::io::snapshot::Message;
use crate::scene::{self, RunOptions};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The default scene, embedded so `siloflow` runs with nothing else on disk.
pub const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/default.toml");

static STOP: AtomicBool = AtomicBool::new(false);

/// siloflow: discrete-element simulation of granular flow in silos, recorded to Rerun (.rrd).
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scenario file and record it.
    Run(RunArgs),
    /// Parse a scenario, print the numbers it implies, and fail if it is invalid or unstable.
    Check {
        /// Scenario file (TOML).
        scenario: PathBuf,
    },
    /// Write a 3-D scenario's walls (all but the gate) as one STL mesh, to edit in CAD and
    /// read back as a `[[walls]]` entry with `stl` and `replaces`.
    Mesh {
        /// Scenario file (TOML), 3-D.
        scenario: PathBuf,
        /// Facets round each round wall (its rims cut into this many arcs).
        #[arg(long, default_value_t = 48)]
        facets: usize,
        /// The STL file to write (ASCII).
        #[arg(long)]
        out: PathBuf,
    },
    /// Benchmarks: work-precision of the integrators, validation against physics.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// Run a parameter sweep here on a pool of runs, or as a Slurm job array (README "Sweeps").
    #[cfg(not(dim3))]
    Sweep(crate::app::sweep::SweepArgs),
    /// Merge a sweep's summaries into one table (CSV, Parquet) and plot a column.
    #[cfg(not(dim3))]
    Collect(crate::app::sweep::CollectArgs),
    /// Run one point of a written sweep (what each Slurm array task runs).
    #[cfg(not(dim3))]
    #[command(hide = true)]
    SweepTask(crate::app::sweep::TaskArgs),
    /// Draw a saved state (--save-state) as a PNG: beans, walls, axes in metres.
    #[cfg(not(dim3))]
    Render(crate::app::figure::RenderArgs),
    /// Make one of the paper's figures as a PNG, simulating what is not kept yet.
    #[cfg(not(dim3))]
    Figure(crate::app::figure::FigureArgs),
}

#[derive(Subcommand, Debug)]
enum BenchCommand {
    /// Error against a reference and run time, per integrator over a ladder of dt; writes
    /// work-precision.csv, .md and .png (error against run time, with the seeds' error bars).
    WorkPrecision {
        /// A shorter ladder and three seeds (minutes instead of tens of minutes).
        #[arg(long)]
        quick: bool,
        /// Directory for the two files.
        #[arg(long, default_value = ".")]
        out_dir: PathBuf,
    },
    /// Clogging over the outlet of the Fig. 7 silo, over outlets and seeds; writes clogging.md.
    Clogging {
        /// Outlet widths (m).
        #[arg(long, value_delimiter = ',', default_value = "0.04,0.06,0.08")]
        outlets: Vec<f64>,
        /// Number of seeds per outlet.
        #[arg(long, default_value_t = 5)]
        seeds: u64,
        /// Beans per run (the paper's mix).
        #[arg(long, default_value_t = 7500)]
        particles: usize,
        /// Longest discharge per run (s).
        #[arg(long, default_value_t = 60.0)]
        max_time: f64,
        /// Use this restitution for all contacts instead of the paper scenes' gamma reading.
        #[arg(long)]
        restitution: Option<f64>,
        /// Output file.
        #[arg(long, default_value = "clogging.md")]
        out: PathBuf,
    },
    /// Times the step's kernels on a scenario's settled scene, on 1 and 2 threads.
    Kernels {
        /// Scenario (default: scenarios/bench_reference.toml).
        #[arg(default_value = "scenarios/bench_reference.toml")]
        scenario: PathBuf,
        /// Calls per kernel (in ten batches; the fastest batch's mean is reported).
        #[arg(long, default_value_t = 200)]
        reps: usize,
        /// Thread counts to time, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
        threads: Vec<usize>,
    },
    /// Probes the machine the speed figures come from: the round trip of a cache line between
    /// two threads, a floating-point loop on one and on two threads, cache and memory latency.
    Host,
    /// Restitution sweep, Beverloo fit, Janssen column; writes validation.md.
    Validate {
        /// Output file.
        #[arg(long, default_value = "validation.md")]
        out: PathBuf,
    },
}

#[derive(clap::Args, Debug, Default)]
struct RunArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Recording to write (default: recordings/NAME.rrd); the summary goes beside it.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Simulated time after t = 0 (s), overriding the scenario's duration.
    #[arg(long)]
    duration: Option<f64>,
    /// Threads for the force loops (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Also stream to a Rerun viewer spawned from `rerun` on the PATH.
    #[arg(long)]
    spawn: bool,
    /// Also stream to a Rerun viewer at this address (rerun+http://HOST:PORT/proxy).
    #[arg(long)]
    connect: Option<String>,
    /// Run even if `check` finds the time step unstable.
    #[arg(long)]
    force: bool,
    /// Continue from a state saved with --save-state (bitwise as the uninterrupted run).
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Save the final state (positions, velocities, spins, contact springs) to this file.
    #[arg(long)]
    save_state: Option<PathBuf>,
    /// Settle the lattice fill again instead of reusing the cache.
    #[arg(long)]
    no_cache: bool,
    /// Where settled lattice fills are cached.
    #[arg(long, default_value = "recordings/cache")]
    cache_dir: PathBuf,
}

fn fail_scenario(e: ScenarioError) -> i32 {
    eprintln!("error: {e}");
    2
}

/// The `dimension` of the scenario the command line names (2 when it names none, or the file
/// cannot say): the `siloflow` binary runs the engine of that dimension, whose own reading of
/// the file reports any error in it. `sweep`, `collect` and `sweep-task` name no scenario and
/// so run on the 2-D engine, the one that has them; each point's `siloflow run` is dispatched
/// again by the binary from the point's own `dimension`.
pub fn dimension_of_args() -> i64 {
    let scenario = match Cli::try_parse().map(|c| c.command) {
        Ok(Some(Command::Run(a))) => a.scenario,
        Ok(Some(Command::Check { scenario })) => scenario,
        Ok(Some(Command::Mesh { scenario, .. })) => scenario,
        Ok(Some(Command::Bench {
            what: BenchCommand::Kernels { scenario, .. },
        })) => scenario,
        _ => return 2,
    };
    std::fs::read_to_string(scenario).map_or(2, |s| crate::config::dimension_of(&s))
}

/// Entry point; returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match cli.command {
        None => {
            let scn = match Scenario::from_str(DEFAULT_SCENARIO, "default") {
                Ok(s) => s,
                Err(e) => return fail_scenario(e),
            };
            eprintln!("siloflow: running the default scene (scenarios/default.toml, embedded)");
            let args = RunArgs {
                cache_dir: PathBuf::from("recordings/cache"),
                ..RunArgs::default()
            };
            run(scn, args, Path::new("recordings/default.rrd"))
        }
        Some(Command::Check { scenario }) => match Scenario::from_path(&scenario) {
            Err(e) => fail_scenario(e),
            Ok(scn) => {
                let rep = check(&scn);
                // A mesh's slivers are left out: said at every run, not only by `check`.
                for line in rep.meshes.iter().filter(|l| !l.contains("(0 without area")) {
                    eprintln!("siloflow: {line}");
                }
                print!("{rep}");
                if let Err(e) = scene::check_start(&scn) {
                    eprintln!("error: {e}");
                    return 2;
                }
                if rep.is_stable() {
                    0
                } else {
                    3
                }
            }
        },
        Some(Command::Mesh {
            scenario,
            facets,
            out,
        }) => match Scenario::from_path(&scenario) {
            Err(e) => fail_scenario(e),
            Ok(scn) => write_mesh(&scn, facets, &out),
        },
        Some(Command::Bench { what }) => bench(what),
        #[cfg(not(dim3))]
        Some(Command::Sweep(args)) => crate::app::sweep::sweep(args),
        #[cfg(not(dim3))]
        Some(Command::Collect(args)) => crate::app::sweep::collect(args),
        #[cfg(not(dim3))]
        Some(Command::SweepTask(args)) => crate::app::sweep::sweep_task(args),
        #[cfg(not(dim3))]
        Some(Command::Render(args)) => crate::app::figure::render(args),
        #[cfg(not(dim3))]
        Some(Command::Figure(args)) => crate::app::figure::figure(args),
        Some(Command::Run(args)) => {
            let scn = match Scenario::from_path(&args.scenario) {
                Ok(s) => s,
                Err(e) => return fail_scenario(e),
            };
            let out = args
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from(format!("recordings/{}.rrd", scn.name)));
            run(scn, args, &out)
        }
    }
}

/// `siloflow mesh`: the scene's walls but the gate, faceted ([`crate::walls::facets`]; a
/// mesh wall's own triangles), as one ASCII STL solid.
#[cfg(dim3)]
fn write_mesh(scn: &Scenario, facets: usize, out: &Path) -> i32 {
    use crate::walls::facets::{of_walls, MIN_FACETS};
    if facets < MIN_FACETS {
        eprintln!("error: --facets {facets}: a round wall needs at least {MIN_FACETS} facets round (48 by default)");
        return 2;
    }
    let tris: Vec<crate::walls::stl::Triangle> = of_walls(&scn.all_walls(), facets)
        .into_iter()
        .map(|t| t.map(|v| [v.x, v.y, v.z]))
        .collect();
    if tris.is_empty() {
        eprintln!("error: {} has no wall but the gate to write", scn.name);
        return 2;
    }
    let text = crate::walls::stl::write_ascii(&scn.name, &tris);
    if let Err(e) = std::fs::write(out, text) {
        eprintln!("error: cannot write {}: {e}", out.display());
        return 1;
    }
    eprintln!(
        "siloflow: wrote {} triangles of {}'s walls (all but the gate) to {} (metres)",
        tris.len(),
        scn.name,
        out.display()
    );
    0
}

/// A 2-D scene has no mesh.
#[cfg(not(dim3))]
fn write_mesh(_scn: &Scenario, _facets: usize, _out: &Path) -> i32 {
    eprintln!("error: `mesh` writes a 3-D silo's walls: give it a scenario with `dimension = 3`");
    2
}

/// The benchmarks and studies are the 2-D engine's (the reference scene, the paper's silo),
/// except the kernel timings, which time a 3-D scene's kernels too.
#[cfg(dim3)]
fn bench(what: BenchCommand) -> i32 {
    match what {
        BenchCommand::Kernels {
            scenario,
            reps,
            threads,
        } => bench_kernels(&scenario, reps, &threads),
        _ => {
            eprintln!("error: the benchmarks and studies other than `bench kernels` run on the 2-D engine");
            2
        }
    }
}

/// `siloflow bench kernels`: a table of the step's kernels on the scenario's settled scene,
/// per thread count.
fn bench_kernels(scenario: &Path, reps: usize, threads: &[usize]) -> i32 {
    let scn = match Scenario::from_path(scenario) {
        Ok(s) => s,
        Err(e) => return fail_scenario(e),
    };
    println!("| kernel | threads | elements | time per call (us) | elements per s |\n|---|---|---|---|---|");
    for &threads in threads {
        for k in crate::app::kernels::kernels(&scn, threads, reps) {
            println!(
                "| {} | {threads} | {} {} | {:.1} | {:.3e} |",
                k.name,
                k.elements,
                k.unit,
                k.seconds * 1e6,
                k.elements as f64 / k.seconds
            );
        }
    }
    0
}

#[cfg(not(dim3))]
fn bench(what: BenchCommand) -> i32 {
    match what {
        BenchCommand::WorkPrecision { quick, out_dir } => {
            let t = std::time::Instant::now();
            eprintln!(
                "siloflow: work-precision benchmark{}",
                if quick { " (quick)" } else { "" }
            );
            use crate::app::work_precision as wp;
            let rows = wp::work_precision(quick, true);
            let header = format!(
                "Produced by `siloflow bench work-precision{}` in {:.0} s on this machine (each run on one thread; a silo case's seeds side by side). Relative errors against an analytic value or, for the silo, of the seeds' mean against the mean of a velocity-Verlet run at a 4x finer dt over the same seeds; +- is one standard error of that difference from the seeds, and the spread is the seed-to-seed standard deviation of one reference run. \"blew up\": the run diverged or the guard stopped it. Run time: wall-clock seconds of one run of the case.",
                if quick { " --quick" } else { "" },
                t.elapsed().as_secs_f64(),
            );
            let title = format!(
                "Work-precision: relative error against run time{}",
                if quick { " [quick]" } else { "" }
            );
            let w = std::fs::create_dir_all(&out_dir)
                .map_err(|e| e.to_string())
                .and_then(|_| {
                    let csv = out_dir.join("work-precision.csv");
                    std::fs::write(&csv, wp::to_csv(&rows)).map_err(|e| e.to_string())?;
                    let md = out_dir.join("work-precision.md");
                    std::fs::write(&md, wp::to_markdown(&rows, &header))
                        .map_err(|e| e.to_string())?;
                    let png = wp::plot(&rows, &title)?;
                    crate::app::figure::png_out::write(&png, &out_dir.join("work-precision.png"))
                        .map(|_| ())
                });
            match w {
                Ok(()) => {
                    eprintln!(
                        "wrote {}/work-precision.csv, .md and .png",
                        out_dir.display()
                    );
                    0
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    1
                }
            }
        }
        BenchCommand::Clogging {
            outlets,
            seeds,
            particles,
            max_time,
            restitution,
            out,
        } => {
            let seeds: Vec<u64> = (1..=seeds).collect();
            eprintln!(
                "siloflow: clogging sweep, {} runs",
                outlets.len() * seeds.len()
            );
            let md = crate::app::validate::clogging(
                &outlets,
                &seeds,
                particles,
                max_time,
                restitution,
                true,
            );
            match std::fs::write(&out, md) {
                Ok(()) => {
                    eprintln!("wrote {}", out.display());
                    0
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    1
                }
            }
        }
        BenchCommand::Kernels {
            scenario,
            reps,
            threads,
        } => bench_kernels(&scenario, reps, &threads),
        BenchCommand::Host => {
            let h = crate::app::bench::host_probe();
            println!(
                "host: cache-line round trip between two threads {:.0} ns; compute loop {:.3} s on one thread, {:.3} s on two at once; dependent loads {:.1} ns in 4 MiB, {:.1} ns in 64 MiB",
                h.core_to_core_ns, h.compute_one_s, h.compute_two_s, h.load_4mib_ns, h.load_64mib_ns
            );
            0
        }
        BenchCommand::Validate { out } => {
            eprintln!("siloflow: validation runs (a few minutes)");
            let md = crate::app::validate::validate(true);
            match std::fs::write(&out, md) {
                Ok(()) => {
                    eprintln!("wrote {}", out.display());
                    0
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    1
                }
            }
        }
    }
}

fn run(scn: Scenario, args: RunArgs, out: &Path) -> i32 {
    let rep = check(&scn);
    if !rep.is_stable() {
        eprint!("{rep}");
        if args.force {
            eprintln!("warning: running an unstable scenario because --force was given");
        } else {
            eprintln!(
                "error: refusing to run an unstable scenario (pass --force to run it anyway)"
            );
            return 3;
        }
    }
    if let Some(dir) = out.parent() {
        if !dir.as_os_str().is_empty() {
            if let Err(e) = std::fs::create_dir_all(dir) {
                eprintln!("error: cannot create {}: {e}", dir.display());
                return 1;
            }
        }
    }
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            eprintln!("siloflow: second interrupt, exiting now");
            std::process::exit(130);
        }
        eprintln!("siloflow: stopping after this step; the recording is being closed");
    });
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = args.threads.unwrap_or(cores);
    if threads > cores {
        // The step's threads wait on each other every step: with more of them than cores the
        // one waited for is often not running, which makes the run several times slower.
        eprintln!(
            "warning: --threads {threads} is more than the {cores} cores this machine gives: \
             the threads will wait for each other's turns; --threads {cores} runs faster"
        );
    }
    let (tx, rx) = crossbeam_channel::bounded::<Message>(16);
    let recorder = match start_recorder(&args, out, rx) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return 1;
        }
    };
    eprintln!(
        "siloflow: {} - {} particles, dt = {:.4e} s, {} threads",
        scn.name,
        scn.build_world().particles.len(),
        scn.dt,
        threads
    );
    let sim = {
        let scn = scn.clone();
        let duration = args.duration;
        let start = scene::StartFrom {
            resume: args.resume.clone(),
            cache_dir: (!args.no_cache).then(|| args.cache_dir.clone()),
            save_state: args.save_state.clone(),
        };
        std::thread::Builder::new()
            .name("simulation".into())
            .spawn(move || {
                let opts = RunOptions {
                    duration,
                    threads,
                    stop: &STOP,
                    progress: true,
                    max_overlap_ratio: 0.5,
                };
                scene::run(&scn, &opts, &start, &tx)
                // tx dropped here: the recorder finishes the file.
            })
            .expect("simulation thread")
    };
    let summary = sim.join();
    let rec_result = recorder.map(|h| h.join());
    let mut summary = match summary {
        Ok(Ok(s)) => s,
        Ok(Err(e)) => {
            eprintln!("error: {e}");
            let _ = rec_result;
            return 2;
        }
        Err(_) => {
            eprintln!(
                "error: the simulation thread panicked; the recording written so far is kept"
            );
            return 101;
        }
    };
    let mut code = 0;
    match rec_result {
        Some(Ok(Ok(_))) => summary.recording = Some(out.display().to_string()),
        Some(Ok(Err(e))) => {
            eprintln!("error: {e}");
            code = 1;
        }
        Some(Err(_)) => {
            eprintln!("error: the recorder thread panicked");
            code = 1;
        }
        None => {}
    }
    let summary_path = out.with_extension("summary.json");
    match serde_json::to_string_pretty(&summary) {
        Ok(js) => {
            if let Err(e) = std::fs::write(&summary_path, js + "\n") {
                eprintln!("error: cannot write {}: {e}", summary_path.display());
                code = 1;
            }
        }
        Err(e) => eprintln!("error: summary: {e}"),
    }
    eprintln!(
        "siloflow: {} after {} steps ({:.3} s simulated, {:.1} s wall, {:.3e} particle-steps/s); {} discharged",
        summary.status,
        summary.steps,
        summary.sim_time_s,
        summary.wall_time_s,
        summary.particle_steps_per_s,
        summary.discharged
    );
    if let Some(r) = &summary.stop_reason {
        eprintln!("siloflow: stopped: {r}");
    }
    if summary.recording.is_some() {
        eprintln!(
            "recording: {}  (open it with: rerun {})",
            out.display(),
            out.display()
        );
    }
    eprintln!("summary:   {}", summary_path.display());
    match summary.status.as_str() {
        "completed" => code,
        "interrupted" => 130,
        _ => 4,
    }
}

#[cfg(feature = "rerun")]
type RecorderHandle = std::thread::JoinHandle<Result<crate::io::recorder::RecorderReport, String>>;
#[cfg(not(feature = "rerun"))]
type RecorderHandle = std::thread::JoinHandle<Result<(), String>>;

#[cfg(feature = "rerun")]
fn start_recorder(
    args: &RunArgs,
    out: &Path,
    rx: crossbeam_channel::Receiver<Message>,
) -> Result<Option<RecorderHandle>, String> {
    use crate::io::recorder::Target;
    let target = match (&args.connect, args.spawn) {
        (Some(a), _) => Target::FileAndConnect(out.to_path_buf(), a.clone()),
        (None, true) => Target::FileAndSpawn(out.to_path_buf()),
        (None, false) => Target::File(out.to_path_buf()),
    };
    crate::io::recorder::spawn(target, rx).map(Some)
}

#[cfg(not(feature = "rerun"))]
fn start_recorder(
    args: &RunArgs,
    _out: &Path,
    rx: crossbeam_channel::Receiver<Message>,
) -> Result<Option<RecorderHandle>, String> {
    if args.spawn || args.connect.is_some() {
        return Err("this build has no Rerun support (built without the `rerun` feature)".into());
    }
    eprintln!("warning: built without the `rerun` feature: no .rrd is written, only the summary");
    // Drain the channel so the simulation never blocks.
    std::thread::spawn(move || for _ in rx.iter() {});
    Ok(None)
}
