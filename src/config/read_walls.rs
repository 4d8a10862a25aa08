//! Reading `[[walls]]`: the extra walls of a scene, each with its velocity (m/s): segments in
//! 2-D, rectangles in 3-D, or in 3-D triangle meshes from STL files ([`super::read_mesh`]),
//! which may take the place of silo walls.

use super::errors::ScenarioError;
use super::fields::Ctx;
use super::schema::WallSec;
use super::silo::Silo;
use crate::math::{Real, Vector, DIM};
use crate::walls::Wall;
use std::path::Path;

/// The silo walls replaced by meshes: each one's name with its mesh's.
pub(super) type Replaced = Vec<(String, String)>;

/// `[[walls]]`: extra walls, each with its velocity (m/s): segments from `a_m` to `b_m` in
/// 2-D, rectangles with a corner `corner_m` and perpendicular edges `edge_a_m`, `edge_b_m` in
/// 3-D, or in 3-D triangle meshes from `stl` files (read from `base`, their grids made for
/// queries within `reach`, m), which may replace silo walls. Returns the walls and the names
/// of the silo walls replaced, each with the mesh that takes its place.
pub(super) fn walls(
    cx: &Ctx,
    ws: &[WallSec],
    base: &Path,
    reach: Real,
    silo: Option<&Silo>,
) -> Result<(Vec<Wall>, Replaced), ScenarioError> {
    let mut walls = Vec::new();
    // (Only a 3-D mesh replaces silo walls.)
    #[cfg_attr(not(dim3), allow(unused_mut))]
    let mut replaced = Replaced::new();
    let _ = (base, reach, silo);
    for (i, w) in ws.iter().enumerate() {
        let name = w.name.clone().unwrap_or_else(|| format!("wall_{i}"));
        let mut wall = if w.stl.is_some() {
            #[cfg(not(dim3))]
            return Err(cx.err(
                &format!("walls.{i}.stl"),
                "a triangle-mesh wall is 3-D: use it in a scenario with `dimension = 3`",
            ));
            #[cfg(dim3)]
            {
                let (wall, r) = super::read_mesh::mesh_wall(cx, i, w, name, base, reach, silo)?;
                if let Some(dup) = r.iter().find(|n| replaced.iter().any(|(o, _)| o == *n)) {
                    return Err(cx.err(
                        &format!("walls.{i}.replaces"),
                        format!("\"{dup}\" is replaced by an earlier mesh already: name it once"),
                    ));
                }
                replaced.extend(r.into_iter().map(|o| (o, wall.name.clone())));
                wall
            }
        } else {
            let mesh_keys = [
                ("stl_unit_m", w.stl_unit_m.is_some()),
                ("offset_m", w.offset_m.is_some()),
                ("replaces", w.replaces.is_some()),
            ];
            if let Some((k, _)) = mesh_keys.iter().find(|(_, on)| *on) {
                return Err(cx.err(
                    &format!("walls.{i}.{k}"),
                    "is a key of a mesh wall: give the mesh's `stl` file, or leave it out",
                ));
            }
            wall_shape(cx, i, w, name)?
        };
        if let Some(v) = &w.velocity_m_s {
            wall.vel = cx.vector(&format!("walls.{i}.velocity_m_s"), v)?;
        }
        walls.push(wall);
    }
    #[cfg(dim3)]
    {
        let silo_walls = silo.map_or(0, |s| s.walls().len());
        let has_mesh = ws.iter().any(|w| w.stl.is_some());
        super::read_mesh::check_wall_count(cx, silo_walls + walls.len(), has_mesh)?;
    }
    Ok((walls, replaced))
}

/// The keys of wall `i` that give its shape in this dimension, read; the others refused.
fn shape_keys<'a>(
    cx: &Ctx,
    i: usize,
    w: &'a WallSec,
    need: &[(&str, &'a Option<Vec<Real>>)],
    refuse: &[(&str, bool)],
) -> Result<Vec<Vector>, ScenarioError> {
    if let Some((k, _)) = refuse.iter().find(|(_, present)| *present) {
        return Err(cx.err(
            &format!("walls.{i}.{k}"),
            format!(
                "is a key of {} walls; a {DIM}-D wall takes {}",
                if DIM == 2 { "3-D" } else { "2-D" },
                need.iter()
                    .map(|(k, _)| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    let _ = w;
    need.iter()
        .map(|(k, v)| match v {
            Some(v) => cx.vector(&format!("walls.{i}.{k}"), v),
            None => Err(cx.err(&format!("walls.{i}"), format!("needs `{k}` (m)"))),
        })
        .collect()
}

/// A segment wall (2-D).
#[cfg(not(dim3))]
fn wall_shape(cx: &Ctx, i: usize, w: &WallSec, name: String) -> Result<Wall, ScenarioError> {
    let refuse = [
        ("corner_m", w.corner_m.is_some()),
        ("edge_a_m", w.edge_a_m.is_some()),
        ("edge_b_m", w.edge_b_m.is_some()),
    ];
    let v = shape_keys(cx, i, w, &[("a_m", &w.a_m), ("b_m", &w.b_m)], &refuse)?;
    if (v[1] - v[0]).norm() <= 0.0 {
        return Err(cx.err(&format!("walls.{i}.b_m"), "the wall's two ends coincide"));
    }
    Ok(Wall::new(name, v[0], v[1]))
}

/// A rectangle wall (3-D).
#[cfg(dim3)]
fn wall_shape(cx: &Ctx, i: usize, w: &WallSec, name: String) -> Result<Wall, ScenarioError> {
    let refuse = [("a_m", w.a_m.is_some()), ("b_m", w.b_m.is_some())];
    let need = [
        ("corner_m", &w.corner_m),
        ("edge_a_m", &w.edge_a_m),
        ("edge_b_m", &w.edge_b_m),
    ];
    let v = shape_keys(cx, i, w, &need, &refuse)?;
    let (la, lb) = (v[1].norm(), v[2].norm());
    if la <= 0.0 || lb <= 0.0 {
        return Err(cx.err(
            &format!("walls.{i}"),
            "a rectangle's edges must have a length",
        ));
    }
    if v[1].dot(&v[2]).abs() > 1e-9 * la * lb {
        return Err(cx.err(
            &format!("walls.{i}.edge_b_m"),
            "must be perpendicular to `edge_a_m` (the wall is a rectangle)",
        ));
    }
    Ok(Wall::rectangle(name, v[0], v[1], v[2]))
}
