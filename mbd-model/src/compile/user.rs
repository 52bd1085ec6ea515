//! `User(type: …)` joints → the constraints of the [`Registry`]: resolve the entry's markers,
//! joints and parameters, call the registered constructor, and locate its refusal.

use super::{Markers, Result, finite, problem};
use crate::error::{ErrorKind, Problem, closest};
use crate::locate::SpecPath;
use crate::registry::{MarkerFrame, Registry, UserConstraintArgs, UserField, UserJoint};
use crate::spec::{JointSpec, ModelSpec};
use mbd_core::body::BodyRef;
use mbd_core::constraint::Constraint;
use mbd_core::math::Frame;
use mbd_core::{MarkerId, ModelBuilder};
use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Every marker of `mb` with its frame on its body and its global frame at the bodies'
/// stated initial configuration.
pub(super) fn marker_frames(mb: &ModelBuilder, n_markers: usize) -> Vec<MarkerFrame> {
    (0..n_markers)
        .map(|k| {
            let m = mb.marker(MarkerId(k));
            let initial = match m.body {
                BodyRef::Ground => m.frame,
                BodyRef::Body(id) => {
                    let b = mb.body(id);
                    Frame {
                        origin: b.position + b.orientation * m.frame.origin,
                        rotation: b.orientation * m.frame.rotation,
                    }
                }
            };
            MarkerFrame {
                name: m.name.clone(),
                body: m.body,
                local: m.frame,
                initial,
            }
        })
        .collect()
}

/// The entry of a user constraint, as the file gives it.
pub(super) struct UserEntry<'s> {
    pub type_name: &'s str,
    pub name: &'s str,
    pub i: Option<&'s str>,
    pub j: Option<&'s str>,
    pub markers: &'s [String],
    pub joints: &'s [String],
    pub params: &'s BTreeMap<String, f64>,
}

/// Joint `name` of the spec's `joints`, resolved to its markers.
fn joint(
    mb: &ModelBuilder,
    markers: &Markers,
    spec: &ModelSpec,
    path: SpecPath,
    element: &str,
    name: &str,
) -> Result<UserJoint> {
    let Some(js) = spec.joints.iter().find(|j| j.name() == name) else {
        let help = match closest(name, spec.joints.iter().map(JointSpec::name)) {
            Some(g) => format!("did you mean \"{g}\"? (joints are named in the `joints` list)"),
            None => "joints are named in the `joints` list".to_string(),
        };
        return Err(Box::new(
            Problem::new(
                ErrorKind::UserConstraint,
                path,
                format!("{element} refers to unknown joint \"{name}\""),
                "not defined",
            )
            .help(help),
        ));
    };
    let (kind, pair) = js.kind_and_markers();
    let Some((i, j)) = pair else {
        return Err(problem(
            ErrorKind::UserConstraint,
            path,
            format!("{element}: joint \"{name}\" ({kind}) has no marker pair `i`, `j` to read"),
            "no markers I and J",
        ));
    };
    Ok(UserJoint {
        name: name.to_string(),
        kind,
        i: markers.resolve(mb, path.clone(), element, i)?,
        j: markers.resolve(mb, path, element, j)?,
    })
}

/// The path of the entry `field` of the user constraint at `p`.
fn field_path(p: &SpecPath, field: &UserField) -> SpecPath {
    match field {
        UserField::I => p.field("i"),
        UserField::J => p.field("j"),
        UserField::Markers(None) => p.field("markers"),
        UserField::Markers(Some(k)) => p.field("markers").index(*k),
        UserField::Joints(None) => p.field("joints"),
        UserField::Joints(Some(k)) => p.field("joints").index(*k),
        UserField::Params(None) => p.field("params"),
        UserField::Params(Some(key)) => p.field("params").key(key),
    }
}

/// Build the user constraint `entry` at `p` with its registered constructor.
pub(super) fn build(
    mb: &ModelBuilder,
    markers: &Markers,
    frames: &[MarkerFrame],
    spec: &ModelSpec,
    registry: &Registry,
    p: &SpecPath,
    entry: &UserEntry,
) -> Result<Box<dyn Constraint>> {
    let UserEntry {
        type_name, name, ..
    } = *entry;
    let element = format!("user constraint \"{name}\"");
    let Some(constructor) = registry.get(type_name) else {
        let names: Vec<String> = registry.names().map(|n| format!("\"{n}\"")).collect();
        let listed = if names.is_empty() {
            "no user constraint types are registered".to_string()
        } else {
            format!("registered types: {}", names.join(", "))
        };
        let help = match closest(type_name, registry.names()) {
            Some(g) => format!("did you mean \"{g}\"? ({listed})"),
            None => listed,
        };
        return Err(Box::new(
            Problem::new(
                ErrorKind::UnknownUserType,
                p.field("type"),
                format!("{element} has unknown type \"{type_name}\""),
                "not registered",
            )
            .help(help),
        ));
    };
    let one = |field: &str, m: Option<&str>| -> Result<Option<MarkerId>> {
        m.map(|m| markers.resolve(mb, p.field(field), &element, m))
            .transpose()
    };
    let (mi, mj) = (one("i", entry.i)?, one("j", entry.j)?);
    let listed = entry
        .markers
        .iter()
        .enumerate()
        .map(|(k, m)| markers.resolve(mb, p.field("markers").index(k), &element, m))
        .collect::<Result<Vec<_>>>()?;
    let joints = entry
        .joints
        .iter()
        .enumerate()
        .map(|(k, j)| joint(mb, markers, spec, p.field("joints").index(k), &element, j))
        .collect::<Result<Vec<_>>>()?;
    for (key, v) in entry.params {
        finite(
            &p.field("params").key(key),
            &element,
            &format!("parameter \"{key}\""),
            *v,
        )?;
    }
    let args = UserConstraintArgs::new(
        name,
        type_name,
        mi,
        mj,
        &listed,
        &joints,
        entry.params,
        frames,
    );
    let built = catch_unwind(AssertUnwindSafe(|| constructor(&args)))
        .unwrap_or_else(|_| Err("its constructor panicked".to_string()));
    let c = built.map_err(|reason| {
        let at = args
            .blamed()
            .map_or_else(|| p.clone(), |f| field_path(p, &f));
        Box::new(
            Problem::new(
                ErrorKind::UserConstraint,
                at,
                format!("{element} (type \"{type_name}\"): {reason}"),
                "refused by its constructor",
            )
            .help(format!(
                "see the documentation of the \"{type_name}\" constraint for its markers and parameters"
            )),
        )
    })?;
    if c.markers().is_empty() || c.markers().iter().any(|m| m.0 >= frames.len()) {
        return Err(problem(
            ErrorKind::UserConstraint,
            p.clone(),
            format!(
                "{element} (type \"{type_name}\"): its constructor returned a constraint without valid markers"
            ),
            "refused",
        ));
    }
    if c.name() != name {
        return Err(problem(
            ErrorKind::UserConstraint,
            p.field("name"),
            format!(
                "{element} (type \"{type_name}\"): its constructor named it \"{}\"",
                c.name()
            ),
            "name not kept",
        ));
    }
    Ok(c)
}
