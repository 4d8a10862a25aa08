//! Time integrators, chosen per scenario, with their stability limits.
//!
//! - [`Integrator::VelocityVerlet`] (default): kick-drift-kick, the dashpot sees the half-step
//!   velocity (as LAMMPS `nve/sphere`). Stable for a damped spring while
//!   w0 dt < 2 (sqrt(1 + zeta^2) - zeta) (notes/physics.md).
//! - [`Integrator::PaperCentralDifference`]: the paper's eq. 25-26 exactly as printed,
//!   w(n+1) = w(n-1) + 2 dt P(n), z(n+1) = z(n-1) + 2 dt w(n+1). Because z uses w(n+1) this is
//!   unstable even for an undamped spring (largest root about 1 + w0 dt). Kept so the literal
//!   reading is reachable; `siloflow check` refuses it.
//! - [`Integrator::VerletImplicitDashpot`]: velocity Verlet whose dashpot is integrated exactly
//!   over the step for the contact's two-body problem: the dashpot coefficient is replaced by
//!   eta' = m* (1 - exp(-eta dt / m*)) / dt, which is eta for eta dt << m* and never removes more
//!   than the relative normal velocity in one step. Heavy damping (Table 1 read literally,
//!   zeta = 50) then no longer forces dt below 2 m*/eta: the limit is w0 dt < 2 as undamped.
//!   It under-damps, relative to the linear dashpot, when eta dt / m* is not small. The share
//!   1 - exp(-eta dt / m*) of the relative velocity one step removes is capped at
//!   [`IMPLICIT_DASHPOT_CAP`]: exact for one pair, a share near 1 over-corrects a bean that
//!   several neighbours press at once (the damping of its contacts adds up, and its velocity
//!   flips sign and grows each step: a dense pile settled under weaker damping and then
//!   switched to Table 1's literal eta rang up within 150 steps; with the cap it rests).
//! - [`Integrator::Leapfrog`]: the classic two-step leapfrog, eq. 26 with w(n):
//!   z(n+1) = z(n-1) + 2 dt w(n). Stable undamped for w0 dt < 1, but any dashpot gives a
//!   parasitic root of modulus 1 + lambda dt > 1 (lambda = eta / m*).
//!
//! The per-particle update functions here are called from the particle loop of
//! [`crate::engine::World::step`].

use crate::math::{
    orientation_turned, orientations_turned, AngVector, Orientation, Real, Vector, UP,
};

/// Largest share of a contact's relative normal velocity that the implicit dashpot removes in
/// one step (-). A bean pressed by Z neighbours at once loses up to about Z times the share
/// of its velocity per step (a loose, Gershgorin bound on the contacts' damping matrix), and
/// the step is stable while that stays below 2. Of the shares tried on a dense 2-D pile of
/// the paper's mix switched to the literal eta (1, uncapped, and 1/2), 1/2 kept it at rest.
pub const IMPLICIT_DASHPOT_CAP: Real = 0.5;

/// Time integration scheme.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Velocity Verlet (kick-drift-kick), the default.
    VelocityVerlet,
    /// Velocity Verlet with the dashpot integrated exactly per contact (stable for heavy damping).
    VerletImplicitDashpot,
    /// The paper's eq. 25-26 exactly as printed (unstable).
    PaperCentralDifference,
    /// Two-step leapfrog, eq. 26 with w(n) (unstable with any damping).
    Leapfrog,
}

/// Stability of a scheme on one contact (a damped oscillator of natural frequency w0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stability {
    /// Stable for dt below this value (s).
    Below(Real),
    /// Unstable for every dt > 0; the factor is the growth per step at the given dt.
    Never {
        /// Growth of the amplitude per step at the dt asked about.
        growth_per_step: Real,
    },
}

