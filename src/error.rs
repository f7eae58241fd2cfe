//! The library's one error type. Every failure names its input and what is wrong; a parameter
//! out of range is named by [`Param`], and each driver says it in its own words (the CLI as a
//! flag, a batch file as a key), so no library message speaks in command-line flags.

/// A parameter of a run, as the library knows it. Drivers map it to their own names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Param {
    /// θ of a view direction, in degrees.
    Theta,
    /// φ of a view direction, in degrees.
    Phi,
    /// A list of θ values.
    Thetas,
    /// A list of φ values.
    Phis,
    /// The side of the raster's ID buffer (or of a picture) in pixels.
    Resolution,
    /// The resolutions of a resolution study.
    Resolutions,
    /// The largest error a resolution study looks for.
    TargetError,
    /// The window fraction of the window boundary mode.
    Window,
    /// The boundary mode as a whole (window and periodic together).
    Boundary,
    /// The periodic boundary mode.
    Periodic,
    /// The normal bins of the per-normal study (θm × φm).
    NormalBins,
    /// One slice of a sweep, I/N.
    Shard,
    /// The GPU adapter's name.
    Adapter,
    /// A method or set of methods.
    Method,
    /// The analytic models of a fit, or a fit record naming them.
    Models,
    /// What a fit is fitted to (G1, the normal distribution, or both).
    FitTarget,
    /// A renderer to give a fit's parameters for.
    Renderer,
    /// The K × L patches a surface is split into and measured apart.
    Patches,
    /// The factors a surface is down-sampled by and fitted again at.
    Scales,
    /// The window sizes of the representative-area study, as fractions of the surface.
    Areas,
    /// The largest spread the representative-area study accepts.
    Tolerance,
    /// The K × L tiles one exact measurement is split into and summed.
    Tiles,
}

impl Param {
    /// The library's own name of the parameter.
    pub fn name(self) -> &'static str {
        match self {
            Param::Theta => "theta",
            Param::Phi => "phi",
            Param::Thetas => "theta list",
            Param::Phis => "phi list",
            Param::Resolution => "resolution",
            Param::Resolutions => "resolutions",
            Param::TargetError => "target error",
            Param::Window => "window",
            Param::Boundary => "boundary",
            Param::Periodic => "periodic boundary",
            Param::NormalBins => "normal bins",
            Param::Shard => "shard",
            Param::Adapter => "adapter",
            Param::Method => "method",
            Param::Models => "models",
            Param::FitTarget => "fit target",
            Param::Renderer => "renderer",
            Param::Patches => "patches",
            Param::Scales => "scales",
            Param::Areas => "areas",
            Param::Tolerance => "tolerance",
            Param::Tiles => "tiles",
        }
    }
}

/// A failure the user can act on. The CLI prints it on one line and exits with code 2.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A named input (a file, a surface spec, a folder, a stream) that cannot be used.
    #[error("{input}: {}", one_line(.problem))]
    Input { input: String, problem: String },
    /// A parameter whose value cannot be used; `value` is empty when the problem is the
    /// combination of parameters rather than one value.
    #[error("{}: {}", param_label(*.param, .value), one_line(.problem))]
    Param {
        param: Param,
        value: String,
        problem: String,
    },
    /// A file or folder that cannot be read or written: a directory, unreadable, not
    /// writable (drivers may say it as their I/O error).
    #[error("{input}: {}", one_line(.problem))]
    File { input: String, problem: String },
    /// A file that does not exist (drivers say it as theirs: Python's FileNotFoundError).
    #[error("{input}: no such file")]
    Missing { input: String },
    /// The GPU device or its driver failed, or there is none.
    #[error("{input}: {}", one_line(.problem))]
    Device { input: String, problem: String },
    /// An X3P file whose point data does not match the MD5 sum in its main.xml.
    #[error(
        "{input}: checksum mismatch: {entry} has MD5 {got}, main.xml says {want} (a damaged file)"
    )]
    Checksum {
        input: String,
        entry: String,
        got: String,
        want: String,
    },
}

impl Error {
    /// An input that cannot be used, and why.
    pub fn new(input: impl Into<String>, problem: impl Into<String>) -> Error {
        Error::Input {
            input: input.into(),
            problem: problem.into(),
        }
    }

    /// A file that cannot be read or written, and why.
    pub fn file(input: impl Into<String>, problem: impl Into<String>) -> Error {
        Error::File {
            input: input.into(),
            problem: problem.into(),
        }
    }

    /// A file that does not exist.
    pub fn missing(input: impl Into<String>) -> Error {
        Error::Missing {
            input: input.into(),
        }
    }

    /// A device failure, and what failed.
    pub fn device(input: impl Into<String>, problem: impl Into<String>) -> Error {
        Error::Device {
            input: input.into(),
            problem: problem.into(),
        }
    }

    /// A parameter value that cannot be used, and why.
    pub fn param(param: Param, value: impl ToString, problem: impl Into<String>) -> Error {
        Error::Param {
            param,
            value: value.to_string(),
            problem: problem.into(),
        }
    }

    /// What is wrong, without the input's name.
    pub fn problem(&self) -> String {
        match self {
            Error::Input { problem, .. }
            | Error::File { problem, .. }
            | Error::Device { problem, .. }
            | Error::Param { problem, .. } => one_line(problem),
            Error::Missing { .. } => "no such file".into(),
            Error::Checksum { .. } => {
                let s = self.to_string();
                let (_, p) = s.split_once(": checksum").expect("the checksum message");
                format!("checksum{p}")
            }
        }
    }

    /// The same failure with the input named differently (e.g. a folder for its shards).
    pub fn about(self, input: impl Into<String>) -> Error {
        Error::new(input, self.problem())
    }
}

fn param_label(p: Param, value: &str) -> String {
    if value.is_empty() {
        p.name().to_string()
    } else {
        format!("{} {value}", p.name())
    }
}

/// One line, whatever the underlying messages contain.
fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_one_line_and_name_the_input() {
        let e = Error::new("a.obj", "bad\nline");
        assert_eq!(e.to_string(), "a.obj: bad line");
        let p = Error::param(Param::Theta, 95, "θ must lie in [0, 90) degrees");
        assert_eq!(p.to_string(), "theta 95: θ must lie in [0, 90) degrees");
        assert_eq!(p.problem(), "θ must lie in [0, 90) degrees");
        let b = Error::param(Param::Boundary, "", "choose one");
        assert_eq!(b.to_string(), "boundary: choose one");
        let c = Error::Checksum {
            input: "s.x3p".into(),
            entry: "bindata/data.bin".into(),
            got: "aa".into(),
            want: "bb".into(),
        };
        assert_eq!(
            c.problem(),
            "checksum mismatch: bindata/data.bin has MD5 aa, main.xml says bb (a damaged file)"
        );
        assert_eq!(
            c.clone().about("x").to_string(),
            format!("x: {}", c.problem())
        );
    }
}
