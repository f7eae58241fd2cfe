//! Errors of the oracle: invalid input, or a configuration that has no single answer.

use std::fmt;

/// Why the oracle refused to compute.
#[derive(Debug, Clone, PartialEq)]
pub enum OracleError {
    /// A vertex coordinate is NaN or infinite.
    NonFinite { vertex: usize },
    /// A vertex coordinate is so large (beyond ±1e150) that areas would overflow `f64`.
    TooLarge { vertex: usize },
    /// A triangle names a vertex that does not exist.
    BadIndex { triangle: usize, index: u32 },
    /// The direction is not a finite non-zero vector, or points below the horizon.
    BadDirection(String),
    /// The boundary mode's parameters are invalid.
    BadBoundary(String),
    /// Two front-facing facets pass through each other: there is no depth order on their overlap.
    Interpenetrating { a: usize, b: usize },
    /// The mesh has no triangles.
    Empty,
    /// The mesh has more triangles than the oracle's facet ids can name.
    TooManyFacets { facets: usize, max: usize },
}

impl fmt::Display for OracleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OracleError::NonFinite { vertex } => {
                write!(f, "vertex {vertex} has a NaN or infinite coordinate")
            }
            OracleError::TooLarge { vertex } => write!(
                f,
                "vertex {vertex} has a coordinate beyond ±1e150, where areas overflow f64"
            ),
            OracleError::BadIndex { triangle, index } => {
                write!(f, "triangle {triangle} references missing vertex {index}")
            }
            OracleError::BadDirection(s) => write!(f, "bad direction: {s}"),
            OracleError::BadBoundary(s) => write!(f, "bad boundary mode: {s}"),
            OracleError::Interpenetrating { a, b } => write!(
                f,
                "facets {a} and {b} interpenetrate (their depth order changes inside their overlap)"
            ),
            OracleError::Empty => write!(f, "the mesh has no triangles"),
            OracleError::TooManyFacets { facets, max } => write!(
                f,
                "the mesh has {facets} triangles, more than the {max} the exact method can name"
            ),
        }
    }
}

impl std::error::Error for OracleError {}