impl Integrator {
    /// Name used in scenario files and summaries.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::VelocityVerlet => "velocity_verlet",
            Integrator::VerletImplicitDashpot => "verlet_implicit_dashpot",
            Integrator::PaperCentralDifference => "paper_central_difference",
            Integrator::Leapfrog => "leapfrog",
        }
    }

    /// Parses a scenario name.
    pub fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "velocity_verlet" => Integrator::VelocityVerlet,
            "verlet_implicit_dashpot" => Integrator::VerletImplicitDashpot,
            "paper_central_difference" => Integrator::PaperCentralDifference,
            "leapfrog" => Integrator::Leapfrog,
            _ => return None,
        })
    }

    /// All names, for error messages.
    pub const NAMES: &'static str =
        "\"velocity_verlet\", \"verlet_implicit_dashpot\", \"paper_central_difference\", \"leapfrog\"";

    /// All schemes, for sweeps.
    pub const ALL: [Integrator; 4] = [
        Integrator::VelocityVerlet,
        Integrator::VerletImplicitDashpot,
        Integrator::PaperCentralDifference,
        Integrator::Leapfrog,
    ];

    /// Whether the scheme is a velocity Verlet (kick-drift-kick) variant.
    pub fn is_verlet(&self) -> bool {
        matches!(
            self,
            Integrator::VelocityVerlet | Integrator::VerletImplicitDashpot
        )
    }

    /// The dashpot coefficient (N s/m) the scheme applies for a contact of reduced mass
    /// `m_eff` (kg) and damping `eta` (N s/m) at step `dt` (s).
    #[inline(always)]
    pub fn effective_eta(&self, eta: Real, m_eff: Real, dt: Real) -> Real {
        match self {
            Integrator::VerletImplicitDashpot => {
                let x = eta * dt / m_eff;
                if x < 1e-6 {
                    eta * (1.0 - 0.5 * x)
                } else {
                    m_eff * (1.0 - (-x).exp()).min(IMPLICIT_DASHPOT_CAP) / dt
                }
            }
            _ => eta,
        }
    }

    /// Whether the scheme keeps the previous step's state (two-step schemes).
    pub fn two_step(&self) -> bool {
        !self.is_verlet()
    }

    /// Stability on a linear spring-dashpot of natural frequency `w0` (rad/s) and damping ratio
    /// `zeta`, evaluated at time step `dt` (s) for the growth factor of unstable schemes.
    pub fn stability(&self, w0: Real, zeta: Real, dt: Real) -> Stability {
        match self {
            Integrator::VelocityVerlet => {
                Stability::Below(2.0 * ((1.0 + zeta * zeta).sqrt() - zeta) / w0)
            }
            Integrator::VerletImplicitDashpot => {
                // The effective damping ratio at the limit dt is what the scheme applies there;
                // iterate the fixed point dt = 2 (sqrt(1 + z'^2) - z') / w0 (z' <= zeta).
                let mut dt_lim: Real = 2.0 / w0;
                for _ in 0..50 {
                    let m: Real = 1.0; // zeta' depends on eta dt / m* = 2 zeta w0 dt only
                    let eta = 2.0 * zeta * w0 * m;
                    let z_eff = self.effective_eta(eta, m, dt_lim) / (2.0 * w0 * m);
                    dt_lim = 2.0 * ((1.0 + z_eff * z_eff).sqrt() - z_eff) / w0;
                }
                Stability::Below(dt_lim)
            }
            Integrator::PaperCentralDifference => Stability::Never {
                growth_per_step: 1.0 + w0 * dt,
            },
            Integrator::Leapfrog => {
                if zeta > 0.0 {
                    let l = 2.0 * zeta * w0 * dt;
                    Stability::Never {
                        growth_per_step: l + (l * l + 1.0).sqrt(),
                    }
                } else {
                    Stability::Below(1.0 / w0)
                }
            }
        }
    }
}

/// Velocity Verlet, first half: v += a dt/2, x += v dt; the same for the spin, and the
/// orientation turned by the half-step spin over dt ([`orientation_turned`]: theta + w dt in
/// 2-D, the quaternion's exact rotation in 3-D).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn verlet_kick_drift(
    x: &mut Vector,
    v: &mut Vector,
    rot: &mut Orientation,
    omega: &mut AngVector,
    acc: Vector,
    alpha: AngVector,
    dt: Real,
) {
    *v += acc * (0.5 * dt);
    *omega += alpha * (0.5 * dt);
    *x += *v * dt;
    *rot = orientation_turned(*rot, *omega, dt);
}

/// Velocity Verlet, second half: v += a dt/2 with the new acceleration.
#[inline(always)]
pub fn verlet_kick(v: &mut Vector, omega: &mut AngVector, acc: Vector, alpha: AngVector, dt: Real) {
    *v += acc * (0.5 * dt);
    *omega += alpha * (0.5 * dt);
}

