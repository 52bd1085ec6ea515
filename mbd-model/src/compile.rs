//! `ModelSpec` → `Model`: resolve names, check values, build through [`ModelBuilder`].
//!
//! Every check keeps the spec path of the value it looks at, so that the loader can point
//! into the file. Checks run in file order and the first problem is reported.

use crate::error::{ErrorKind, Problem, closest};
use crate::loader::{MAX_MAGNITUDE, MAX_RTOL, MIN_RTOL, MIN_TIME_STEP};
use crate::locate::SpecPath;
use crate::registry::Registry;
use crate::spec::*;
use mbd_beams::{Argument, FunctionLoad};
use mbd_core::body::{Body, BodyRef, body_defect};
use mbd_core::constraint::Constraint;
use mbd_core::force::{Applied, Direction};
use mbd_core::function::ScalarFunction;
use mbd_core::math::{Euler313, Frame, Mat3, Rot3, Vec3};
use mbd_core::{MarkerId, Model, ModelBuilder, ModelError, RotationTolerance, SimulationOptions};
use mbd_joints::{AngleMotion, Axis, DisplacementMotion, Joint, JointKind, Primitive};
use std::collections::HashMap;
use std::sync::Arc;

mod couplers;
mod elements;
mod user;

type Result<T> = std::result::Result<T, Box<Problem>>;

/// The supported `format` version.
pub const FORMAT_VERSION: u32 = 1;

/// What a spec compiles to.
pub(crate) struct Compiled {
    pub model: Model,
    pub options: SimulationOptions,
    pub end_time: f64,
    pub output_step: f64,
}

fn problem(
    kind: ErrorKind,
    path: SpecPath,
    message: impl Into<String>,
    label: impl Into<String>,
) -> Box<Problem> {
    Box::new(Problem::new(kind, path, message, label))
}

fn finite(path: &SpecPath, element: &str, what: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        representable(path, element, what, v)
    } else {
        Err(problem(
            ErrorKind::InvalidValue,
            path.clone(),
            format!("{element}: {what} must be a finite number, got {v}"),
            "not finite",
        ))
    }
}

/// `v` if its magnitude is at most [`MAX_MAGNITUDE`] (1e150), so that its square and its
/// product with any other accepted value stay finite.
fn representable(path: &SpecPath, element: &str, what: &str, v: f64) -> Result<f64> {
    if v.abs() <= MAX_MAGNITUDE {
        Ok(v)
    } else {
        Err(problem(
            ErrorKind::InvalidValue,
            path.clone(),
            format!(
                "{element}: {what} must be at most 1e150 in magnitude (its square must not \
                 overflow double precision), got {v:e}"
            ),
            "beyond 1e150",
        ))
    }
}

/// A relative tolerance `r` (already positive) in [[`MIN_RTOL`], [`MAX_RTOL`]).
fn rtol_in_range(path: &SpecPath, r: f64) -> Result<f64> {
    if r < MIN_RTOL {
        Err(Box::new(
            Problem::new(
                ErrorKind::InvalidValue,
                path.clone(),
                format!(
                    "solver: rtol must be at least 1e-13, got {r:e}: double precision (unit \
                     roundoff 2.2e-16) cannot deliver a smaller relative error"
                ),
                "below 1e-13",
            )
            .help("give `rtol: 1e-13` or more"),
        ))
    } else if r >= MAX_RTOL {
        Err(problem(
            ErrorKind::InvalidValue,
            path.clone(),
            format!("solver: rtol must be below 0.1, got {r}"),
            "too large",
        ))
    } else {
        Ok(r)
    }
}

/// A time interval `h` (s, already positive) of at least [`MIN_TIME_STEP`] (1 ns).
fn time_step(path: &SpecPath, what: &str, h: f64) -> Result<f64> {
    if h >= MIN_TIME_STEP {
        Ok(h)
    } else {
        Err(problem(
            ErrorKind::InvalidValue,
            path.clone(),
            format!("solver: {what} must be at least 1e-9 s, got {h:e} s"),
            "below 1e-9 s",
        ))
    }
}

fn finite3(path: &SpecPath, element: &str, what: &str, v: &Triple) -> Result<Vec3> {
    for (k, c) in v.iter().enumerate() {
        finite(&path.index(k), element, what, *c)?;
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

fn positive(path: &SpecPath, element: &str, what: &str, unit: &str, v: f64) -> Result<f64> {
    finite(path, element, what, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(problem(
            ErrorKind::InvalidValue,
            path.clone(),
            format!("{element}: {what} must be positive, got {v} {unit}"),
            "must be > 0",
        ))
    }
}

fn angle(path: &SpecPath, element: &str, what: &str, a: Angle) -> Result<f64> {
    let inner = path.index(0);
    let r = a.radians();
    let raw = match a {
        Angle::Deg(v) | Angle::Rad(v) => v,
    };
    finite(&inner, element, what, raw)?;
    finite(&inner, element, what, r)
}

/// The markers of the spec, resolved: names (for did-you-mean) and the body of each.
struct Markers<'s> {
    names: Vec<&'s str>,
    bodies: Vec<BodyRef>,
    body_names: Vec<&'s str>,
}

impl Markers<'_> {
    /// Marker `name` of `element` at `path`, with did-you-mean if unknown.
    fn resolve(
        &self,
        mb: &ModelBuilder,
        path: SpecPath,
        element: &str,
        name: &str,
    ) -> Result<MarkerId> {
        marker(mb, &self.names, path, element, name)
    }

    fn body_label(&self, b: BodyRef) -> String {
        match b {
            BodyRef::Ground => "ground".to_string(),
            BodyRef::Body(id) => format!("body \"{}\"", self.body_names[id.0]),
        }
    }

    /// Markers `i` and `j` (at `p.i`, `p.j`) must be on different bodies.
    fn two_bodies(
        &self,
        p: &SpecPath,
        element: &str,
        i: MarkerId,
        j: MarkerId,
        help: &str,
    ) -> Result<()> {
        let (bi, bj) = (self.bodies[i.0], self.bodies[j.0]);
        if bi == bj {
            return Err(Box::new(
                Problem::new(
                    ErrorKind::InvalidValue,
                    p.field("j"),
                    format!(
                        "{element} connects {} to itself: markers i and j are both on it",
                        self.body_label(bi)
                    ),
                    "on the same body as marker i",
                )
                .related(p.field("i"), "marker i")
                .help(help),
            ));
        }
        Ok(())
    }
}

