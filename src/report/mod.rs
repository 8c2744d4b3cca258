//! Formatting only, no physics: text tables, JSON and SVG plots.

pub mod plot;
pub mod table;
