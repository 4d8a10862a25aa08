//! Arch (clog) detection over the outlet.
//!
//! An arch is a chain of particles in mutual contact that spans the outlet, from the hopper wall
//! at one lip to the hopper wall at the other, while the flow has stopped: no particle has left
//! for `window_s` and the particles near the outlet are nearly at rest. At every output frame
//! [`ArchDetector::update`] decides between the states flowing -> arched (with the formation
//! time) -> broken (if it collapses) -> flowing.
//!
//! The chain is found in the contact graph of the particles near the outlet: particles are
//! added from the lowest upwards into a union-find until one touching the left wall and one
//! touching the right wall join; the height reached is the lowest spanning height, and the
//! shortest path (in particles) between the two walls among particles not above it is the arch.
//!
//! In 3-D the outlet is a round hole or a slot and the arch a dome, found by
//! [`super::dome::find_chain`] (beans resting on the outlet's walls that leave no way down);
//! the detector's states and events are the same.

use crate::engine::particles::Particles;
use crate::math::{Real, Vector};
#[cfg(not(dim3))]
use crate::walls::Wall;
use serde::Serialize;

#[cfg(dim3)]
pub use super::dome::{find_chain, Hole, Outlet};

/// Settings of the detector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArchSettings {
    /// Time without any discharge before the flow counts as stopped (s).
    pub window_s: Real,
    /// Mean speed of the particles near the outlet below which they count as at rest (m/s).
    pub rest_speed_m_s: Real,
    /// Contact tolerance: centres closer than r_i + r_j + tol touch (m).
    pub contact_tol_m: Real,
    /// Stop the run once an arch has held this long (s): the outlet counts as clogged for
    /// good. `None`: run to the end time.
    pub stop_when_held_s: Option<Real>,
}

impl Default for ArchSettings {
    fn default() -> Self {
        ArchSettings {
            window_s: 1.0,
            rest_speed_m_s: 0.01,
            contact_tol_m: 1e-5,
            stop_when_held_s: None,
        }
    }
}

/// The outlet the detector watches.
#[cfg(not(dim3))]
#[derive(Clone, Debug)]
pub struct Outlet {
    /// Left lip (m).
    pub left: Vector,
    /// Right lip (m).
    pub right: Vector,
    /// The wall the left end of an arch rests on.
    pub left_wall: Wall,
    /// The wall the right end of an arch rests on.
    pub right_wall: Wall,
}

#[cfg(not(dim3))]
impl Outlet {
    /// Outlet width (m).
    pub fn width(&self) -> Real {
        (self.right - self.left).norm()
    }

    fn centre(&self) -> Vector {
        (self.left + self.right) * 0.5
    }

    /// Whether a particle is in the region watched for arches: within 2.5 outlet widths of the
    /// outlet centre and not below the outlet.
    fn near(&self, x: &Vector) -> bool {
        let c = self.centre();
        x.y > c.y - 0.5 * self.width() && (x - c).norm() < 2.5 * self.width()
    }
}

/// A chain spanning the outlet (in 3-D a dome over it).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Chain {
    /// Particle ids, from the left wall to the right wall (in 3-D by angle about the outlet's
    /// centre).
    pub ids: Vec<u32>,
    /// Centres (m), in chain order.
    pub points: Vec<Vector>,
    /// Horizontal span between the outermost centres (m): in 3-D the largest horizontal
    /// distance between two of them.
    pub span_m: Real,
    /// Height of the highest centre above the outlet plane (m).
    pub height_m: Real,
}

/// The contact graph of the particles `idx`: for each, the positions in `idx` of those whose
/// centres are closer than r_i + r_j + `tol` (m). Shared by the 2-D chain and the 3-D dome.
pub(crate) fn contact_graph(p: &Particles, idx: &[usize], tol: Real) -> Vec<Vec<usize>> {
    let k = idx.len();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); k];
    for a in 0..k {
        for b in a + 1..k {
            let (i, j) = (idx[a], idx[b]);
            let cut = p.radius[i] + p.radius[j] + tol;
            if (p.pos[i] - p.pos[j]).norm_squared() < cut * cut {
                adj[a].push(b);
                adj[b].push(a);
            }
        }
    }
    adj
}

