//! The subcommands whose arguments and runs live outside the library: clap argument structs,
//! their conversion into library options, and the runs that print the results.

/// `fontcomplete eval`: [`eval::EvalArgs`] → [`fontcomplete::eval::EvalRequest`], [`eval::run`].
pub mod eval;
/// `fontcomplete train`: [`train::TrainArgs`] → [`fontcomplete::car::train::TrainConfig`],
/// [`train::run`].
pub mod train;
