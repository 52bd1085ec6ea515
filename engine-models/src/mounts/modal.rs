//! Quiescent modes of an engine on its mounts and their mount-force signatures.
//!
//! **The quiescent engine.** Piston 1 at top dead centre, no gas, the crank locked: every
//! part moves with the block, so the assembly is one rigid body with the engine's whole
//! mass, centre of mass and inertia (seed 000, Table 1), on the mounts' stiffness and
//! damping (Table 2). [`rigid_engine_model`] builds exactly that; the full crank-train model
//! with its crank locked must give the same six modes (a test of the builder).
//!
//! **Modes.** Linearized about the static equilibrium ([`mbd_core::linear`]), with or without
//! gravity ([`rigid_engine_model`]; under gravity the geometric stiffness of the preloaded
//! mounts lowers the roll mode by about 0.3 %; the running model and `engine-mounts` have
//! none); six oscillating modes, each with its undamped natural frequency
//! `f`, damping ratio `ζ` and `ζ f` (Hz), the form in which the seed's Table 4 reads best:
//! its mode 1 "damping" 0.376 Hz at 5.68 Hz is ζ = 6.6 %, consistent with the text's
//! "typically less than seven percent of critical damping".
//!
//! **Force signature.** The force each mount passes to the supporting structure in the
//! mode, `K_j (δr_c + δθ × (P_j − c))` per axis (the stiffness part, from the real mode
//! shape: the seed projected its measured signatures on the real axis too, "the relative
//! phase … accounted for by positive or negative signs alone"), three components per mount (nine for three) normalized
//! so that the largest is +1.

use crate::block::{MountSpec, add_mounts};
use crate::mounted::{MountedEngineSpec, Params, STANDARD_GRAVITY, preloaded};
use mbd_core::linear::{LinearError, Mode, modes, static_equilibrium};
use mbd_core::math::{Mat3, Vec3};
use mbd_core::{Body, BodyId, Model, ModelBuilder};

/// The assembled engine as one rigid body: mass, centre of mass and inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidEngine {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, reference frame, m (Table 1's `a`).
    pub centre_of_mass: Vec3,
    /// Inertia tensor about the centre of mass, reference axes, kg m² (off-diagonal entries
    /// are the tensor's, `−∫xy dm`).
    pub inertia: Mat3,
}

impl RigidEngine {
    /// The assembled engine of `spec` with the Table 1 set `params`.
    pub fn of(spec: &MountedEngineSpec, params: Params) -> Self {
        let inertia = &spec.params(params).inertia;
        RigidEngine {
            mass: spec.mass(),
            centre_of_mass: inertia.centre(),
            inertia: inertia.tensor(),
        }
    }
}

/// A mode of the mounted engine.
#[derive(Debug, Clone, PartialEq)]
pub struct MountedMode {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// `ζ f`, Hz (the seed's Table 4 form).
    pub damping_hz: f64,
    /// Force on the supporting structure per mount, x, y, z, normalized: largest +1.
    pub force_signature: Vec<[f64; 3]>,
    /// Translation of the block's centre of mass and its rotation vector (global), the
    /// real mode shape as [`mbd_core::linear::Mode::shape`] gives it.
    pub shape: ([f64; 3], [f64; 3]),
}

/// Why a rigid-engine model could not be built.
fn model_error(e: impl std::fmt::Display) -> String {
    format!("mounted rigid engine: {e}")
}

/// The assembled engine as one body named `engine` on `mounts` (module docs), under gravity
/// along −z if `gravity`, the mounts then preloaded so that the build configuration is the
/// static equilibrium ([`crate::mounted::preloaded`], as the running engine's are: the same
/// configuration and geometric stiffness as the full model's). The mounts are added by
/// [`crate::block::add_mounts`]; a mount's own `preload` is replaced.
pub fn rigid_engine_model(
    engine: &RigidEngine,
    mounts: &[MountSpec],
    gravity: bool,
) -> Result<(Model, BodyId), String> {
    let mut mb = ModelBuilder::new();
    let unloaded: Vec<MountSpec> = mounts
        .iter()
        .map(|m| MountSpec {
            preload: [0.0; 3],
            ..m.clone()
        })
        .collect();
    let mounts = if gravity {
        let g = Vec3::new(0.0, 0.0, -STANDARD_GRAVITY);
        mb.gravity(g);
        let f = engine.mass * g;
        preloaded(&unloaded, f, engine.centre_of_mass.cross(&f)).map_err(model_error)?
    } else {
        unloaded
    };
    let body =
        mb.add_body(Body::new("engine", engine.mass, engine.inertia).at(engine.centre_of_mass));
    add_mounts(&mut mb, body, &mounts).map_err(model_error)?;
    let model = mb.build().map_err(model_error)?;
    Ok((model, body))
}

/// Iterations allowed to the Schur decomposition of [`rigid_engine_frequencies`] (a
/// 12x12 matrix needs some tens).
const SCHUR_ITERATIONS: usize = 10_000;

