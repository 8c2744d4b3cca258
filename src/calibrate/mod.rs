//! The paper's calibration workflow as a resumable campaign: Plackett–Burman
//! screening, a response-surface design on the significant factors, quadratic
//! fits with ANOVA, Derringer–Suich desirability, and verification repeats at the
//! optimum. Simulations go through the [`Simulator`] trait (native solver,
//! engine decks, or an analytic surrogate for testing the workflow itself).

pub mod campaign;
pub mod cli;
pub mod native;
pub mod plan;
pub mod simulator;

pub use campaign::{Campaign, CampaignSummary};
pub use native::NativeSimulator;
pub use plan::Plan;
pub use simulator::{Simulator, SurrogateSimulator};
