//! clap adapters for `xcheck bulk …` and `xcheck bench …` (wired by the lead).
