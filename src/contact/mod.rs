//! The paper's contact law (eq. 4-17), split the LAMMPS GRANULAR way into a normal sub-model
//! ([`normal`]), a tangential sub-model ([`tangential`]), a damping convention ([`damping`])
//! and a rolling resistance ([`rolling`], off unless `mu_r > 0`), and written once: [`force`]
//! is generic over [`Lane`]s, so the pair kernel's SIMD paths, its scalar path and the wall
//! contacts all run the same formulas (a new force term is one edit here). [`contact_force`]
//! is the one-contact form, without rolling resistance.
//!
//! A [`ContactLaw`] holds the parameters of one contact type (particle-particle or
//! particle-wall, Table 1's two columns).

pub mod damping;
pub mod normal;
pub mod rolling;
pub mod tangential;

pub use damping::Damping;
pub use rolling::Rolling;

use crate::math::lanes::Lane;
use crate::math::{
    l_ang_zero, l_tangent_of, l_tangent_of_scalar, l_tangent_scalar, l_tangent_vector,
    l_tangent_zero, LAng, LTangent, LVector, Real, Tangent, Vector,
};

/// Parameters of one contact type (Table 1: particle-particle or particle-wall column).
#[derive(Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactLaw {
    /// Normal spring stiffness k_n (N/m), eq. 6 / eq. 13.
    pub kn: Real,
    /// Tangential spring stiffness k_s (N/m), eq. 8.
    pub ks: Real,
    /// Coulomb friction coefficient mu (-), eq. 8-9 / eq. 14.
    pub mu: Real,
    /// Rolling friction coefficient mu_r (-): the rolling resistance torque is capped at
    /// mu_r R_r |F_n| ([`rolling`]); 0 turns it off (and is left out of saved states).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub mu_r: Real,
    /// Normal damping, in one of the three conventions.
    pub damping: Damping,
}

/// Whether `x` is zero (a law without rolling resistance is saved as before it existed).
fn is_zero(x: &Real) -> bool {
    *x == 0.0
}

/// As derived, but `mu_r` only where it is not zero: a law without rolling resistance reads as
/// before it existed, so the settled fills cached under its text (`scene::saved`) stay valid.
impl std::fmt::Debug for ContactLaw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("ContactLaw");
        d.field("kn", &self.kn)
            .field("ks", &self.ks)
            .field("mu", &self.mu);
        if self.mu_r != 0.0 {
            d.field("mu_r", &self.mu_r);
        }
        d.field("damping", &self.damping).finish()
    }
}

impl ContactLaw {
    /// Absolute normal damping coefficient eta_n (N s/m) for a contact of reduced mass `m_eff` (kg).
    #[inline(always)]
    pub fn eta(&self, m_eff: Real) -> Real {
        self.damping.eta(self.kn, m_eff)
    }

    /// Whether the tangential sub-model does anything (zero friction skips its bookkeeping).
    #[inline(always)]
    pub fn has_friction(&self) -> bool {
        self.mu > 0.0 && self.ks > 0.0
    }

    /// Whether the rolling sub-model does anything (zero rolling friction skips it, and its
    /// history is then not kept).
    #[inline(always)]
    pub fn has_rolling(&self) -> bool {
        self.mu_r > 0.0
    }
}

/// A contact law's parameters in every lane, made once per loop.
#[derive(Clone, Copy, Debug)]
pub struct LawLanes<L> {
    /// Normal stiffness k_n (N/m).
    pub kn: L,
    /// Tangential stiffness k_s (N/m).
    pub ks: L,
    /// Friction coefficient mu (-).
    pub mu: L,
    /// 1 / k_s (m/N).
    pub ks_inv: L,
    /// Time step (s).
    pub dt: L,
    /// Rolling friction coefficient mu_r (-).
    pub mu_r: L,
    /// The rolling stiffness over the rolling radius squared, k_r / R_r^2 = 2.25 k_n mu_r^2
    /// (N/m per rad).
    pub kr_per_r2: L,
    /// Whether the tangential sub-model runs ([`ContactLaw::has_friction`]).
    pub friction: bool,
    /// Whether the rolling sub-model runs ([`ContactLaw::has_rolling`]).
    pub rolling: bool,
}

impl<L: Lane> LawLanes<L> {
    /// The parameters of `law` at the time step `dt` (s).
    #[inline(always)]
    pub fn new(law: &ContactLaw, dt: Real) -> Self {
        LawLanes {
            kn: L::splat(law.kn),
            ks: L::splat(law.ks),
            mu: L::splat(law.mu),
            ks_inv: L::splat(1.0 / law.ks),
            dt: L::splat(dt),
            mu_r: L::splat(law.mu_r),
            kr_per_r2: L::splat(rolling::stiffness(law.kn, law.mu_r, 1.0)),
            friction: law.has_friction(),
            rolling: law.has_rolling(),
        }
    }
}

