//! Two joint primitives written outside the framework with its public API only, as
//! `docs/extending.md` walks through them: a point on a circle (a bead on a wire ring, with
//! analytic derivatives to second order) and a rack and pinion acting on two joints'
//! coordinates (its acceleration term left numeric), both registered for RON.

pub mod on_circle;
pub mod rack;

pub use on_circle::OnCircle;
pub use rack::Rack;

use mbd_model::Registry;

/// The registry of this crate's types: `"on_circle"` and `"rack"`.
pub fn registry() -> Registry {
    Registry::new()
        .with("on_circle", OnCircle::from_args)
        .with("rack", Rack::from_args)
}