/// The undamped natural frequencies (Hz) and damping ratios of the oscillating modes of the
/// rigid engine on unloaded mounts without gravity, lowest first, in closed form: what
/// [`rigid_engine_model`] with `gravity = false` and [`quiescent_modes`] give (equal to
/// 1e-9, test `the_closed_form_rigid_engine_is_the_framework_s`), some thirty times faster,
/// for the identification's thousands of evaluations.
///
/// About the centre of mass `c`, global axes, small motion `x = (δr, δθ)`: a mount at `P`
/// deflects by `G x`, `G = [1, −[P − c]ₓ]`, so `M = diag(m 1, J)`, `K = Σ Gᵀ diag(k) G`,
/// `C = Σ Gᵀ diag(c) G` (unloaded mounts at rest have no geometric stiffness). With
/// `M = L Lᵀ`, the eigenvalues `s` of `[0 1; −L⁻¹KL⁻ᵀ −L⁻¹CL⁻ᵀ]` with `Im s > 0` are the
/// underdamped modes: `f = |s|/2π`, `ζ = −Re s/|s|` (as [`mbd_core::linear::Mode`]).
pub fn rigid_engine_frequencies(
    engine: &RigidEngine,
    mounts: &[MountSpec],
) -> Result<Vec<(f64, f64)>, String> {
    let (mass, k, c) = rigid_engine_matrices(engine, mounts)?;
    let l = mass
        .cholesky()
        .ok_or("the rigid engine's mass matrix is not positive definite")?
        .l();
    let l_inv = l
        .try_inverse()
        .ok_or("the rigid engine's mass matrix is singular")?;
    let (kn, cn) = (l_inv * k * l_inv.transpose(), l_inv * c * l_inv.transpose());
    let a = nalgebra::SMatrix::<f64, 12, 12>::from_fn(|i, j| match (i < 6, j < 6) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(j - 6 == i)),
        (false, true) => -kn[(i - 6, j)],
        (false, false) => -cn[(i - 6, j - 6)],
    });
    // A bounded real Schur iteration (nalgebra's, on the stack: a general dense
    // eigensolver's setup costs more than the 12x12 problem).
    let s = nalgebra::linalg::Schur::try_new(a, f64::EPSILON, SCHUR_ITERATIONS)
        .ok_or("rigid engine eigenvalues: the Schur iteration did not converge")?
        .complex_eigenvalues();
    let mut out: Vec<(f64, f64)> = s
        .iter()
        .filter(|s| s.im > 0.0)
        .map(|s| {
            let w = s.norm();
            (w / (2.0 * std::f64::consts::PI), -s.re / w)
        })
        .filter(|(_, zeta)| *zeta < 1.0)
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// A 6x6 matrix of the rigid engine's small motion.
pub type Matrix6 = nalgebra::SMatrix<f64, 6, 6>;

/// The mount deflection of a small motion `x = (δr, δθ)` of the rigid engine about its
/// centre of mass `c`, at a mount at `P` (global axes): `G x`, `G = [1, −[P − c]ₓ]`.
pub fn mount_deflection_map(
    engine: &RigidEngine,
    mount: &MountSpec,
) -> nalgebra::SMatrix<f64, 3, 6> {
    let d = Vec3::from(mount.position) - engine.centre_of_mass;
    let mut g = nalgebra::SMatrix::<f64, 3, 6>::zeros();
    g.fixed_view_mut::<3, 3>(0, 0).copy_from(&Mat3::identity());
    g.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-d.cross_matrix()));
    g
}

/// Mass, stiffness and damping matrices `(M, K, C)` of the rigid engine's small motion
/// `x = (δr, δθ)` about its centre of mass on unloaded `mounts` ([`rigid_engine_frequencies`]):
/// `M = diag(m 1, J)`, `K = Σ Gᵀ diag(k) G`, `C = Σ Gᵀ diag(c) G`, global axes, SI units.
pub fn rigid_engine_matrices(
    engine: &RigidEngine,
    mounts: &[MountSpec],
) -> Result<(Matrix6, Matrix6, Matrix6), String> {
    let (mut k, mut c) = (Matrix6::zeros(), Matrix6::zeros());
    for m in mounts {
        m.check()?;
        let g = mount_deflection_map(engine, m);
        k += g.transpose() * Mat3::from_diagonal(&Vec3::from(m.stiffness)) * g;
        c += g.transpose() * Mat3::from_diagonal(&Vec3::from(m.damping)) * g;
    }
    let mut mass = Matrix6::zeros();
    mass.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Mat3::identity() * engine.mass));
    mass.fixed_view_mut::<3, 3>(3, 3).copy_from(&engine.inertia);
    Ok((mass, k, c))
}

/// The oscillating modes of `model` about its static equilibrium at t = 0, lowest first,
/// with the force signature at `mounts` computed from the motion of body `block` (module
/// docs). Rigid-body modes (a crank left free) and overdamped modes are left out.
pub fn quiescent_modes(
    model: &Model,
    block: BodyId,
    mounts: &[MountSpec],
) -> Result<Vec<MountedMode>, LinearError> {
    let point = static_equilibrium(model, 0.0)?;
    let analysis = modes(model, &point)?;
    let centre = model.bodies()[block.0].position;
    let mut out: Vec<MountedMode> = analysis
        .modes
        .iter()
        .filter(|m| !m.rigid_body && m.damping_ratio < 1.0)
        .map(|m| mounted_mode(m, block, centre, mounts))
        .collect();
    out.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok(out)
}

fn mounted_mode(m: &Mode, block: BodyId, centre: Vec3, mounts: &[MountSpec]) -> MountedMode {
    let s = m.shape[block.0];
    let mut sig: Vec<[f64; 3]> = mounts
        .iter()
        .map(|mt| {
            let d = s.translation + s.rotation.cross(&(Vec3::from(mt.position) - centre));
            let f = Vec3::from(mt.stiffness).component_mul(&d);
            [f.x, f.y, f.z]
        })
        .collect();
    let big = sig
        .iter()
        .flatten()
        .copied()
        .fold(0.0f64, |a, v| if v.abs() > a.abs() { v } else { a });
    if big != 0.0 {
        sig.iter_mut().flatten().for_each(|v| *v /= big);
    }
    MountedMode {
        frequency_hz: m.frequency_hz,
        damping_ratio: m.damping_ratio,
        damping_hz: m.damping_ratio * m.frequency_hz,
        force_signature: sig,
        shape: (s.translation.into(), s.rotation.into()),
    }
}