/// One harmonic term `(amplitude, 2π frequency, phase)`, frequency checked.
fn harmonic(
    hp: &SpecPath,
    element: &str,
    amplitude: f64,
    frequency: f64,
    phase: Angle,
) -> Result<(f64, f64, f64)> {
    let f = finite(&hp.field("frequency"), element, "frequency", frequency)?;
    if f < 0.0 {
        return Err(problem(
            ErrorKind::InvalidValue,
            hp.field("frequency"),
            format!("{element}: harmonic frequency must not be negative, got {f} Hz"),
            "negative",
        ));
    }
    let phase = angle(&hp.field("phase"), element, "phase", phase)?;
    Ok((amplitude, std::f64::consts::TAU * f, phase))
}

/// `f(t) = start + speed t + Σ a sin(ω t + φ)` with its first two derivatives.
fn profile(
    start: f64,
    speed: f64,
    terms: Vec<(f64, f64, f64)>,
) -> impl Fn(f64) -> [f64; 3] + Send + Sync + 'static {
    move |t| {
        let mut v = [start + speed * t, speed, 0.0];
        for &(a, w, phase) in &terms {
            let (s, c) = (w * t + phase).sin_cos();
            v[0] += a * s;
            v[1] += a * w * c;
            v[2] -= a * w * w * s;
        }
        v
    }
}

/// Names of `kind` must be unique (and not empty); "ground" is reserved for bodies.
fn unique_names<'a>(
    kind: &str,
    items: impl Iterator<Item = (SpecPath, &'a str)>,
) -> Result<HashMap<&'a str, SpecPath>> {
    let mut seen: HashMap<&str, SpecPath> = HashMap::new();
    for (path, name) in items {
        let name_path = path.field("name");
        if name.trim().is_empty() {
            return Err(problem(
                ErrorKind::InvalidValue,
                name_path,
                format!("a {kind} has an empty name"),
                "empty name",
            ));
        }
        if kind == "body" && name == "ground" {
            return Err(Box::new(
                Problem::new(
                    ErrorKind::DuplicateName,
                    name_path,
                    "body name \"ground\" is reserved for the fixed global frame",
                    "reserved",
                )
                .help("rename the body; markers on the fixed frame use body: \"ground\""),
            ));
        }
        if let Some(first) = seen.get(name) {
            return Err(Box::new(
                Problem::new(
                    ErrorKind::DuplicateName,
                    name_path,
                    format!("{kind} name \"{name}\" is used twice"),
                    "second definition",
                )
                .related(first.field("name"), "first defined here")
                .help(format!("{kind} names must be unique")),
            ));
        }
        seen.insert(name, path);
    }
    Ok(seen)
}

/// A rotation whose z axis is `z` and whose xz plane holds `x` (either may be absent).
fn axes_rotation(
    path: &SpecPath,
    element: &str,
    x: Option<(&str, &Triple)>,
    z: Option<(&str, &Triple)>,
) -> Result<Rot3> {
    let vec = |field: &str, v: &Triple| -> Result<Vec3> {
        let p = path.field(field);
        let v = finite3(&p, element, &format!("`{field}`"), v)?;
        if !v.norm().is_finite() {
            return Err(problem(
                ErrorKind::InvalidValue,
                p,
                format!("{element}: `{field}` is too large to normalize"),
                "too large",
            ));
        }
        if v.norm() < 1e-12 {
            return Err(Box::new(
                Problem::new(
                    ErrorKind::DegenerateAxis,
                    p,
                    format!("{element}: `{field}` is a zero vector"),
                    "zero axis",
                )
                .help("give a direction, e.g. (0.0, 0.0, 1.0); it need not be unit length"),
            ));
        }
        Ok(v.normalize())
    };
    let (x, z) = match (x, z) {
        (None, None) => return Ok(Rot3::identity()),
        (None, Some((zf, zv))) => {
            let z = vec(zf, zv)?;
            let seed = if z.x.abs() < 0.9 {
                Vec3::x()
            } else {
                Vec3::y()
            };
            (seed - z * z.dot(&seed), z)
        }
        (Some((xf, xv)), None) => {
            let x = vec(xf, xv)?;
            let seed = if x.z.abs() < 0.9 {
                Vec3::z()
            } else {
                Vec3::y()
            };
            let z = (seed - x * x.dot(&seed)).normalize();
            (x, z)
        }
        (Some((xf, xv)), Some((zf, zv))) => {
            let z = vec(zf, zv)?;
            let x = vec(xf, xv)?;
            let xp = x - z * z.dot(&x);
            if xp.norm() < 1e-6 {
                return Err(Box::new(
                    Problem::new(
                        ErrorKind::DegenerateAxis,
                        path.field(xf),
                        format!("{element}: `{xf}` is parallel to `{zf}`"),
                        "parallel to the z axis",
                    )
                    .related(path.field(zf), "the z axis")
                    .help(format!(
                        "`{xf}` must have a component perpendicular to `{zf}` (it fixes the x axis)"
                    )),
                ));
            }
            (xp, z)
        }
    };
    let x = x.normalize();
    let y = z.cross(&x);
    Ok(Rot3::from_matrix_unchecked(Mat3::from_columns(&[x, y, z])))
}

/// Radius of gyration of a point mass, as a fraction of the model's size ([`spec_size`]): its
/// rotational inertia `m ρ²` is then 1e-6 of that of its mass at the model's size, and its
/// angular coordinates, which nothing loads, stay within six orders of the others' scale in
/// the iteration matrix.
pub(crate) const POINT_MASS_GYRATION: f64 = 1e-3;

/// The size of the model as written, m: the diagonal of the box around the bodies' positions
/// and the origins of the ground and global markers, at least the largest body-frame marker
/// offset; 1 m for a model of one point (non-finite values, refused later, are skipped).
pub(crate) fn spec_size(spec: &ModelSpec) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let mut offset: f64 = 0.0;
    let mut extend = |p: &Triple| {
        if p.iter().all(|v| v.is_finite()) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    };
    for b in &spec.bodies {
        extend(&b.position);
    }
    for m in &spec.markers {
        if m.body == "ground" || m.global.unwrap_or(false) {
            extend(&m.origin);
        } else if m.origin.iter().all(|v| v.is_finite()) {
            offset = offset.max(Vec3::from(m.origin).norm());
        }
    }
    let diagonal = if lo[0].is_finite() {
        (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
    } else {
        0.0
    };
    let size = diagonal.max(offset);
    if size > 0.0 && size.is_finite() {
        size
    } else {
        1.0
    }
}

