//! `couplers:` → [`mbd_joints::Coupler`]: gear pairs and general linear couplers.

use super::{Markers, Result, angle, finite, problem};
use crate::error::{ErrorKind, Problem};
use crate::locate::SpecPath;
use crate::spec::{CoordinateSpec, CouplerSpec, MarkerPair};
use mbd_core::{MarkerId, ModelBuilder};
use mbd_joints::{Coupler, CouplerTerm, JointCoordinate};

const HELP: &str = "a coupler term reads the coordinate of a joint between two different bodies \
                    (or a body and ground): give the markers of that joint";

/// The markers of one joint coordinate at `path` (`path.i`, `path.j`), on two bodies.
fn pair(
    mb: &ModelBuilder,
    markers: &Markers,
    path: &SpecPath,
    element: &str,
    i: &str,
    j: &str,
) -> Result<(MarkerId, MarkerId)> {
    let mi = markers.resolve(mb, path.field("i"), element, i)?;
    let mj = markers.resolve(mb, path.field("j"), element, j)?;
    markers.two_bodies(path, element, mi, mj, HELP)?;
    Ok((mi, mj))
}

/// A term's ratio: finite and non-zero.
fn ratio(path: &SpecPath, element: &str, what: &str, r: f64) -> Result<f64> {
    finite(path, element, what, r)?;
    if r == 0.0 {
        return Err(Box::new(
            Problem::new(
                ErrorKind::InvalidValue,
                path.clone(),
                format!("{element}: {what} must not be 0"),
                "zero",
            )
            .help(
                "a zero ratio drops the coordinate from the equation; to hold a joint still use a \
                 motion with zero speed, or remove the term",
            ),
        ));
    }
    Ok(r)
}

/// Two terms of one coupler must not read the same joint coordinate.
fn distinct(
    paths: &[SpecPath],
    element: &str,
    keys: &[(MarkerId, MarkerId, CoordinateSpec)],
) -> Result<()> {
    for b in 1..keys.len() {
        for a in 0..b {
            if keys[a] == keys[b] {
                return Err(Box::new(
                    Problem::new(
                        ErrorKind::InvalidValue,
                        paths[b].clone(),
                        format!(
                            "{element}: terms {} and {} read the same joint coordinate",
                            a + 1,
                            b + 1
                        ),
                        "same markers and coordinate",
                    )
                    .related(paths[a].clone(), "first read here")
                    .help("combine them into one term (add the ratios)"),
                ));
            }
        }
    }
    Ok(())
}

fn refused(p: &SpecPath, reason: String) -> Box<Problem> {
    problem(ErrorKind::InvalidValue, p.clone(), reason, "refused")
}

pub(super) fn coupler(
    mb: &ModelBuilder,
    markers: &Markers,
    p: &SpecPath,
    spec: &CouplerSpec,
) -> Result<Coupler> {
    match spec {
        CouplerSpec::Gear {
            name,
            driver,
            driven,
            ratio: r,
            offset,
        } => {
            let element = format!("gear coupler \"{name}\"");
            let resolve = |field: &str, m: &MarkerPair| {
                pair(mb, markers, &p.field(field), &element, &m.i, &m.j)
            };
            let a = resolve("driver", driver)?;
            let b = resolve("driven", driven)?;
            distinct(
                &[p.field("driver"), p.field("driven")],
                &element,
                &[
                    (a.0, a.1, CoordinateSpec::Rotation),
                    (b.0, b.1, CoordinateSpec::Rotation),
                ],
            )?;
            let r = ratio(&p.field("ratio"), &element, "the gear ratio", *r)?;
            let offset = match offset {
                Some(o) => angle(&p.field("offset"), &element, "offset", *o)?,
                None => 0.0,
            };
            Coupler::gear(name.clone(), a, b, r, offset).map_err(|e| refused(p, e))
        }
        CouplerSpec::Linear {
            name,
            terms,
            constant,
        } => {
            let element = format!("coupler \"{name}\"");
            let tp = p.field("terms");
            if !(2..=3).contains(&terms.len()) {
                return Err(Box::new(
                    Problem::new(
                        ErrorKind::InvalidValue,
                        tp,
                        format!("{element} needs 2 or 3 terms, got {}", terms.len()),
                        match terms.len() {
                            1 => "1 term".to_string(),
                            n => format!("{n} terms"),
                        },
                    )
                    .help(
                        "a coupler relates two or three joint coordinates: \
                         terms: [(i: .., j: .., coordinate: Rotation, ratio: ..), ...]",
                    ),
                ));
            }
            let mut built = Vec::with_capacity(terms.len());
            let mut keys = Vec::with_capacity(terms.len());
            let mut paths = Vec::with_capacity(terms.len());
            for (k, t) in terms.iter().enumerate() {
                let path = tp.index(k);
                let (i, j) = pair(mb, markers, &path, &element, &t.i, &t.j)?;
                let r = ratio(
                    &path.field("ratio"),
                    &element,
                    &format!("the ratio of term {}", k + 1),
                    t.ratio,
                )?;
                let coordinate = match t.coordinate {
                    CoordinateSpec::Rotation => JointCoordinate::Rotation,
                    CoordinateSpec::Translation => JointCoordinate::Translation,
                };
                built.push(CouplerTerm::new(i, j, coordinate, r));
                keys.push((i, j, t.coordinate));
                paths.push(path);
            }
            distinct(&paths, &element, &keys)?;
            let c = match constant {
                Some(c) => finite(&p.field("constant"), &element, "constant", *c)?,
                None => 0.0,
            };
            Coupler::new(name.clone(), built, c).map_err(|e| refused(p, e))
        }
    }
}