/// What the law needs to know of a contact, per lane.
#[derive(Clone, Copy, Debug)]
pub struct Kinematics<L> {
    /// Unit normal from body 2 (or the wall) towards body 1.
    pub n: LVector<L>,
    /// delta_n >= 0 (m), eq. 5 / eq. 15-16.
    pub overlap: L,
    /// Normal relative velocity of the contact points, `v_rel . n` (m/s).
    pub vn: L,
    /// Tangential relative velocity of the contact points (m/s).
    pub vt: LTangent<L>,
}

impl<L: Lane> Kinematics<L> {
    /// The kinematics of contacts with normals `n`, overlaps `overlap` (m) and relative
    /// velocities of their contact points `v_rel` (m/s, eq. 7 / eq. 17).
    #[inline(always)]
    pub fn new(n: LVector<L>, overlap: L, v_rel: &LVector<L>) -> Self {
        Kinematics {
            n,
            overlap,
            vn: v_rel.dot(&n),
            vt: l_tangent_of(v_rel, &n),
        }
    }
}

/// Result of a contact evaluation, per lane.
#[derive(Clone, Copy, Debug)]
pub struct LawForce<L> {
    /// Total contact force on body 1 (N).
    pub force: LVector<L>,
    /// Normal force magnitude along `n` (N); positive is repulsive.
    pub fn_: L,
    /// Tangential force on body 1 (N), in the tangent plane of `n`.
    pub ft: LTangent<L>,
    /// The tangential spring after the step (m).
    pub spring: LTangent<L>,
    /// Rolling resistance torque on body 1 (N m; -it on body 2), also the rolling spring after
    /// the step; zero without rolling.
    pub roll: LAng<L>,
}

/// The force on body 1 of contacts (paper eq. 4, 6, 8-10 for pairs; eq. 11, 13-17 for walls),
/// `eta` their absolute normal damping (N s/m) and `spring` their tangential springs (m), per
/// lane; with `rolling` (the contacts' spins, rolling radii and rolling springs) and a law
/// with rolling friction, also their rolling resistance torques ([`rolling`]). A caller whose
/// law has none passes `None`, so that nothing of the rolling sub-model is compiled into it.
#[inline(always)]
pub fn force<L: Lane>(
    law: &LawLanes<L>,
    k: &Kinematics<L>,
    eta: L,
    spring: LTangent<L>,
    roll_in: Option<&Rolling<L>>,
) -> LawForce<L> {
    let fn_ = normal::spring_dashpot(law.kn, eta, k.overlap, k.vn);
    let (ft, spring) = if law.friction {
        tangential::spring_coulomb(law, fn_, &k.n, k.vt, spring)
    } else {
        (l_tangent_zero(), spring)
    };
    let roll = match roll_in {
        Some(r) if law.rolling => rolling::spring_torque(law, fn_, &k.n, r),
        _ => l_ang_zero(),
    };
    LawForce {
        force: k.n.scale(fn_).plus(&l_tangent_vector(ft, &k.n)),
        fn_,
        ft,
        spring,
        roll,
    }
}

/// Result of one contact evaluation ([`contact_force`]).
#[derive(Clone, Copy, Debug)]
pub struct ContactForce {
    /// Total contact force on the first body (N).
    pub force: Vector,
    /// Normal force magnitude along `n` (N); positive is repulsive.
    pub fn_: Real,
    /// Tangential force on the first body (N), in the tangent plane of `n`.
    pub ft: Tangent,
}

/// [`force`] for one contact: `n` the unit normal towards body 1, `overlap` (m), `v_rel` the
/// velocity of body 1's contact point relative to body 2's (m/s), `eta` (N s/m), `spring` the
/// tangential spring (m) carried between steps and updated here, `dt` the time step (s). No
/// rolling resistance (the wall contacts call [`force`] with it).
#[inline(always)]
pub fn contact_force(
    law: &ContactLaw,
    n: &Vector,
    overlap: Real,
    v_rel: &Vector,
    eta: Real,
    spring: &mut Tangent,
    dt: Real,
) -> ContactForce {
    let k = Kinematics::new(LVector::of(n), overlap, &LVector::of(v_rel));
    let c = force(
        &LawLanes::new(law, dt),
        &k,
        eta,
        l_tangent_of_scalar(*spring),
        None,
    );
    *spring = l_tangent_scalar(c.spring);
    ContactForce {
        force: c.force.vector(),
        fn_: c.fn_,
        ft: l_tangent_scalar(c.ft),
    }
}