/// The inertia of a point mass of `mass` kg in a model of size `size` m: `m ρ²` about every
/// axis, `ρ = POINT_MASS_GYRATION · size`.
pub(crate) fn point_mass_inertia(mass: f64, size: f64) -> Mat3 {
    let rho = POINT_MASS_GYRATION * size;
    Mat3::identity() * (mass * rho * rho)
}

fn inertia(path: &SpecPath, element: &str, spec: &InertiaSpec) -> Result<Mat3> {
    let j = match spec {
        InertiaSpec::Diagonal(a, b, c) => {
            for (k, v) in [a, b, c].into_iter().enumerate() {
                finite(&path.index(k), element, "inertia", *v)?;
            }
            Mat3::from_diagonal(&Vec3::new(*a, *b, *c))
        }
        // Built by the caller ([`point_mass_inertia`]); zero would be refused below.
        InertiaSpec::PointMass => Mat3::zeros(),
        InertiaSpec::Full(r0, r1, r2) => {
            let rows = [r0, r1, r2];
            for (k, r) in rows.into_iter().enumerate() {
                finite3(&path.index(k), element, "inertia", r)?;
            }
            for (a, b) in [(0, 1), (0, 2), (1, 2)] {
                let (jab, jba) = (rows[a][b], rows[b][a]);
                let scale = rows
                    .iter()
                    .flat_map(|r| r.iter())
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                if (jab - jba).abs() > 1e-9 * scale {
                    return Err(Box::new(
                        Problem::new(
                            ErrorKind::InvalidValue,
                            path.index(a).index(b),
                            format!(
                                "{element} is not physically possible: the inertia tensor is not symmetric, row {} column {} is {jab} but row {} column {} is {jba} kg m²",
                                a + 1, b + 1, b + 1, a + 1
                            ),
                            "differs from its mirror entry",
                        )
                        .related(path.index(b).index(a), "mirror entry")
                        .help("write the full symmetric tensor by rows: Full((ixx, ixy, ixz), (ixy, iyy, iyz), (ixz, iyz, izz))"),
                    ));
                }
            }
            Mat3::new(
                r0[0], r0[1], r0[2], r1[0], r1[1], r1[2], r2[0], r2[1], r2[2],
            )
        }
    };
    Ok(j)
}

fn orientation(path: &SpecPath, element: &str, spec: &OrientationSpec) -> Result<Rot3> {
    match spec {
        OrientationSpec::Global => Ok(Rot3::identity()),
        OrientationSpec::Euler313 { psi, theta, phi } => {
            let psi = angle(&path.field("psi"), element, "psi", *psi)?;
            let theta = angle(&path.field("theta"), element, "theta", *theta)?;
            let phi = angle(&path.field("phi"), element, "phi", *phi)?;
            Ok(Euler313::new(psi, theta, phi).rotation())
        }
        OrientationSpec::Axes { x, z } => {
            axes_rotation(path, element, Some(("x", x)), Some(("z", z)))
        }
    }
}

fn components(
    path: &SpecPath,
    element: &str,
    what: &str,
    c: &Option<ComponentsSpec>,
) -> Result<[Option<f64>; 3]> {
    let Some(c) = c else {
        return Ok([None; 3]);
    };
    let mut out = [None; 3];
    for (k, (name, v)) in [("x", c.x), ("y", c.y), ("z", c.z)].into_iter().enumerate() {
        if let Some(v) = v {
            out[k] = Some(finite(&path.field(name), element, what, v)?);
        }
    }
    Ok(out)
}

/// Resolves marker names against the builder, with did-you-mean over `names`.
fn marker(
    mb: &ModelBuilder,
    names: &[&str],
    path: SpecPath,
    element: &str,
    name: &str,
) -> Result<MarkerId> {
    mb.marker_id(element, name).map_err(|_| {
        let help = match closest(name, names.iter().copied()) {
            Some(s) => format!("did you mean \"{s}\"?"),
            None => "markers are defined in the `markers` list by their `name`".to_string(),
        };
        Box::new(
            Problem::new(
                ErrorKind::UnknownMarker,
                path,
                format!("{element} refers to unknown marker \"{name}\""),
                "not defined",
            )
            .help(help),
        )
    })
}

fn primitive(p: PrimitiveSpec) -> Primitive {
    let axis = |a: AxisSpec| match a {
        AxisSpec::X => Axis::X,
        AxisSpec::Y => Axis::Y,
        AxisSpec::Z => Axis::Z,
    };
    match p {
        PrimitiveSpec::AtPoint => Primitive::AtPoint,
        PrimitiveSpec::InLine => Primitive::InLine,
        PrimitiveSpec::InPlane => Primitive::InPlane,
        PrimitiveSpec::Perpendicular(a, b) => Primitive::Perpendicular(axis(a), axis(b)),
    }
}

/// The joint kind that labels a primitive list (`Joint::kind` is only a label).
fn kind_of(list: &[Primitive]) -> JointKind {
    use JointKind::*;
    if let Some(k) = JointKind::ALL.into_iter().find(|k| k.primitives() == list) {
        return k;
    }
    match list.first() {
        Some(Primitive::InLine) => Cylindrical,
        Some(Primitive::InPlane) => Planar,
        Some(Primitive::AtPoint) => Spherical,
        _ => Universal,
    }
}

/// Piecewise-linear factor through `(t, f)` points, held outside.
fn table_value(points: &[(f64, f64)], t: f64) -> f64 {
    match points {
        [] => 1.0,
        [(_, f)] => *f,
        _ => {
            let k = points.partition_point(|(tk, _)| *tk <= t);
            if k == 0 {
                points[0].1
            } else if k == points.len() {
                points[k - 1].1
            } else {
                let ((t0, f0), (t1, f1)) = (points[k - 1], points[k]);
                f0 + (f1 - f0) * (t - t0) / (t1 - t0)
            }
        }
    }
}