/// One run of consecutive particles for the slice-level Verlet passes: the state it updates
/// and the force, torque and inverse mass / inertia it reads (all the same length).
pub struct VerletRun<'a> {
    /// Positions (m).
    pub x: &'a mut [Vector],
    /// Velocities (m/s).
    pub v: &'a mut [Vector],
    /// Orientations (an angle (rad) in 2-D, a unit quaternion in 3-D).
    pub rot: &'a mut [Orientation],
    /// Angular velocities (rad/s).
    pub omega: &'a mut [AngVector],
    /// Forces (N).
    pub force: &'a [Vector],
    /// Torques (N m).
    pub torque: &'a [AngVector],
    /// Inverse masses (1/kg).
    pub inv_mass: &'a [Real],
    /// Inverse moments of inertia (1/(kg m^2)).
    pub inv_inertia: &'a [Real],
}

/// What [`verlet_kick_drift_run`] reports of its run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriftReport {
    /// Some particle ended farther than the limit from its reference position.
    pub moved: bool,
    /// The lowest centre height after the drift (m): its component along [`UP`].
    pub lowest: Real,
}

/// [`verlet_kick_drift`] over a run, with acceleration `force / m + g`, comparing each new
/// position with `x_ref` (squared distance against `limit2`, m^2). The same arithmetic, particle
/// by particle, as the single-particle function; written over equal-length slices without
/// branches so that it vectorises, and compiled for AVX-512 where the CPU has it (no fused
/// multiply-add: bitwise the same results).
///
/// With `before = Some((g0, dt0))` each particle first takes the previous step's last
/// half-kick, [`verlet_kick`] with acceleration `force / m + g0` over `dt0`, that was left
/// pending (see [`crate::engine::World::step_deferring_kick`]): the same operations as that
/// kick made in its own pass, so the same values, with the data read once.
pub fn verlet_kick_drift_run(
    r: VerletRun,
    x_ref: &[Vector],
    g: Vector,
    dt: Real,
    limit2: Real,
    before: Option<(Vector, Real)>,
) -> DriftReport {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F.
            return unsafe { kick_drift_avx512(r, x_ref, g, dt, limit2, before) };
        }
        #[cfg(not(dim3))]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2.
            return unsafe { avx2::kick_drift(r, x_ref, g, dt, limit2, before) };
        }
        #[cfg(dim3)]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2.
            return unsafe { kick_drift_avx2(r, x_ref, g, dt, limit2, before) };
        }
    }
    kick_drift_body(r, x_ref, g, dt, limit2, before)
}

/// The 3-D kick-drift compiled for AVX2 (no fused multiply-add: the same operations, so the
/// same bits as [`kick_drift_body`] without it).
#[cfg(all(target_arch = "x86_64", dim3))]
#[target_feature(enable = "avx2")]
unsafe fn kick_drift_avx2(
    r: VerletRun,
    x_ref: &[Vector],
    g: Vector,
    dt: Real,
    limit2: Real,
    before: Option<(Vector, Real)>,
) -> DriftReport {
    kick_drift_body(r, x_ref, g, dt, limit2, before)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn kick_drift_avx512(
    r: VerletRun,
    x_ref: &[Vector],
    g: Vector,
    dt: Real,
    limit2: Real,
    before: Option<(Vector, Real)>,
) -> DriftReport {
    kick_drift_body(r, x_ref, g, dt, limit2, before)
}

#[inline(always)]
fn kick_drift_body(
    r: VerletRun,
    x_ref: &[Vector],
    g: Vector,
    dt: Real,
    limit2: Real,
    before: Option<(Vector, Real)>,
) -> DriftReport {
    let m = r.x.len();
    let (v, rot, om) = (&mut r.v[..m], &mut r.rot[..m], &mut r.omega[..m]);
    let (f, t, im, ii, xr) = (
        &r.force[..m],
        &r.torque[..m],
        &r.inv_mass[..m],
        &r.inv_inertia[..m],
        &x_ref[..m],
    );
    let x = r.x;
    // One loop each way (a constant parameter), so that neither branches inside.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn run<const BEFORE: bool>(
        (x, v, rot, om): (
            &mut [Vector],
            &mut [Vector],
            &mut [Orientation],
            &mut [AngVector],
        ),
        (f, t, im, ii): (&[Vector], &[AngVector], &[Real], &[Real]),
        (g, dt): (Vector, Real),
        (g0, dt0): (Vector, Real),
    ) {
        // [`verlet_kick_drift`], its orientation turned in a loop of its own: the same
        // operations on each particle, but the linear loop stays free of the 3-D quaternion's
        // (which kept it from vectorising).
        for k in 0..x.len() {
            if BEFORE {
                verlet_kick(&mut v[k], &mut om[k], f[k] * im[k] + g0, t[k] * ii[k], dt0);
            }
            let acc = f[k] * im[k] + g;
            let alpha = t[k] * ii[k];
            verlet_kick(&mut v[k], &mut om[k], acc, alpha, dt);
            x[k] += v[k] * dt;
        }
        orientations_turned(rot, om, dt);
    }
    let (state, forces) = ((&mut *x, &mut *v, &mut *rot, &mut *om), (f, t, im, ii));
    match before {
        Some(due) => run::<true>(state, forces, (g, dt), due),
        None => run::<false>(state, forces, (g, dt), (g, 0.0)),
    }
    drift_report(x, xr, limit2)
}

