//! The snapshot of a scene sent to the recorder at each output frame.

use crate::io::snapshot::{Frame, OutletView};
use crate::math::{body_axis, project, Real, DIM};

use super::Scene;

/// The frame of the scene now, with its largest overlap / radius `max_overlap_ratio`.
pub fn frame(sc: &Scene, max_overlap_ratio: Real) -> Frame {
    let w = &sc.world;
    let log = &sc.log;
    let p = &w.particles;
    let (mut contacts, mut contact_force, mut overlap_marks) = (Vec::new(), Vec::new(), Vec::new());
    if sc.force_network || sc.overlap_mark_ratio.is_some() {
        let nl = &w.nl;
        for k in 0..nl.len() {
            let (i, j) = (nl.first[k] as usize, nl.second[k] as usize);
            let d = p.pos[i] - p.pos[j];
            let ov = p.radius[i] + p.radius[j] - d.norm();
            if ov <= 0.0 {
                continue;
            }
            let (a, b) = (project(&p.pos[i]), project(&p.pos[j]));
            if sc.force_network {
                contacts.push([a, b]);
                let f = nl.force.get(k).map_or(0.0, |f| f.dot(&d.normalize()));
                contact_force.push(f as f32);
            }
            if let Some(th) = sc.overlap_mark_ratio {
                if ov / p.radius[i].min(p.radius[j]) > th {
                    overlap_marks.push(std::array::from_fn(|k| 0.5 * (a[k] + b[k])));
                }
            }
        }
    }
    let (mut resting_points, mut resting_radii) = (Vec::new(), Vec::new());
    if let Some(o) = outlet_view(sc) {
        let slow2 = (o.rest_speed_m_s as Real).powi(2);
        for (i, x) in p.pos.iter().enumerate() {
            let c = project(x);
            if o.contains(c) && p.vel[i].norm_squared() < slow2 {
                resting_points.push(c);
                resting_radii.push(p.radius[i] as f32);
            }
        }
    }
    let chain = sc.arch.as_ref().and_then(|a| a.chain());
    let (arch_points, arch_radii) = match chain {
        Some(c) => (
            c.points.iter().map(project).collect(),
            c.ids
                .iter()
                .map(|&id| w.nl.slot_of(id).map_or(0.003, |s| p.radius[s]) as f32)
                .collect(),
        ),
        None => (Vec::new(), Vec::new()),
    };
    Frame {
        arch_state: sc.arch.as_ref().map(|a| a.chain().is_some() as u8),
        arch_points,
        arch_radii,
        contacts,
        contact_force,
        overlap_marks,
        resting_points,
        resting_radii,
        t: w.time,
        step: w.steps,
        ids: p.id.clone(),
        pos: p.pos.iter().map(project).collect(),
        radius: p.radius.iter().map(|&r| r as f32).collect(),
        axis: if DIM == 3 {
            p.rot.iter().map(|q| project(&body_axis(q))).collect()
        } else {
            Vec::new()
        },
        class: p.class.clone(),
        stratum: p.stratum.clone(),
        kinetic_energy: p.kinetic_energy(),
        count: p.len(),
        discharged: log.discharged,
        max_overlap_ratio,
        wall_active: w.walls.list.iter().map(|w| w.active).collect(),
    }
}

/// The outlet close-up of a 2-D scene whose outlet an arch detector watches (a 3-D scene shows
/// its mid-plane slice instead).
pub fn outlet_view(sc: &Scene) -> Option<OutletView> {
    #[cfg(dim3)]
    {
        let _ = sc;
        None
    }
    #[cfg(not(dim3))]
    {
        let a = sc.arch.as_ref()?;
        let c = project(&((a.outlet.left + a.outlet.right) * 0.5));
        Some(OutletView {
            centre: c,
            width: a.outlet.width() as f32,
            rest_speed_m_s: a.settings.rest_speed_m_s as f32,
        })
    }
}