fn time_function(path: &SpecPath, element: &str, points: &[(f64, f64)]) -> Result<Vec<(f64, f64)>> {
    let table = path.index(0);
    if points.is_empty() {
        return Err(problem(
            ErrorKind::InvalidValue,
            table.clone(),
            format!("{element}: the scale table has no points"),
            "empty table",
        ));
    }
    for (k, (t, f)) in points.iter().enumerate() {
        let p = table.index(k);
        finite(&p.index(0), element, "table time", *t)?;
        finite(&p.index(1), element, "table factor", *f)?;
        if k > 0 && *t <= points[k - 1].0 {
            return Err(Box::new(
                Problem::new(
                    ErrorKind::InvalidValue,
                    p.index(0),
                    format!(
                        "{element}: table times must increase strictly, but {t} s follows {} s",
                        points[k - 1].0
                    ),
                    "not after the previous time",
                )
                .related(table.index(k - 1).index(0), "previous time"),
            ));
        }
    }
    Ok(points.to_vec())
}

/// An abscissa of a function shape, in SI (s, rad or rad/s).
trait Abscissa {
    fn si(&self) -> f64;
    /// The value in degrees if it was typed in degrees.
    fn degrees(&self) -> Option<f64> {
        None
    }
}

impl Abscissa for f64 {
    fn si(&self) -> f64 {
        *self
    }
}

impl Abscissa for Angle {
    fn si(&self) -> f64 {
        self.radians()
    }
    fn degrees(&self) -> Option<f64> {
        match self {
            Angle::Deg(d) => Some(*d),
            Angle::Rad(_) => None,
        }
    }
}

/// Builds the function of a `shape`, locating constructor errors at the shape (and at the
/// offending point where the error names one).
fn shape_function<X: Abscissa>(
    path: &SpecPath,
    element: &str,
    shape: &ShapeSpec<X>,
) -> Result<Arc<dyn ScalarFunction>> {
    use mbd_core::function::{
        CubicSpline, Extrapolation, FunctionError, Harmonic, PeriodicSpline, PiecewiseLinear, Step,
    };
    let split = |points: &[(X, f64)]| -> (Vec<f64>, Vec<f64>) {
        points.iter().map(|(x, f)| (x.si(), *f)).unzip()
    };
    let (built, points): (
        std::result::Result<Arc<dyn ScalarFunction>, FunctionError>,
        _,
    ) = match shape {
        ShapeSpec::Table(p) => {
            let (x, y) = split(p);
            let f = PiecewiseLinear::new(x, y, Extrapolation::Constant);
            (f.map(|f| Arc::new(f) as _), Some(path.index(0)))
        }
        ShapeSpec::Spline(p) => {
            let (x, y) = split(p);
            let f = CubicSpline::natural(x, y, Extrapolation::Constant);
            (f.map(|f| Arc::new(f) as _), Some(path.index(0)))
        }
        ShapeSpec::PeriodicSpline { period, points } => {
            // All in degrees: build from degrees, so that errors report them.
            let degrees: Option<Vec<f64>> = points.iter().map(|(x, _)| x.degrees()).collect();
            let f = match (period.degrees(), degrees) {
                (Some(p), Some(x)) => {
                    let y: Vec<f64> = points.iter().map(|(_, f)| *f).collect();
                    PeriodicSpline::from_degrees(x, y, p)
                }
                _ => {
                    let (x, y) = split(points);
                    PeriodicSpline::new(x, y, period.si())
                }
            };
            (f.map(|f| Arc::new(f) as _), Some(path.field("points")))
        }
        ShapeSpec::Step { x0, h0, x1, h1 } => {
            let f = Step::new(x0.si(), *h0, x1.si(), *h1);
            (f.map(|f| Arc::new(f) as _), None)
        }
        ShapeSpec::Harmonic {
            amplitude,
            omega,
            phase,
            offset,
        } => {
            let f = Harmonic::new(*amplitude, *omega, phase.radians(), *offset);
            (f.map(|f| Arc::new(f) as _), None)
        }
    };
    built.map_err(|e| function_problem(path, points, element, &e))
}

/// A function constructor's refusal, located at the offending point of `points` (the path
/// of the point list) where the error names one, else at `path`.
fn function_problem(
    path: &SpecPath,
    points: Option<SpecPath>,
    element: &str,
    e: &mbd_core::function::FunctionError,
) -> Box<Problem> {
    use mbd_core::function::FunctionError;
    let index = match e {
        FunctionError::NotFinite { index, .. } => *index,
        FunctionError::NotIncreasing { index, .. } | FunctionError::BeyondPeriod { index, .. } => {
            Some(*index)
        }
        _ => None,
    };
    let at = match (points, index) {
        (Some(p), Some(k)) => p.index(k),
        _ => path.clone(),
    };
    problem(
        ErrorKind::InvalidValue,
        at,
        format!("{element}: {e}"),
        "invalid function",
    )
}

/// The motion profile `[f, f', f'']` of a natural cubic spline through `(t, f)` points of
/// time (s), continued linearly outside them (so that speed stays continuous at the ends).
fn time_spline_profile(
    path: &SpecPath,
    element: &str,
    t: Vec<f64>,
    f: Vec<f64>,
) -> Result<impl Fn(f64) -> [f64; 3] + Send + Sync + 'static> {
    use mbd_core::function::{CubicSpline, Extrapolation};
    let points = path.field("points");
    let spline = CubicSpline::natural(t, f, Extrapolation::Linear)
        .map_err(|e| function_problem(&points, Some(points.clone()), element, &e))?;
    Ok(move |t: f64| {
        [
            spline.value(t),
            spline.derivative(t),
            spline.second_derivative(t),
        ]
    })
}

/// Channel names the model will have.
pub(crate) fn channel_names(model: &Model) -> Vec<String> {
    model.channel_names()
}

/// Whether channel `name` is selected by `pattern` (exact, or a prefix ending in `*`).
pub(crate) fn channel_matches(pattern: &str, name: &str) -> bool {
    match pattern.strip_suffix('*') {
        Some(prefix) => name.starts_with(prefix),
        None => pattern == name,
    }
}