/// The 2-D kick-drift with explicit AVX2 lanes, for CPUs without AVX-512: compiled for AVX2,
/// the particle-by-particle loop vectorises across particles and spends its time interleaving
/// and de-interleaving the (x, y) pairs (shuffle-bound). Here
/// the linear part works on the components as they lie, two particles per vector, each
/// particle's inverse mass repeated across its two components (one shuffle), and the report is
/// taken from the new positions while they are in registers. The same operations in the same
/// order per component as [`kick_drift_body`], so bitwise the same results (tested).
#[cfg(all(target_arch = "x86_64", not(dim3)))]
mod avx2 {
    use super::*;
    use std::arch::x86_64::*;

    /// As [`kick_drift_body`].
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn kick_drift(
        r: VerletRun,
        x_ref: &[Vector],
        g: Vector,
        dt: Real,
        limit2: Real,
        before: Option<(Vector, Real)>,
    ) -> DriftReport {
        let m = r.x.len();
        let (x, v, rot, om) = (r.x, &mut r.v[..m], &mut r.rot[..m], &mut r.omega[..m]);
        let (f, t, im, ii, xr) = (
            &r.force[..m],
            &r.torque[..m],
            &r.inv_mass[..m],
            &r.inv_inertia[..m],
            &x_ref[..m],
        );
        let quads = m / 4;
        // Angular part: scalars per particle, a plain loop (it vectorises as it is).
        let dt0 = before.map(|(_, dt0)| dt0);
        for k in 0..4 * quads {
            if let Some(dt0) = dt0 {
                om[k] += t[k] * ii[k] * (0.5 * dt0);
            }
            om[k] += t[k] * ii[k] * (0.5 * dt);
            rot[k] += om[k] * dt;
        }
        // Linear part, four particles (two vectors of (x, y, x, y)) at a time.
        let (xp, vp, fp) = (
            x.as_mut_ptr() as *mut f64,
            v.as_mut_ptr() as *mut f64,
            f.as_ptr() as *const f64,
        );
        let rp = xr.as_ptr() as *const f64;
        let gv = _mm256_setr_pd(g.x, g.y, g.x, g.y);
        let (g0, h0) = before.map_or((g, 0.0), |(g0, dt0)| (g0, 0.5 * dt0));
        let g0v = _mm256_setr_pd(g0.x, g0.y, g0.x, g0.y);
        let (h0v, hv, dtv) = (
            _mm256_set1_pd(h0),
            _mm256_set1_pd(0.5 * dt),
            _mm256_set1_pd(dt),
        );
        let lim = _mm256_set1_pd(limit2);
        let (mut low, mut moved) = (_mm256_set1_pd(Real::INFINITY), _mm256_setzero_pd());
        let due = before.is_some();
        // SAFETY: every access is below 4 * quads <= m particles of slices of length m.
        unsafe {
            // One pair of particles: (x, y) of particle 2c and 2c + 1 at flat offset 4c.
            let two = |o: usize, k: usize| {
                let mi = _mm256_permute4x64_pd::<0x50>(_mm256_castpd128_pd256(_mm_loadu_pd(
                    im.as_ptr().add(k),
                )));
                let fv = _mm256_loadu_pd(fp.add(o));
                let mut vv = _mm256_loadu_pd(vp.add(o));
                if due {
                    let a = _mm256_add_pd(_mm256_mul_pd(fv, mi), g0v);
                    vv = _mm256_add_pd(vv, _mm256_mul_pd(a, h0v));
                }
                let a = _mm256_add_pd(_mm256_mul_pd(fv, mi), gv);
                vv = _mm256_add_pd(vv, _mm256_mul_pd(a, hv));
                _mm256_storeu_pd(vp.add(o), vv);
                let xv = _mm256_add_pd(_mm256_loadu_pd(xp.add(o)), _mm256_mul_pd(vv, dtv));
                _mm256_storeu_pd(xp.add(o), xv);
                xv
            };
            for q in 0..quads {
                let (xa, xb) = (two(8 * q, 4 * q), two(8 * q + 4, 4 * q + 2));
                let da = _mm256_sub_pd(xa, _mm256_loadu_pd(rp.add(8 * q)));
                let db = _mm256_sub_pd(xb, _mm256_loadu_pd(rp.add(8 * q + 4)));
                let (sa, sb) = (_mm256_mul_pd(da, da), _mm256_mul_pd(db, db));
                // dx^2 + dy^2 per particle (in the order 0, 2, 1, 3), as `norm_squared`.
                let d2 = _mm256_add_pd(_mm256_unpacklo_pd(sa, sb), _mm256_unpackhi_pd(sa, sb));
                moved = _mm256_or_pd(moved, _mm256_cmp_pd::<_CMP_GT_OQ>(d2, lim));
                // y < low ? y : low, the select of `drift_report`.
                low = _mm256_min_pd(_mm256_unpackhi_pd(xa, xb), low);
            }
        }
        // The particles after the last four: the per-particle pass.
        let tail = 4 * quads..m;
        let rest = kick_drift_body(
            VerletRun {
                x: &mut x[tail.clone()],
                v: &mut v[tail.clone()],
                rot: &mut rot[tail.clone()],
                omega: &mut om[tail.clone()],
                force: &f[tail.clone()],
                torque: &t[tail.clone()],
                inv_mass: &im[tail.clone()],
                inv_inertia: &ii[tail.clone()],
            },
            &xr[tail],
            g,
            dt,
            limit2,
            before,
        );
        let (mut lows, mut flags) = ([0.0; 4], [0.0; 4]);
        // SAFETY: four lanes into four reals.
        unsafe {
            _mm256_storeu_pd(lows.as_mut_ptr(), low);
            _mm256_storeu_pd(flags.as_mut_ptr(), moved);
        }
        DriftReport {
            moved: rest.moved || flags.iter().any(|f| f.to_bits() != 0),
            lowest: lows
                .iter()
                .fold(rest.lowest, |a, &b| if b < a { b } else { a }),
        }
    }
}

