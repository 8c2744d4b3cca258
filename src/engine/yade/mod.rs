//! YADE 2023.02a: script writer and output parser.

pub mod clump;
pub mod deck;
pub mod parse;
