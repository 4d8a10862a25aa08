//! `siloflow collect DIR`: the table of a sweep (CSV and/or Parquet) and, if asked, a plot.
//!
//! It reads only the sweep's folder (`sweep.json` and the points' `summary.json`), so it works
//! the same on the results of the local pool and of a Slurm job, and while a sweep still runs
//! (points not done yet are rows with `state` = pending).

use super::layout::Manifest;
use super::table::Table;
use super::CollectArgs;
use std::path::PathBuf;

/// Entry point of `siloflow collect`; returns the exit code (0 written, 1 an error, 2 bad
/// arguments).
pub fn collect(args: CollectArgs) -> i32 {
    let m = match Manifest::read(&args.dir) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    let keys = args.keys.clone().unwrap_or_else(|| m.keys.clone());
    let table = match Table::build(&args.dir, &m, &keys) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    let outs = if args.out.is_empty() {
        vec![args.dir.join("table.csv")]
    } else {
        args.out.clone()
    };
    for out in &outs {
        let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("");
        let written = match ext {
            _ if out.as_os_str() == "-" => {
                print!("{}", table.to_csv());
                continue;
            }
            "csv" => std::fs::write(out, table.to_csv())
                .map_err(|e| format!("cannot write {}: {e}", out.display())),
            "parquet" => super::parquet_out::write(&table, out),
            _ => Err(format!(
                "--out {}: the table is written as .csv or .parquet (or - for CSV on stdout); \
                 give a file name ending in one of them",
                out.display()
            )),
        };
        match written {
            Ok(()) => eprintln!(
                "wrote {} ({} rows x {} columns)",
                out.display(),
                table.rows(),
                table.columns.len()
            ),
            Err(e) => {
                eprintln!("error: {e}");
                return 1;
            }
        }
    }
    let states = table
        .column("state")
        .map(|c| c.cells.clone())
        .unwrap_or_default();
    let count = |s: &str| states.iter().filter(|v| v.as_str() == Some(s)).count();
    eprintln!(
        "sweep \"{}\": {} point(s): {} done, {} failed, {} pending",
        m.name,
        table.rows(),
        count("done"),
        count("failed"),
        count("pending")
    );
    if let (Some(col), Some(axis)) = (&args.plot, &args.against) {
        let path = args.plot_out.clone().unwrap_or_else(|| {
            let clean = |s: &str| s.replace(|c: char| !c.is_ascii_alphanumeric(), "_");
            args.dir
                .join(format!("{}-vs-{}.svg", clean(col), clean(axis)))
        });
        let svg = match super::svg::plot(&table, col, axis) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {e}");
                return 2;
            }
        };
        if let Err(e) = std::fs::write(&path, svg) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return 1;
        }
        eprintln!("wrote {}", PathBuf::from(&path).display());
    }
    0
}