/// Whether some `x` lies farther than `sqrt(limit2)` from its `x_ref`, and the lowest height
/// `x[UP]` (y in 2-D, z in 3-D).
/// Kept out of the update loop, whose running minimum (a reduction in order) would stop it
/// from vectorising: here eight lanes keep their own minimum and flag, exact in any order.
#[inline(always)]
fn drift_report(x: &[Vector], x_ref: &[Vector], limit2: Real) -> DriftReport {
    const L: usize = 8;
    let (mut low, mut moved) = ([Real::INFINITY; L], [false; L]);
    let (xc, x_tail) = x.as_chunks::<L>();
    let (rc, r_tail) = x_ref[..x.len()].as_chunks::<L>();
    let lane = |low: &mut Real, moved: &mut bool, x: &Vector, r: &Vector| {
        *moved |= (x - r).norm_squared() > limit2;
        // A select, not `min`: NaN positions are caught by the blow-up checks.
        *low = if x[UP] < *low { x[UP] } else { *low };
    };
    for (xs, rs) in xc.iter().zip(rc) {
        for l in 0..L {
            lane(&mut low[l], &mut moved[l], &xs[l], &rs[l]);
        }
    }
    for (l, (xk, rk)) in x_tail.iter().zip(r_tail).enumerate() {
        lane(&mut low[l], &mut moved[l], xk, rk);
    }
    DriftReport {
        moved: moved.iter().any(|&m| m),
        lowest: low
            .iter()
            .fold(Real::INFINITY, |a, &b| if b < a { b } else { a }),
    }
}

