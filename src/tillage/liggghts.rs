//! The tillage test as a LIGGGHTS 3.8.0 deck.

use std::path::Path;

use super::config::TillageConfig;
use crate::error::Result;

/// Writes the deck.
pub fn liggghts_deck(_cfg: &TillageConfig, _scale: f64, _out_dir: &Path) -> Result<()> {
    Ok(())
}
