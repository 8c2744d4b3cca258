//! dem-xcheck: a verification harness for DEM contact laws built around the
//! Edinburgh Elasto-Plastic Adhesion (EEPA) model.
//!
//! Units are SI throughout (m, kg, s, N, Pa, J/m²); conversions happen only at
//! the CLI and file boundaries (`units`).
#![warn(missing_docs)]

pub mod doe;
