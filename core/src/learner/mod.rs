//! The evolutionary algorithm of Sec. IV, Fig. 7 (issue 6).
//!
//! - [`GaParams`] (the paper's settings by default) becomes [`ValidGaParams`] through
//!   [`GaParams::check`]; only valid parameters learn.
//! - [`Ga`] is the algorithm's state: [`Ga::init`] builds the examples population,
//!   [`Ga::next_iter`] runs one iteration (crossover and mutation without selection,
//!   evaluation, token competition, resize and refill), [`Ga::finish`] selects the rules
//!   ([`Learned`]) of the final [`KnowledgeBase`](crate::method::KnowledgeBase).
//! - [`learn`] runs it all, calling an observer after each iteration.
//! - [`synthetic`]: labelled patterns drawn from a seed, for tests and benches.
//! - [`fitness`]: the evaluation of rules on the training patterns and Eq. (11)-(14).
//!
//! Every random choice comes from one seed (ChaCha8); evaluation runs in parallel with rayon
//! and sums in a fixed order, so the learned knowledge base does not depend on the thread
//! count.

mod errors;
pub mod fitness;
mod ga;
mod params;
pub mod synthetic;

pub use errors::LearnerError;
pub use ga::{Ga, Individual, IterStats, Learned, learn};
pub use params::{
    Confidence, ExampleValues, GaParams, InitialPopulation, MAX_POP_SIZE, ValidGaParams,
};
