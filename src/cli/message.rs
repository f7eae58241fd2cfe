//! Library errors as the command line says them: a parameter by the flag that sets it.

use crate::error::{Error, Param};

/// An error as the command line says it: parameters by their flags, one line.
pub fn message(e: &Error) -> String {
    match e {
        Error::Param {
            param,
            value,
            problem,
        } => {
            let f = flag(*param);
            let problem = problem.replace(['\n', '\r'], " ");
            if value.is_empty() {
                format!("{f}: {problem}")
            } else {
                format!("{f} {value}: {problem}")
            }
        }
        Error::Checksum { .. } => format!(
            "{}; --no-checksum reads it anyway)",
            e.to_string().trim_end_matches(')')
        ),
        Error::Input { .. } | Error::File { .. } | Error::Missing { .. } | Error::Device { .. } => {
            e.to_string()
        }
    }
}

/// The flag that sets a parameter.
fn flag(p: Param) -> &'static str {
    match p {
        Param::Theta | Param::Thetas => "--theta",
        Param::Phi | Param::Phis => "--phi",
        Param::Resolution => "--resolution",
        Param::Resolutions => "--resolutions",
        Param::TargetError => "--target-error",
        Param::Window => "--window",
        Param::Boundary => "--window/--periodic",
        Param::Periodic => "--periodic",
        Param::NormalBins => "--bins-theta/--bins-phi",
        Param::Shard => "--shard",
        Param::Adapter => "--adapter",
        Param::Method => "--method",
        Param::Models => "--models",
        Param::FitTarget => "--target",
        Param::Renderer => "--export",
        Param::Patches => "--patches",
        Param::Scales => "--scales",
        Param::Areas => "--areas",
        Param::Tolerance => "--tolerance",
        Param::Tiles => "--tiles",
    }
}
