//! Elastic and contact elements (to come, issue "Beams, bushings, contact and friction
//! elements, and linear (modal) analysis"): the Euler-Bernoulli beam field of seed 002 eq 8,
//! the six-component bushing, translational and rotational spring-dampers, one-sided impact,
//! and the flexible-shaft helper. Each implements `mbd_core::force::ForceElement`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]