/// Finds the lowest chain of touching particles from `left_wall` to `right_wall` near the
/// outlet, by geometry alone (centres closer than r_i + r_j + tol; wall distance below r + tol).
#[cfg(not(dim3))]
pub fn find_chain(p: &Particles, outlet: &Outlet, tol: Real) -> Option<Chain> {
    let idx: Vec<usize> = (0..p.len()).filter(|&i| outlet.near(&p.pos[i])).collect();
    let k = idx.len();
    if k == 0 {
        return None;
    }
    let touches = |w: &Wall, i: usize| w.closest(&p.pos[i]).dist < p.radius[i] + tol;
    let left: Vec<bool> = idx.iter().map(|&i| touches(&outlet.left_wall, i)).collect();
    let right: Vec<bool> = idx
        .iter()
        .map(|&i| touches(&outlet.right_wall, i))
        .collect();
    let adj = contact_graph(p, &idx, tol);
    // Add nodes from the lowest up; stop when a left- and a right-touching node connect.
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| p.pos[idx[a]].y.total_cmp(&p.pos[idx[b]].y).then(a.cmp(&b)));
    let mut parent: Vec<usize> = (0..k).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut added = vec![false; k];
    let mut has_l = vec![false; k];
    let mut has_r = vec![false; k];
    let mut level = None;
    for &a in &order {
        added[a] = true;
        has_l[a] = left[a];
        has_r[a] = right[a];
        for &b in &adj[a] {
            if added[b] {
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                if ra != rb {
                    parent[rb] = ra;
                    has_l[ra] |= has_l[rb];
                    has_r[ra] |= has_r[rb];
                }
            }
        }
        let r = find(&mut parent, a);
        if has_l[r] && has_r[r] {
            level = Some(p.pos[idx[a]].y);
            break;
        }
    }
    let level = level?;
    // Shortest path (BFS) among nodes not above the level, from any left node to a right node.
    let ok = |a: usize| p.pos[idx[a]].y <= level;
    let mut prev = vec![usize::MAX; k];
    let mut seen = vec![false; k];
    let mut queue = std::collections::VecDeque::new();
    for a in 0..k {
        if left[a] && ok(a) {
            seen[a] = true;
            queue.push_back(a);
        }
    }
    let mut end = None;
    while let Some(a) = queue.pop_front() {
        if right[a] {
            end = Some(a);
            break;
        }
        for &b in &adj[a] {
            if !seen[b] && ok(b) {
                seen[b] = true;
                prev[b] = a;
                queue.push_back(b);
            }
        }
    }
    let mut path = vec![end?];
    while prev[*path.last().unwrap()] != usize::MAX {
        path.push(prev[*path.last().unwrap()]);
    }
    path.reverse();
    let pts: Vec<Vector> = path.iter().map(|&a| p.pos[idx[a]]).collect();
    let xs = pts.iter().map(|q| q.x);
    let span = xs.clone().fold(Real::NEG_INFINITY, Real::max) - xs.fold(Real::INFINITY, Real::min);
    let base = outlet.centre().y;
    Some(Chain {
        ids: path.iter().map(|&a| p.id[idx[a]]).collect(),
        points: pts.clone(),
        span_m: span,
        height_m: pts
            .iter()
            .map(|q| q.y - base)
            .fold(Real::NEG_INFINITY, Real::max),
    })
}

/// One arch, as the summary lists it.
#[derive(Clone, Debug, Serialize)]
pub struct ArchEvent {
    /// When the flow stopped: the last discharge before the arch (s).
    pub t_formed: Real,
    /// When the detector confirmed it (s).
    pub t_detected: Real,
    /// When it collapsed (s), or None if it held to the end.
    pub t_broken: Option<Real>,
    /// Particles in the chain.
    pub n_particles: usize,
    /// Horizontal span (m): in 3-D the largest horizontal distance between two of its centres.
    pub span_m: Real,
    /// Height of its highest centre above the outlet (m).
    pub height_m: Real,
    /// Particle ids, left to right.
    pub particle_ids: Vec<u32>,
}

