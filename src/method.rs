//! The two ways of measuring: the exact oracle and the raster approximator, as one serde enum
//! (records and reports compare methods by value, never by string), and the set a run uses.

use std::fmt;

use serde::{Deserialize, Serialize};

/// One method. Serialized in lowercase ("exact", "raster"); ordered exact before raster.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    Exact,
    Raster,
}

impl Method {
    pub const ALL: [Method; 2] = [Method::Exact, Method::Raster];

    pub fn name(self) -> &'static str {
        match self {
            Method::Exact => "exact",
            Method::Raster => "raster",
        }
    }

    /// "exact" or "raster"; anything else is not a method.
    pub fn from_name(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// Which methods a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Methods {
    pub exact: bool,
    pub raster: bool,
}

impl Methods {
    pub const EXACT: Methods = Methods {
        exact: true,
        raster: false,
    };
    pub const RASTER: Methods = Methods {
        exact: false,
        raster: true,
    };
    pub const BOTH: Methods = Methods {
        exact: true,
        raster: true,
    };

    /// "exact", "raster" or "both".
    pub fn from_name(s: &str) -> Option<Methods> {
        match s {
            "both" => Some(Methods::BOTH),
            _ => Method::from_name(s).map(Methods::only),
        }
    }

    pub fn only(m: Method) -> Methods {
        match m {
            Method::Exact => Methods::EXACT,
            Method::Raster => Methods::RASTER,
        }
    }

    /// The methods in the set, exact first.
    pub fn list(&self) -> Vec<Method> {
        Method::ALL
            .into_iter()
            .filter(|m| self.contains(*m))
            .collect()
    }

    pub fn contains(&self, m: Method) -> bool {
        match m {
            Method::Exact => self.exact,
            Method::Raster => self.raster,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_serde_and_from_name() {
        for m in Method::ALL {
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(json, format!("\"{}\"", m.name()));
            assert_eq!(serde_json::from_str::<Method>(&json).unwrap(), m);
            assert_eq!(Method::from_name(m.name()), Some(m));
        }
        assert_eq!(Method::from_name("both"), None);
        assert_eq!(Methods::from_name("both").unwrap().list(), Method::ALL);
        assert_eq!(
            Methods::from_name("raster").unwrap().list(),
            [Method::Raster]
        );
        assert_eq!(Methods::from_name("Exact"), None);
    }
}
