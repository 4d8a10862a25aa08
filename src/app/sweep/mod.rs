//! Parameter sweeps: many runs of one scenario over a grid (or a zip) of values, on this
//! machine or as a Slurm job array, merged into one table.
//!
//! A sweep file (TOML, [`spec`]) names a base scenario, fixed `set` keys and `axes` (dotted
//! scenario keys with lists of values). [`expand`] turns it into points: the base scenario with
//! the point's values written in (toml_edit, so the file keeps its comments), each parsed with
//! [`Scenario::from_str`](crate::config::Scenario::from_str) so a bad key or value is reported
//! with the point before anything runs. [`layout`] writes them out:
//!
//! ```text
//! OUT/NAME/sweep.json            the points and their axis values (what collect reads)
//! OUT/NAME/point-0007/scenario.toml, summary.json, status.json, log.txt [, run.rrd]
//! OUT/NAME/cache/                settled lattice fills shared by the points
//! OUT/NAME/sweep.sbatch, slurm/  the Slurm job script and its per-task output (--slurm)
//! ```
//!
//! A point is run by a child process of the same binary, `siloflow run POINT/scenario.toml
//! --out POINT/run.rrd --threads T --cache-dir OUT/NAME/cache` ([`point`]); the local pool
//! ([`pool`]) keeps a bounded number of them busy, a Slurm task ([`slurm`]) runs one through
//! the hidden `siloflow sweep-task POINT` subcommand. A point is done when its `summary.json`
//! says `completed`; done points are skipped on the next call, failed ones are retried only
//! with `--retry-failed`, interrupted ones run again. [`mod@collect`] merges the summaries into a
//! table ([`table`]: CSV, [`parquet_out`]: Parquet) and [`svg`] plots one column against an axis.
//!
//! Interface to the rest of the crate, kept small on purpose: [`SweepArgs`], [`CollectArgs`]
//! and [`TaskArgs`] (clap) with their entry points [`sweep`], [`collect()`] and [`sweep_task`],
//! called from `app::cli`; of the crate it uses `Scenario::from_str`, `config::check::check`
//! (a warning for points whose time step the run would refuse) and the key names of
//! `io::summary::Summary` (listed in [`keys`], checked against a real summary by the tests).
//! The `siloflow` binary registers the 3-D engine's reader of a point
//! ([`expand::read_3d_with`]), so 3-D points are checked too. Everything else goes through
//! the `siloflow run` command line, its exit codes and its summary file.

pub mod collect;
mod dotted;
pub mod expand;
pub mod keys;
pub mod layout;
pub mod parquet_out;
pub mod point;
pub mod pool;
pub mod slurm;
pub mod spec;
pub mod svg;
pub mod table;

use std::path::PathBuf;

pub use collect::collect;

/// `siloflow sweep`: run a sweep on this machine or submit it to Slurm.
#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    /// Sweep file (TOML): base scenario, axes, outputs (README "Sweeps").
    pub sweep: PathBuf,
    /// Points run at once (default: the machine's cores); with --slurm, the most array tasks
    /// running at once (the array's %N).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Threads per run (default: the cores divided by --jobs, at least 1; with --slurm each
    /// run gets --cpus-per-task threads).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Folder for the sweeps; this one goes to OUT/NAME.
    #[arg(long, default_value = "recordings/sweeps")]
    pub out: PathBuf,
    /// Run again the points that failed before (they are skipped and reported otherwise).
    #[arg(long)]
    pub retry_failed: bool,
    /// Check the sweep and print its points (and, with --slurm, the job script); write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Write the points and a job-array script and submit it with sbatch instead of running here.
    #[arg(long)]
    pub slurm: bool,
    /// Slurm partition (sbatch --partition).
    #[arg(long, requires = "slurm")]
    pub partition: Option<String>,
    /// Slurm time limit per task (sbatch --time, e.g. 02:00:00).
    #[arg(long, requires = "slurm")]
    pub time: Option<String>,
    /// Cores per Slurm task; each run gets as many threads.
    #[arg(long, requires = "slurm", default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Wait until every task of the job ended, then print their states.
    #[arg(long, requires = "slurm")]
    pub wait: bool,
    /// Seconds between two looks at the queue with --wait.
    #[arg(long, requires = "wait", default_value_t = 5.0)]
    pub poll_s: f64,
}

/// `siloflow collect`: one table of a sweep's points, and a plot.
#[derive(clap::Args, Debug, Clone)]
pub struct CollectArgs {
    /// The sweep's folder (OUT/NAME, the one holding sweep.json).
    pub dir: PathBuf,
    /// Table to write, by its extension: .csv or .parquet (may be given twice; default
    /// DIR/table.csv).
    #[arg(long)]
    pub out: Vec<PathBuf>,
    /// Summary keys to keep instead of the sweep file's, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub keys: Option<Vec<String>>,
    /// Plot this column (SVG) ...
    #[arg(long, requires = "against")]
    pub plot: Option<String>,
    /// ... against this axis (or any numeric column); one series per value of the other axes.
    #[arg(long, requires = "plot")]
    pub against: Option<String>,
    /// Where the plot goes (default DIR/COLUMN-vs-AXIS.svg).
    #[arg(long, requires = "plot")]
    pub plot_out: Option<PathBuf>,
}

/// `siloflow sweep-task POINT` (hidden): run one point of a written sweep, as a Slurm task does.
#[derive(clap::Args, Debug, Clone)]
pub struct TaskArgs {
    /// The point's folder (OUT/NAME/point-0007).
    pub point: PathBuf,
    /// Threads for the run.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Keep the run's recording (run.rrd).
    #[arg(long)]
    pub keep_recording: bool,
    /// Where settled fills are cached (default: the sweep's cache/ beside the point).
    #[arg(long)]
    pub cache_dir: Option<PathBuf>,
}

/// Entry point of `siloflow sweep`; returns the exit code: 0 every point done, 1 some failed
/// (or the job could not be submitted), 2 the sweep file is invalid, 130 interrupted.
pub fn sweep(args: SweepArgs) -> i32 {
    let sweep = match expand::Sweep::load(&args.sweep) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    for w in &sweep.warnings {
        eprintln!("warning: {w}");
    }
    let dir = args.out.join(&sweep.spec.name);
    if args.dry_run {
        print!("{}", sweep.describe(&dir));
        if args.slurm {
            match slurm::script(&sweep, &dir, &args) {
                Ok(s) => print!("{s}"),
                Err(e) => {
                    eprintln!("error: {e}");
                    return 1;
                }
            }
        }
        return 0;
    }
    // A local pool holds the folder from before it is written until its last run ended.
    let lock = if args.slurm {
        None
    } else {
        match pool::Lock::take(&dir) {
            Ok(l) => Some(l),
            Err(e) => {
                eprintln!("error: {e}");
                return 1;
            }
        }
    };
    if let Err(e) = layout::write(&sweep, &dir) {
        eprintln!("error: {e}");
        return 1;
    }
    let code = if args.slurm {
        slurm::submit(&sweep, &dir, &args)
    } else {
        pool::run(&sweep, &dir, &args)
    };
    drop(lock);
    code
}

/// Entry point of the hidden `siloflow sweep-task`; returns the exit code: 0 done, 1 failed,
/// 130 interrupted (the point runs again on the next submission).
pub fn sweep_task(args: TaskArgs) -> i32 {
    slurm::task(&args)
}