pub(crate) fn compile(spec: &ModelSpec, registry: &Registry) -> Result<Compiled> {
    let root = SpecPath::root();
    if spec.format != FORMAT_VERSION {
        return Err(Box::new(
            Problem::new(
                ErrorKind::Format,
                root.field("format"),
                format!(
                    "model format {} is not supported (this mbd reads format {FORMAT_VERSION})",
                    spec.format
                ),
                "unsupported version",
            )
            .help(format!("write `format: {FORMAT_VERSION}`")),
        ));
    }
    let gravity = finite3(
        &root.field("gravity"),
        "gravity",
        "every component",
        &spec.gravity,
    )?;

    // Solver settings first: they need nothing else.
    let sp = root.field("solver");
    let s = &spec.solver;
    let end_time = positive(&sp.field("end_time"), "solver", "end_time", "s", s.end_time)?;
    let output_step = match s.output_step {
        Some(h) => time_step(
            &sp.field("output_step"),
            "output_step",
            positive(&sp.field("output_step"), "solver", "output_step", "s", h)?,
        )?,
        None => end_time / 1000.0,
    };
    if let Some(message) =
        crate::run::output_rows_error(0.0, end_time, output_step, "solver.end_time")
    {
        return Err(problem(
            ErrorKind::InvalidValue,
            sp.field("output_step"),
            message,
            "more than 1e8 output rows",
        ));
    }
    let rtol = match s.rtol {
        Some(r) => {
            let p = sp.field("rtol");
            rtol_in_range(&p, positive(&p, "solver", "rtol", "", r)?)?
        }
        None => 1e-6,
    };
    let max_step = match s.max_step {
        Some(h) => Some(time_step(
            &sp.field("max_step"),
            "max_step",
            positive(&sp.field("max_step"), "solver", "max_step", "s", h)?,
        )?),
        None => None,
    };
    if let Some(k) = s.max_order
        && !(1..=5).contains(&k)
    {
        return Err(problem(
            ErrorKind::InvalidValue,
            sp.field("max_order"),
            format!("solver: max_order must be 1 to 5 (BDF orders), got {k}"),
            "not in 1..=5",
        ));
    }
    let options = SimulationOptions {
        rtol,
        max_step,
        max_order: s.max_order,
        rotation_tolerance: match s.rotation_tolerance {
            None | Some(RotationToleranceSpec::Model) => RotationTolerance::Model,
            Some(RotationToleranceSpec::BodySize) => RotationTolerance::BodySize,
        },
        ..SimulationOptions::default()
    };

    let mut mb = ModelBuilder::new();
    mb.gravity(gravity);

    // Bodies.
    let bp = root.field("bodies");
    if spec.bodies.is_empty() {
        return Err(Box::new(
            Problem::new(
                ErrorKind::InvalidValue,
                bp,
                "the model has no bodies",
                "empty list",
            )
            .help("add at least one body: (name: ..., mass: ..., inertia: ..., position: ..., orientation: ...)"),
        ));
    }
    unique_names(
        "body",
        spec.bodies
            .iter()
            .enumerate()
            .map(|(k, b)| (bp.index(k), b.name.as_str())),
    )?;
    let size = spec_size(spec);
    let point_mass = |body: BodyRef| match body {
        BodyRef::Body(id) => matches!(spec.bodies[id.0].inertia, InertiaSpec::PointMass),
        BodyRef::Ground => false,
    };
    for (k, b) in spec.bodies.iter().enumerate() {
        let p = bp.index(k);
        let element = format!("body \"{}\"", b.name);
        let mass = finite(&p.field("mass"), &element, "mass", b.mass)?;
        if mass <= 0.0 {
            return Err(problem(
                ErrorKind::InvalidValue,
                p.field("mass"),
                format!(
                    "{element} is not physically possible: mass must be positive, got {mass} kg"
                ),
                "must be > 0 kg",
            ));
        }
        let j = match b.inertia {
            InertiaSpec::PointMass => point_mass_inertia(mass, size),
            _ => inertia(&p.field("inertia"), &element, &b.inertia)?,
        };
        let position = finite3(&p.field("position"), &element, "position", &b.position)?;
        let rotation = orientation(&p.field("orientation"), &element, &b.orientation)?;
        let mut body = Body::new(b.name.clone(), mass, j)
            .at(position)
            .oriented(rotation);
        body.velocity = components(&p.field("velocity"), &element, "velocity", &b.velocity)?;
        body.angular_velocity = components(
            &p.field("angular_velocity"),
            &element,
            "angular velocity",
            &b.angular_velocity,
        )?;
        body.fixed_position = b.fixed_position.unwrap_or([false; 3]);
        body.fixed_orientation = b.fixed_orientation.unwrap_or(false);
        if let Some(reason) = body_defect(&body) {
            return Err(Box::new(
                Problem::new(
                    ErrorKind::InvalidValue,
                    p.field("inertia"),
                    format!("{element} is not physically possible: {reason}"),
                    "impossible inertia",
                )
                .help("the inertia is about the centre of mass in the body frame, kg m²; a real body has positive principal moments with I1 + I2 >= I3"),
            ));
        }
        mb.add_body(body);
    }

    // Markers.
    let mp = root.field("markers");
    unique_names(
        "marker",
        spec.markers
            .iter()
            .enumerate()
            .map(|(k, m)| (mp.index(k), m.name.as_str())),
    )?;
    for (k, m) in spec.markers.iter().enumerate() {
        let p = mp.index(k);
        let element = format!("marker \"{}\"", m.name);
        let body = mb.body_ref(&element, &m.body).map_err(|_| {
            let names = spec.bodies.iter().map(|b| b.name.as_str());
            let suggestion = closest(&m.body, names.chain(["ground"]));
            Box::new(
                Problem::new(
                    ErrorKind::UnknownBody,
                    p.field("body"),
                    format!("{element} refers to unknown body \"{}\"", m.body),
                    "not defined",
                )
                .help(match suggestion {
                    Some(s) => format!("did you mean \"{s}\"?"),
                    None => "give the name of a body in `bodies`, or \"ground\"".to_string(),
                }),
            )
        })?;
        let origin = finite3(&p.field("origin"), &element, "origin", &m.origin)?;
        // A global marker's axes are turned into the body frame before the omitted ones are
        // completed, so that omitted axes are the body's (as for a body-frame marker), not
        // the global ones.
        let global = m.global.unwrap_or(false);
        let to_body = match body {
            BodyRef::Body(id) if global => mb.body(id).orientation.inverse(),
            _ => Rot3::identity(),
        };
        let in_body = |field: &str, v: &Triple| -> Result<Triple> {
            let v = finite3(&p.field(field), &element, &format!("`{field}`"), v)?;
            Ok((to_body * v).into())
        };
        let x_body = m
            .x_axis
            .as_ref()
            .map(|v| in_body("x_axis", v))
            .transpose()?;
        let z_body = m
            .z_axis
            .as_ref()
            .map(|v| in_body("z_axis", v))
            .transpose()?;
        let rotation = axes_rotation(
            &p,
            &element,
            x_body.as_ref().map(|x| ("x_axis", x)),
            z_body.as_ref().map(|z| ("z_axis", z)),
        )?;
        if point_mass(body) {
            let offset = match body {
                BodyRef::Body(id) if global => to_body * (origin - mb.body(id).position),
                _ => origin,
            };
            if offset.norm() > 1e-9 * size {
                return Err(Box::new(
                    Problem::new(
                        ErrorKind::InvalidValue,
                        p.field("origin"),
                        format!(
                            "{element} is on the point mass \"{}\", which has no extent: its markers must be at its centre of mass, got {:.6e} m from it",
                            m.body,
                            offset.norm()
                        ),
                        "not at the centre of mass",
                    )
                    .help("give origin: (0.0, 0.0, 0.0), or give the body an inertia"),
                ));
            }
        }
        if global {
            let frame = Frame {
                origin,
                rotation: to_body.inverse() * rotation,
            };
            mb.add_marker_global(m.name.clone(), body, frame);
        } else {
            mb.add_marker(m.name.clone(), body, Frame { origin, rotation });
        }
    }
    let markers = Markers {
        names: spec.markers.iter().map(|m| m.name.as_str()).collect(),
        bodies: spec
            .markers
            .iter()
            .map(|m| mb.body_ref("", &m.body).unwrap_or(BodyRef::Ground))
            .collect(),
        body_names: spec.bodies.iter().map(|b| b.name.as_str()).collect(),
    };
    let marker_names = &markers.names;

    // Constraint names: joints, motions and couplers together.
    let jp = root.field("joints");
    let op = root.field("motions");
    let cp = root.field("couplers");
    unique_names(
        "constraint",
        spec.joints
            .iter()
            .enumerate()
            .map(|(k, j)| (jp.index(k), j.name()))
            .chain(
                spec.motions
                    .iter()
                    .enumerate()
                    .map(|(k, m)| (op.index(k), m.name())),
            )
            .chain(
                spec.couplers
                    .iter()
                    .enumerate()
                    .map(|(k, c)| (cp.index(k), c.name())),
            ),
    )?;
    let two_bodies = |p: &SpecPath, element: &str, i: MarkerId, j: MarkerId| -> Result<()> {
        markers.two_bodies(
            p,
            element,
            i,
            j,
            "a joint acts between two different bodies (or a body and ground)",
        )
    };

    // Every marker's frame, for user constructors (built at the first user constraint).
    let (mut frames, n_markers) = (None, spec.markers.len());
    for (k, js) in spec.joints.iter().enumerate() {
        let p = jp.index(k);
        let constraint: Box<dyn Constraint> = match js {
            JointSpec::User {
                type_name,
                name,
                i,
                j,
                markers: listed,
                joints,
                params,
            } => {
                let frames = frames.get_or_insert_with(|| user::marker_frames(&mb, n_markers));
                let entry = user::UserEntry {
                    type_name,
                    name,
                    i: i.as_deref(),
                    j: j.as_deref(),
                    markers: listed,
                    joints,
                    params,
                };
                user::build(&mb, &markers, frames, spec, registry, &p, &entry)?
            }
            JointSpec::Custom {
                name,
                i,
                j,
                primitives,
            } => {
                let element = format!("joint \"{name}\"");
                let mi = marker(&mb, marker_names, p.field("i"), &element, i)?;
                let mj = marker(&mb, marker_names, p.field("j"), &element, j)?;
                two_bodies(&p, &element, mi, mj)?;
                if primitives.is_empty() {
                    return Err(problem(
                        ErrorKind::InvalidValue,
                        p.field("primitives"),
                        format!("{element} has no primitives"),
                        "empty list",
                    ));
                }
                let list: Vec<Primitive> = primitives.iter().map(|q| primitive(*q)).collect();
                Box::new(Joint::from_primitives(
                    name.clone(),
                    kind_of(&list),
                    mi,
                    mj,
                    list,
                ))
            }
            JointSpec::Distance {
                name,
                i,
                j,
                distance,
            } => {
                let element = format!("joint \"{name}\"");
                let mi = marker(&mb, marker_names, p.field("i"), &element, i)?;
                let mj = marker(&mb, marker_names, p.field("j"), &element, j)?;
                two_bodies(&p, &element, mi, mj)?;
                let at = p.field("distance");
                finite(&at, &element, "distance", *distance)?;
                let link = mbd_joints::Distance::new(name.clone(), mi, mj, *distance).map_err(
                    |message| {
                        problem(
                            ErrorKind::InvalidValue,
                            at.clone(),
                            format!("{element}: {message}"),
                            "not a positive length",
                        )
                    },
                )?;
                Box::new(link)
            }
            JointSpec::Spherical(m)
            | JointSpec::Universal(m)
            | JointSpec::Revolute(m)
            | JointSpec::Cylindrical(m)
            | JointSpec::Translational(m)
            | JointSpec::Planar(m)
            | JointSpec::Fixed(m)
            | JointSpec::InLine(m)
            | JointSpec::InPlane(m)
            | JointSpec::Orientation(m)
            | JointSpec::ParallelAxes(m) => {
                let element = format!("joint \"{}\"", m.name);
                let mi = marker(&mb, marker_names, p.field("i"), &element, &m.i)?;
                let mj = marker(&mb, marker_names, p.field("j"), &element, &m.j)?;
                two_bodies(&p, &element, mi, mj)?;
                let name = m.name.clone();
                Box::new(match js {
                    JointSpec::Spherical(_) => Joint::new(name, JointKind::Spherical, mi, mj),
                    JointSpec::Universal(_) => Joint::new(name, JointKind::Universal, mi, mj),
                    JointSpec::Revolute(_) => Joint::new(name, JointKind::Revolute, mi, mj),
                    JointSpec::Cylindrical(_) => Joint::new(name, JointKind::Cylindrical, mi, mj),
                    JointSpec::Translational(_) => {
                        Joint::new(name, JointKind::Translational, mi, mj)
                    }
                    JointSpec::Planar(_) => Joint::new(name, JointKind::Planar, mi, mj),
                    JointSpec::Fixed(_) => Joint::new(name, JointKind::Fixed, mi, mj),
                    JointSpec::Orientation(_) => Joint::new(name, JointKind::Orientation, mi, mj),
                    JointSpec::ParallelAxes(_) => Joint::new(name, JointKind::ParallelAxes, mi, mj),
                    JointSpec::InLine(_) => Joint::from_primitives(
                        name,
                        JointKind::Cylindrical,
                        mi,
                        mj,
                        vec![Primitive::InLine],
                    ),
                    _ => Joint::from_primitives(
                        name,
                        JointKind::Planar,
                        mi,
                        mj,
                        vec![Primitive::InPlane],
                    ),
                })
            }
        };
        mb.add_boxed_constraint(constraint);
    }

    for (k, ms) in spec.motions.iter().enumerate() {
        let p = op.index(k);
        let (name, i, j) = match ms {
            MotionSpec::Angle { name, i, j, .. }
            | MotionSpec::Displacement { name, i, j, .. }
            | MotionSpec::AngleTable { name, i, j, .. }
            | MotionSpec::DisplacementTable { name, i, j, .. } => (name, i, j),
        };
        let element = format!("motion \"{name}\"");
        let mi = marker(&mb, marker_names, p.field("i"), &element, i)?;
        let mj = marker(&mb, marker_names, p.field("j"), &element, j)?;
        two_bodies(&p, &element, mi, mj)?;
        match ms {
            MotionSpec::Angle {
                start,
                speed,
                harmonics,
                ..
            } => {
                let start = angle(&p.field("start"), &element, "start", *start)?;
                let raw = match speed {
                    AngularSpeed::Rpm(v) | AngularSpeed::RadPerS(v) | AngularSpeed::DegPerS(v) => {
                        *v
                    }
                };
                finite(&p.field("speed").index(0), &element, "speed", raw)?;
                let omega = finite(
                    &p.field("speed").index(0),
                    &element,
                    "speed",
                    speed.rad_per_s(),
                )?;
                if harmonics.is_empty() {
                    mb.add_constraint(AngleMotion::constant_speed(
                        name.clone(),
                        mi,
                        mj,
                        start,
                        omega,
                    ));
                    continue;
                }
                let mut terms = Vec::with_capacity(harmonics.len());
                for (n, h) in harmonics.iter().enumerate() {
                    let hp = p.field("harmonics").index(n);
                    let a = angle(&hp.field("amplitude"), &element, "amplitude", h.amplitude)?;
                    terms.push(harmonic(&hp, &element, a, h.frequency, h.phase)?);
                }
                mb.add_constraint(AngleMotion::new(
                    name.clone(),
                    mi,
                    mj,
                    profile(start, omega, terms),
                ));
            }
            MotionSpec::Displacement {
                start,
                speed,
                harmonics,
                ..
            } => {
                let start = finite(&p.field("start"), &element, "start (m)", *start)?;
                let speed = finite(&p.field("speed"), &element, "speed (m/s)", *speed)?;
                let mut terms = Vec::with_capacity(harmonics.len());
                for (n, h) in harmonics.iter().enumerate() {
                    let hp = p.field("harmonics").index(n);
                    let a = finite(
                        &hp.field("amplitude"),
                        &element,
                        "amplitude (m)",
                        h.amplitude,
                    )?;
                    terms.push(harmonic(&hp, &element, a, h.frequency, h.phase)?);
                }
                mb.add_constraint(DisplacementMotion::new(
                    name.clone(),
                    mi,
                    mj,
                    profile(start, speed, terms),
                ));
            }
            MotionSpec::AngleTable { points, .. } => {
                let mut f = Vec::with_capacity(points.len());
                for (n, (_, a)) in points.iter().enumerate() {
                    let at = p.field("points").index(n).index(1);
                    f.push(angle(&at, &element, "angle", *a)?);
                }
                let t = points.iter().map(|(t, _)| *t).collect();
                let profile = time_spline_profile(&p, &element, t, f)?;
                mb.add_constraint(AngleMotion::new(name.clone(), mi, mj, profile));
            }
            MotionSpec::DisplacementTable { points, .. } => {
                let (t, f) = points.iter().copied().unzip();
                let profile = time_spline_profile(&p, &element, t, f)?;
                mb.add_constraint(DisplacementMotion::new(name.clone(), mi, mj, profile));
            }
        }
    }

    for (k, cs) in spec.couplers.iter().enumerate() {
        let c = couplers::coupler(&mb, &markers, &cp.index(k), cs)?;
        mb.add_constraint(c);
    }

    let fp = root.field("forces");
    let ep = root.field("elements");
    unique_names(
        "force element",
        spec.forces
            .iter()
            .enumerate()
            .map(|(k, f)| (fp.index(k), f.load().name.as_str()))
            .chain(
                spec.elements
                    .iter()
                    .enumerate()
                    .map(|(k, e)| (ep.index(k), e.name())),
            ),
    )?;
    for (k, fs) in spec.forces.iter().enumerate() {
        let p = fp.index(k);
        let l = fs.load();
        let (element, unit) = match fs {
            ForceSpec::Force(_) => (format!("force \"{}\"", l.name), "force"),
            ForceSpec::Torque(_) => (format!("torque \"{}\"", l.name), "torque"),
        };
        let m = marker(&mb, marker_names, p.field("marker"), &element, &l.marker)?;
        if matches!(fs, ForceSpec::Torque(_)) && point_mass(markers.bodies[m.0]) {
            return Err(problem(
                ErrorKind::InvalidValue,
                p.field("marker"),
                format!(
                    "{element} acts on a point mass (marker \"{}\"), which has no rotational inertia to turn",
                    l.marker
                ),
                "on a point mass",
            ));
        }
        let value = finite3(&p.field("value"), &element, unit, &l.value)?;
        let direction = match l.direction {
            DirectionSpec::Global => Direction::Global,
            DirectionSpec::Marker => Direction::Marker,
        };
        let sp = p.field("scale");
        let table = match &l.scale {
            None => Vec::new(),
            Some(ScaleSpec::Table(points)) => time_function(&sp, &element, points)?,
            Some(general) => {
                let (function, argument) = match general {
                    ScaleSpec::Table(_) => unreachable!("handled above"),
                    ScaleSpec::Time(shape) => (
                        shape_function(&sp.index(0), &element, shape)?,
                        Argument::Time,
                    ),
                    ScaleSpec::Angle { i, j, shape } => {
                        let mi = marker(&mb, marker_names, sp.field("i"), &element, i)?;
                        let mj = marker(&mb, marker_names, sp.field("j"), &element, j)?;
                        (
                            shape_function(&sp.field("shape"), &element, shape)?,
                            Argument::Angle(mbd_joints::RotationAngle::new(mi, mj)),
                        )
                    }
                    ScaleSpec::Speed { i, j, shape } => {
                        let mi = marker(&mb, marker_names, sp.field("i"), &element, i)?;
                        let mj = marker(&mb, marker_names, sp.field("j"), &element, j)?;
                        (
                            shape_function(&sp.field("shape"), &element, shape)?,
                            Argument::Speed { i: mi, j: mj },
                        )
                    }
                };
                let name = l.name.clone();
                let load = match fs {
                    ForceSpec::Force(_) => {
                        FunctionLoad::force(name, m, direction, value, function, argument)
                    }
                    ForceSpec::Torque(_) => {
                        FunctionLoad::torque(name, m, direction, value, function, argument)
                    }
                };
                mb.add_boxed_force(Box::new(load));
                continue;
            }
        };
        let f = move |t: f64, _: &mbd_core::kinematics::MarkerKin| value * table_value(&table, t);
        match fs {
            ForceSpec::Force(_) => mb.add_force(Applied::force(l.name.clone(), m, direction, f)),
            ForceSpec::Torque(_) => mb.add_force(Applied::torque(l.name.clone(), m, direction, f)),
        };
    }

    for (k, es) in spec.elements.iter().enumerate() {
        let element = elements::element(&mb, &markers, &ep.index(k), es)?;
        mb.add_boxed_force(element);
    }

    let model = mb.build().map_err(|e| model_problem(spec, e))?;

    if let Some(out) = &spec.output
        && let Some(channels) = &out.channels
    {
        let names = channel_names(&model);
        let cp = root.field("output").field("channels");
        for (k, c) in channels.iter().enumerate() {
            if !names.iter().any(|n| channel_matches(c, n)) {
                let guess = closest(c, names.iter().map(String::as_str));
                return Err(Box::new(
                    Problem::new(
                        ErrorKind::UnknownChannel,
                        cp.index(k),
                        format!("output channel \"{c}\" does not exist in this model"),
                        "no such channel",
                    )
                    .help(match guess {
                        Some(g) => format!("did you mean \"{g}\"?"),
                        None => "channels are `time`, BODY.x .y .z .psi .theta .phi .vx .vy .vz .wx .wy .wz .ax .ay .az .alphax .alphay .alphaz, CONSTRAINT.fx .fy .fz .tx .ty .tz .lfx .lfy .lfz .ltx .lty .ltz, JOINT.angle .angle_rate .displacement .displacement_rate and the elements' channels; a trailing `*` matches a prefix".to_string(),
                    }),
                ));
            }
        }
    }

    Ok(Compiled {
        model,
        options,
        end_time,
        output_step,
    })
}