/// [`verlet_kick`] over a run (positions and rotations untouched), acceleration
/// `force / m + g`; vectorised and dispatched like [`verlet_kick_drift_run`].
pub fn verlet_kick_run(r: VerletRun, g: Vector, dt: Real) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F.
            return unsafe { kick_avx512(r, g, dt) };
        }
    }
    kick_body(r, g, dt)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn kick_avx512(r: VerletRun, g: Vector, dt: Real) {
    kick_body(r, g, dt)
}

#[inline(always)]
fn kick_body(r: VerletRun, g: Vector, dt: Real) {
    let m = r.v.len();
    let (v, om) = (r.v, &mut r.omega[..m]);
    let (f, t, im, ii) = (
        &r.force[..m],
        &r.torque[..m],
        &r.inv_mass[..m],
        &r.inv_inertia[..m],
    );
    for k in 0..m {
        let acc = f[k] * im[k] + g;
        let alpha = t[k] * ii[k];
        verlet_kick(&mut v[k], &mut om[k], acc, alpha, dt);
    }
}

/// State of one particle for the two-step schemes: current (n) and previous (n-1).
pub struct TwoStep<'a> {
    /// Position z(n) (m).
    pub x: &'a mut Vector,
    /// Velocity w(n) (m/s).
    pub v: &'a mut Vector,
    /// Orientation (an angle (rad) in 2-D, a unit quaternion in 3-D).
    pub rot: &'a mut Orientation,
    /// Angular velocity (rad/s).
    pub omega: &'a mut AngVector,
    /// Position z(n-1) (m).
    pub px: &'a mut Vector,
    /// Velocity w(n-1) (m/s).
    pub pv: &'a mut Vector,
    /// Orientation at n-1.
    pub prot: &'a mut Orientation,
    /// Angular velocity at n-1 (rad/s).
    pub pomega: &'a mut AngVector,
}

impl Integrator {
    /// One step of a two-step scheme with P(n) = (`acc`, `alpha`). On the very first step,
    /// when no state n-1 exists, a semi-implicit Euler step starts the recursion.
    #[inline(always)]
    pub fn two_step_update(
        &self,
        s: TwoStep,
        acc: Vector,
        alpha: AngVector,
        dt: Real,
        first: bool,
    ) {
        let (x0, v0, r0, w0) = (*s.x, *s.v, *s.rot, *s.omega);
        if first {
            *s.v = v0 + acc * dt;
            *s.omega = w0 + alpha * dt;
            *s.x = x0 + *s.v * dt;
            *s.rot = orientation_turned(r0, *s.omega, dt);
        } else {
            // Eq. 25: w(n+1) = w(n-1) + 2 dt P(n).
            *s.v = *s.pv + acc * (2.0 * dt);
            *s.omega = *s.pomega + alpha * (2.0 * dt);
            match self {
                // Eq. 26 as printed: z(n+1) = z(n-1) + 2 dt w(n+1).
                Integrator::PaperCentralDifference => {
                    *s.x = *s.px + *s.v * (2.0 * dt);
                    *s.rot = orientation_turned(*s.prot, *s.omega, 2.0 * dt);
                }
                // Leapfrog: z(n+1) = z(n-1) + 2 dt w(n).
                _ => {
                    *s.x = *s.px + v0 * (2.0 * dt);
                    *s.rot = orientation_turned(*s.prot, w0, 2.0 * dt);
                }
            }
        }
        *s.px = x0;
        *s.pv = v0;
        *s.prot = r0;
        *s.pomega = w0;
    }
}

#[cfg(all(test, not(dim3)))]
mod tests {
    use super::*;

