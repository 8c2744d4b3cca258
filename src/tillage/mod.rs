//! The high-speed tillage soil-bin test (seed paper, "Validation test"): tool
//! geometry, bed measurements (ditch width, disturbed width, tracer regions).

pub mod measure;
pub mod tool;
