//! YADE 2023.02a: script writer and output parser.

pub mod deck;
pub mod parse;