/// State of the outlet.
#[derive(Clone, Debug, PartialEq)]
pub enum ArchState {
    /// Particles are leaving (or the flow has not stopped long enough).
    Flowing,
    /// An arch blocks the outlet.
    Arched(Chain),
}

/// Tracks the outlet frame by frame.
#[derive(Clone, Debug)]
pub struct ArchDetector {
    /// Settings.
    pub settings: ArchSettings,
    /// The outlet watched.
    pub outlet: Outlet,
    /// Current state.
    pub state: ArchState,
    /// All arches so far.
    pub events: Vec<ArchEvent>,
    last_discharge_t: Real,
    last_count: usize,
}

/// What changed at a frame.
#[derive(Clone, Debug, PartialEq)]
pub enum ArchChange {
    /// Nothing.
    None,
    /// An arch was confirmed.
    Formed,
    /// The arch collapsed.
    Broken,
}

impl ArchDetector {
    /// A detector for `outlet`, flowing at `t0` (s).
    pub fn new(outlet: Outlet, settings: ArchSettings, t0: Real) -> Self {
        ArchDetector {
            settings,
            outlet,
            state: ArchState::Flowing,
            events: Vec::new(),
            last_discharge_t: t0,
            last_count: 0,
        }
    }

    /// Mean speed (m/s) of the particles near the outlet.
    fn near_speed(&self, p: &Particles) -> Real {
        let mut s = 0.0;
        let mut n = 0;
        for i in 0..p.len() {
            if self.outlet.near(&p.pos[i]) {
                s += p.vel[i].norm();
                n += 1;
            }
        }
        if n == 0 {
            0.0
        } else {
            s / n as Real
        }
    }

    /// Updates the state at time `t` (s) with the discharged count so far.
    pub fn update(&mut self, p: &Particles, t: Real, discharged: usize) -> ArchChange {
        let flowed = discharged > self.last_count;
        if flowed {
            self.last_count = discharged;
            self.last_discharge_t = t;
        }
        match &self.state {
            ArchState::Flowing => {
                let stopped = t - self.last_discharge_t >= self.settings.window_s
                    && self.near_speed(p) < self.settings.rest_speed_m_s;
                if !stopped {
                    return ArchChange::None;
                }
                let Some(chain) = find_chain(p, &self.outlet, self.settings.contact_tol_m) else {
                    return ArchChange::None;
                };
                self.events.push(ArchEvent {
                    t_formed: self.last_discharge_t,
                    t_detected: t,
                    t_broken: None,
                    n_particles: chain.ids.len(),
                    span_m: chain.span_m,
                    height_m: chain.height_m,
                    particle_ids: chain.ids.clone(),
                });
                self.state = ArchState::Arched(chain);
                ArchChange::Formed
            }
            ArchState::Arched(chain) => {
                // Broken when particles leave again or the chain no longer spans.
                let still = !flowed
                    && find_chain(p, &self.outlet, self.settings.contact_tol_m)
                        .is_some_and(|c| c.ids.iter().any(|id| chain.ids.contains(id)));
                if still {
                    return ArchChange::None;
                }
                if let Some(e) = self.events.last_mut() {
                    e.t_broken = Some(t);
                }
                self.state = ArchState::Flowing;
                ArchChange::Broken
            }
        }
    }

    /// How long the standing arch has held at `t` (s), if one stands.
    pub fn held_for(&self, t: Real) -> Option<Real> {
        match (&self.state, self.events.last()) {
            (ArchState::Arched(_), Some(e)) => Some(t - e.t_formed),
            _ => None,
        }
    }

    /// Whether the standing arch has held for `stop_when_held_s` at `t`: the run may stop.
    pub fn clogged_for_good(&self, t: Real) -> bool {
        match (self.settings.stop_when_held_s, self.held_for(t)) {
            (Some(limit), Some(held)) => held >= limit,
            _ => false,
        }
    }

    /// The current chain, if arched.
    pub fn chain(&self) -> Option<&Chain> {
        match &self.state {
            ArchState::Arched(c) => Some(c),
            ArchState::Flowing => None,
        }
    }
}
