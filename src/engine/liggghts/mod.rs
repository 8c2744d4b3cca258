//! LIGGGHTS-PUBLIC 3.8.0: deck writer and output parser.

pub mod deck;
pub mod parse;
