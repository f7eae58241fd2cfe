//! Built-in surface generators: deterministic from their parameters (and seed) and periodic by
//! construction over the unit cell (a sinusoid's cell is a whole number of wavelengths).

pub mod flat;
pub mod gaussian;
pub mod grid;
pub mod sinusoid;
pub mod vgroove;

pub use flat::Flat;
pub use gaussian::Gaussian;
pub use sinusoid::Sinusoid;
pub use vgroove::VGroove;
