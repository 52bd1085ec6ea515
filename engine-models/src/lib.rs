//! Engine models (to come): crank-train builders, cylinder pressure (measured trace or
//! single-zone Wiebe/Woschni model), starter and load torques, Petroff bearing and piston-ring
//! friction, the clutch, engine mounts, order analysis, torsional (Holzer) analysis and
//! misfire detection — seeds 002, 000 and 001.
#![forbid(unsafe_code)]
#![warn(missing_docs)]