    /// The slice pass gives, particle by particle, the single-particle update bit for bit, and
    /// its report (moved flag, lowest height) equals a direct scan, for runs of every length
    /// around the eight-lane blocks of the report (tails included).
    #[test]
    fn kick_drift_run_matches_the_particle_update_and_reports_exactly() {
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as Real / (1u64 << 53) as Real - 0.5
        };
        let (g, dt) = (Vector::new(0.0, 9.81), 5.2711e-6);
        for m in 0..40 {
            let vecs = |r: &mut dyn FnMut() -> Real| -> Vec<Vector> {
                (0..m).map(|_| Vector::from_fn(|_, _| r())).collect()
            };
            let (x0, v0, f, x_ref) = (
                vecs(&mut rnd),
                vecs(&mut rnd),
                vecs(&mut rnd),
                vecs(&mut rnd),
            );
            let angs =
                |r: &mut dyn FnMut() -> Real| -> Vec<AngVector> { (0..m).map(|_| r()).collect() };
            let (rot0, om0, t) = (angs(&mut rnd), angs(&mut rnd), angs(&mut rnd));
            let im: Vec<Real> = (0..m).map(|_| 1.0 + rnd()).collect();
            let ii: Vec<Real> = (0..m).map(|_| 1.0 + rnd()).collect();
            // Without and with a half-kick due from a step with another dt and gravity.
            let due = [None, Some((Vector::new(0.3, 9.0), 0.8 * dt))];
            // The limits: none, some and all moved, and just below and at the largest squared
            // displacement (exactly one particle reported, then none: the report must take
            // every particle's own displacement).
            let largest = |before: Option<(Vector, Real)>| {
                (0..m)
                    .map(|k| {
                        let (mut a, mut b, mut c, mut d) = (x0[k], v0[k], rot0[k], om0[k]);
                        if let Some((g0, dt0)) = before {
                            verlet_kick(&mut b, &mut d, f[k] * im[k] + g0, t[k] * ii[k], dt0);
                        }
                        let (acc, alpha) = (f[k] * im[k] + g, t[k] * ii[k]);
                        verlet_kick_drift(&mut a, &mut b, &mut c, &mut d, acc, alpha, dt);
                        (a - x_ref[k]).norm_squared()
                    })
                    .fold(0.0, Real::max)
            };
            for (limit2, before) in due.into_iter().flat_map(|d| {
                let top = largest(d);
                [
                    0.0,
                    0.3,
                    10.0,
                    top,
                    f64::from_bits(top.to_bits().max(1) - 1),
                ]
                .map(|l| (l, d))
            }) {
                // The pass this CPU runs, and the AVX2 one where the CPU has AVX2 (a CPU with
                // AVX-512 runs another).
                for variant in 0..2 {
                    #[cfg(target_arch = "x86_64")]
                    if variant == 1 && !std::arch::is_x86_feature_detected!("avx2") {
                        continue;
                    }
                    #[cfg(not(target_arch = "x86_64"))]
                    if variant == 1 {
                        continue;
                    }
                    let (mut x, mut v, mut rot, mut om) =
                        (x0.clone(), v0.clone(), rot0.clone(), om0.clone());
                    let run = VerletRun {
                        x: &mut x,
                        v: &mut v,
                        rot: &mut rot,
                        omega: &mut om,
                        force: &f,
                        torque: &t,
                        inv_mass: &im,
                        inv_inertia: &ii,
                    };
                    let rep = if variant == 0 {
                        verlet_kick_drift_run(run, &x_ref, g, dt, limit2, before)
                    } else {
                        #[cfg(target_arch = "x86_64")]
                        // SAFETY: the CPU has AVX2.
                        unsafe {
                            avx2::kick_drift(run, &x_ref, g, dt, limit2, before)
                        }
                        #[cfg(not(target_arch = "x86_64"))]
                        unreachable!()
                    };
                    let mut moved = false;
                    let mut lowest = Real::INFINITY;
                    for k in 0..m {
                        let (mut a, mut b, mut c, mut d) = (x0[k], v0[k], rot0[k], om0[k]);
                        if let Some((g0, dt0)) = before {
                            verlet_kick(&mut b, &mut d, f[k] * im[k] + g0, t[k] * ii[k], dt0);
                        }
                        verlet_kick_drift(
                            &mut a,
                            &mut b,
                            &mut c,
                            &mut d,
                            f[k] * im[k] + g,
                            t[k] * ii[k],
                            dt,
                        );
                        assert_eq!(
                            (a, b, c, d),
                            (x[k], v[k], rot[k], om[k]),
                            "m {m}, particle {k}, variant {variant}"
                        );
                        moved |= (a - x_ref[k]).norm_squared() > limit2;
                        lowest = lowest.min(a.y);
                    }
                    assert_eq!(
                        rep,
                        DriftReport { moved, lowest },
                        "m {m}, limit2 {limit2}, {before:?}, variant {variant}"
                    );
                }
            }
        }
    }
}
