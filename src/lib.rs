//! dem-xcheck: a verification harness for DEM contact laws built around the
//! Edinburgh Elasto-Plastic Adhesion (EEPA) model.
//!
//! Data flow: a case file (`case`) is validated into a [`case::Case`]; the
//! contact law (`contact`, the only force law) is driven by the two-particle
//! drivers (`pair`); curves and checks (`verify`) are reported (`report`).
//!
//! Units are SI throughout (m, kg, s, N, Pa, J/m²); conversions happen only at
//! the CLI and file boundaries (`units`).
#![warn(missing_docs)]

pub mod bulk;
pub mod calibrate;
pub mod case;
pub mod cli;
pub mod compare;
pub mod compare_bulk;
pub mod contact;
pub mod curve;
pub mod doe;
pub mod engine;
pub mod error;
pub mod gap;
pub mod io;
pub mod pair;
pub mod protocol;
pub mod report;
pub mod tillage;
pub mod units;
pub mod verify;
