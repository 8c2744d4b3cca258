//! Parser of the LIGGGHTS deck output (`fix print`): `#` comment lines, then
//! `step time_s overlap_m force_n [relative_velocity_m_s]`. Never panics.

use crate::engine::EngineOutput;
use crate::error::Result;

/// Parses the output text.
pub fn parse(text: &str) -> Result<EngineOutput> {
    crate::engine::reference::parse_columns(text, "liggghts-3.8.0")
}