/// A core error after all checks: located by the element it names.
fn model_problem(spec: &ModelSpec, e: ModelError) -> Box<Problem> {
    let root = SpecPath::root();
    let constraint_path = |name: &str| {
        spec.joints
            .iter()
            .position(|j| j.name() == name)
            .map(|k| root.field("joints").index(k))
            .or_else(|| {
                spec.motions
                    .iter()
                    .position(|m| m.name() == name)
                    .map(|k| root.field("motions").index(k))
            })
            .or_else(|| {
                spec.couplers
                    .iter()
                    .position(|c| c.name() == name)
                    .map(|k| root.field("couplers").index(k))
            })
            .or_else(|| {
                spec.elements
                    .iter()
                    .position(|e| e.name() == name)
                    .map(|k| root.field("elements").index(k))
            })
            .unwrap_or_else(SpecPath::root)
    };
    let path = match &e {
        ModelError::InvalidBody { name, .. } => spec
            .bodies
            .iter()
            .position(|b| &b.name == name)
            .map(|k| root.field("bodies").index(k))
            .unwrap_or_else(SpecPath::root),
        ModelError::SelfConstraint { name, .. } | ModelError::DuplicateName { name, .. } => {
            constraint_path(name)
        }
        ModelError::MarkerOutOfRange { element, .. } => {
            let name = element.split('"').nth(1).unwrap_or_default();
            constraint_path(name)
        }
        _ => SpecPath::root(),
    };
    let kind = match &e {
        ModelError::DuplicateName { .. } => ErrorKind::DuplicateName,
        _ => ErrorKind::Model,
    };
    problem(kind, path, e.to_string(), "here")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_interpolates_and_holds() {
        let t = [(0.0, 0.0), (1.0, 2.0), (3.0, 2.0)];
        assert_eq!(table_value(&t, -1.0), 0.0);
        assert_eq!(table_value(&t, 0.5), 1.0);
        assert_eq!(table_value(&t, 1.0), 2.0);
        assert_eq!(table_value(&t, 9.0), 2.0);
        assert_eq!(table_value(&[(0.0, 3.0)], 5.0), 3.0);
    }

    #[test]
    fn axes_are_orthonormal_and_keep_z() {
        let p = SpecPath::root();
        let r = axes_rotation(
            &p,
            "m",
            Some(("x", &[1.0, 1.0, 0.0])),
            Some(("z", &[0.0, 0.0, 2.0])),
        )
        .unwrap();
        let m = r.matrix();
        assert!((m.transpose() * m - Mat3::identity()).norm() < 1e-14);
        assert!((m.column(2) - Vec3::z()).norm() < 1e-15);
        assert!((m.column(0) - Vec3::new(1.0, 1.0, 0.0).normalize()).norm() < 1e-15);
        let r = axes_rotation(&p, "m", Some(("x", &[0.0, 0.0, 1.0])), None).unwrap();
        assert!((r.matrix().column(0) - Vec3::z()).norm() < 1e-15);
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-14);
        let e = axes_rotation(
            &p,
            "m",
            Some(("x", &[0.0, 0.0, 1.0])),
            Some(("z", &[0.0, 0.0, -3.0])),
        );
        assert_eq!(e.unwrap_err().kind, ErrorKind::DegenerateAxis);
    }

    #[test]
    fn kind_labels_follow_the_primitive_list() {
        assert_eq!(
            kind_of(&JointKind::Revolute.primitives()),
            JointKind::Revolute
        );
        assert_eq!(kind_of(&[Primitive::InLine]), JointKind::Cylindrical);
    }
}
