//! Reading a `[[walls]]` entry with `stl`: a triangle-mesh wall (3-D) from an STL file
//! ([`crate::walls::stl`]), scaled by `stl_unit_m` (metres per file unit) and shifted by
//! `offset_m`, which may take the place of some of the silo's own walls (`replaces`: the
//! gate stays, since the scene opens it).

use super::errors::ScenarioError;
use super::fields::Ctx;
use super::schema::WallSec;
use super::silo::Silo;
use crate::math::{Real, Vector};
use crate::walls::mesh::Mesh;
use crate::walls::{stl, Wall, KEY_WALL_BITS};
use std::path::Path;

/// Most walls of a scene that holds a mesh: a contact's key keeps the wall's index in
/// [`KEY_WALL_BITS`] bits.
const MAX_WALLS_WITH_MESH: usize = 1 << KEY_WALL_BITS;

/// The mesh wall of entry `i` named `name`, its file read from `base` (the scenario's folder)
/// when relative, its grid made for queries within `reach` (m: the largest bean radius plus the
/// skin); and the silo walls it replaces.
pub(super) fn mesh_wall(
    cx: &Ctx,
    i: usize,
    w: &WallSec,
    name: String,
    base: &Path,
    reach: Real,
    silo: Option<&Silo>,
) -> Result<(Wall, Vec<String>), ScenarioError> {
    let key = |k: &str| format!("walls.{i}.{k}");
    let file = w.stl.as_deref().expect("an stl entry");
    let shape_keys = [
        ("a_m", w.a_m.is_some()),
        ("b_m", w.b_m.is_some()),
        ("corner_m", w.corner_m.is_some()),
        ("edge_a_m", w.edge_a_m.is_some()),
        ("edge_b_m", w.edge_b_m.is_some()),
    ];
    if let Some((k, _)) = shape_keys.iter().find(|(_, on)| *on) {
        return Err(cx.err(
            &key(k),
            "a mesh wall's shape is its STL file: leave out the segment and rectangle keys",
        ));
    }
    let unit = match w.stl_unit_m {
        Some(u) => cx.positive(&key("stl_unit_m"), u)?,
        None => 1.0,
    };
    let offset = match &w.offset_m {
        Some(o) => cx.vector(&key("offset_m"), o)?,
        None => Vector::zeros(),
    };
    let path = Path::new(file);
    let path = if path.is_relative() {
        base.join(path)
    } else {
        path.to_path_buf()
    };
    let tris = stl::read(&path).map_err(|e| {
        cx.err(
            &key("stl"),
            format!("{e} (a relative path is read from the scenario's folder)"),
        )
    })?;
    let corners: Vec<[Vector; 3]> = tris
        .iter()
        .map(|t| t.map(|v| Vector::new(v[0], v[1], v[2]) * unit + offset))
        .collect();
    let mesh = Mesh::new(&corners, reach)
        .map_err(|e| cx.err(&key("stl"), format!("{}: {e}", path.display())))?;
    let replaces = w.replaces.clone().unwrap_or_default();
    if !replaces.is_empty() {
        let Some(silo) = silo else {
            return Err(cx.err(
                &key("replaces"),
                "there is no `[silo]` whose walls the mesh could replace: leave `replaces` out",
            ));
        };
        let names: Vec<String> = silo.walls().into_iter().map(|w| w.name).collect();
        if let Some((k, r)) = replaces
            .iter()
            .enumerate()
            .find(|(k, r)| replaces[..*k].contains(r))
        {
            return Err(cx.err(
                &key("replaces"),
                format!(
                    "\"{r}\" is named twice (entries {} and {k}): name each wall once",
                    replaces.iter().position(|o| o == r).unwrap_or(0)
                ),
            ));
        }
        for r in &replaces {
            if r == "gate" {
                return Err(cx.err(
                    &key("replaces"),
                    "the gate cannot be replaced: the scene opens it at t = 0 (leave the outlet under the mesh open, over the gate)",
                ));
            }
            if !names.contains(r) {
                return Err(cx.err(
                    &key("replaces"),
                    format!(
                        "\"{r}\" is not a wall of this silo: its walls are {}",
                        names
                            .iter()
                            .filter(|n| *n != "gate")
                            .map(|n| format!("\"{n}\""))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
    }
    if let (false, Some(silo)) = (replaces.is_empty(), silo) {
        fits_silo(cx, i, &mesh, silo)?;
    }
    Ok((Wall::mesh(name, mesh), replaces))
}

/// A mesh that takes the place of silo walls stands where the silo does, at its size: the
/// fill, the outlet and the discharge bands still come from `[silo]`. A unit or an offset
/// given wrong puts it elsewhere, which is refused here (the fill's placement check then
/// catches a mesh of the right size that cuts into it).
fn fits_silo(cx: &Ctx, i: usize, mesh: &Mesh, silo: &Silo) -> Result<(), ScenarioError> {
    let (lo, hi) = mesh.bounds();
    let (span, height) = (silo.span(), silo.height);
    let across = (hi.x - lo.x).max(hi.y - lo.y);
    let units = "is `stl_unit_m` right (metres per file unit: 0.001 for a file in millimetres)?";
    if across > 4.0 * span || across < 0.25 * span {
        return Err(cx.err(
            &format!("walls.{i}.stl_unit_m"),
            format!("the mesh is {across:.4} m across and the silo {span} m (`[silo]`, which the fill and the outlet still come from): {units}"),
        ));
    }
    let box_ = format!(
        "x {:.4}..{:.4}, y {:.4}..{:.4}, z {:.4}..{:.4} m",
        lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
    );
    if !(lo.x <= 0.0 && hi.x >= 0.0 && lo.y <= 0.0 && hi.y >= 0.0) || hi.z < 0.0 || lo.z > height {
        return Err(cx.err(
            &format!("walls.{i}.offset_m"),
            format!("the mesh's box ({box_}) misses the silo (its axis x = y = 0, from the outlet at z = 0 up to {height} m): shift the mesh with `offset_m` (m, after `stl_unit_m`)"),
        ));
    }
    Ok(())
}

/// The check that a scene with a mesh has few enough walls for the contact keys.
pub(super) fn check_wall_count(
    cx: &Ctx,
    n_walls: usize,
    has_mesh: bool,
) -> Result<(), ScenarioError> {
    if has_mesh && n_walls > MAX_WALLS_WITH_MESH {
        return Err(cx.err(
            "walls",
            format!(
                "a scene with a mesh wall holds at most {MAX_WALLS_WITH_MESH} walls, this one {n_walls}: put the extra walls into the mesh"
            ),
        ));
    }
    Ok(())
}
