//! Fixed-layout binary files, as the instruments write them: fields at byte offsets, little- or
//! big-endian, read with bounds checks, so that a short or lying file is refused in one line
//! (naming the field and the byte it needs) instead of being indexed past its end. The
//! layouts themselves are tables of offsets in each reader; this module only reads them.

use crate::error::{Error, Result};

/// A file's bytes, read as fields of one byte order; `name` names the file in errors.
#[derive(Clone, Copy)]
pub struct Fields<'a> {
    pub name: &'a str,
    pub bytes: &'a [u8],
    big: bool,
}

impl<'a> Fields<'a> {
    pub fn le(name: &'a str, bytes: &'a [u8]) -> Self {
        Fields {
            name,
            bytes,
            big: false,
        }
    }

    pub fn be(name: &'a str, bytes: &'a [u8]) -> Self {
        Fields {
            name,
            bytes,
            big: true,
        }
    }

    /// The error of this file: `problem` prefixed by its name.
    pub fn error(&self, problem: impl Into<String>) -> Error {
        Error::new(self.name, problem)
    }

    /// Bytes `at .. at + len`, or a refusal saying that `what` lies past the end.
    pub fn slice(&self, at: usize, len: usize, what: &str) -> Result<&'a [u8]> {
        let end = at.checked_add(len);
        match end.and_then(|e| self.bytes.get(at..e)) {
            Some(s) => Ok(s),
            None => Err(self.error(format!(
                "truncated: {what} would end at byte {}, past the file's {} bytes",
                end.map_or_else(|| "∞".to_string(), |e| e.to_string()),
                self.bytes.len()
            ))),
        }
    }

    fn array<const N: usize>(&self, at: usize, what: &str) -> Result<[u8; N]> {
        let s = self.slice(at, N, what)?;
        Ok(s.try_into().expect("N bytes"))
    }

    pub fn u8(&self, at: usize, what: &str) -> Result<u8> {
        Ok(self.array::<1>(at, what)?[0])
    }

    pub fn u16(&self, at: usize, what: &str) -> Result<u16> {
        let b = self.array(at, what)?;
        Ok(if self.big {
            u16::from_be_bytes(b)
        } else {
            u16::from_le_bytes(b)
        })
    }

    pub fn i16(&self, at: usize, what: &str) -> Result<i16> {
        Ok(self.u16(at, what)? as i16)
    }

    pub fn u32(&self, at: usize, what: &str) -> Result<u32> {
        let b = self.array(at, what)?;
        Ok(if self.big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }

    pub fn i32(&self, at: usize, what: &str) -> Result<i32> {
        Ok(self.u32(at, what)? as i32)
    }

    pub fn f32(&self, at: usize, what: &str) -> Result<f32> {
        Ok(f32::from_bits(self.u32(at, what)?))
    }

    pub fn f64(&self, at: usize, what: &str) -> Result<f64> {
        let b = self.array(at, what)?;
        Ok(f64::from_bits(if self.big {
            u64::from_be_bytes(b)
        } else {
            u64::from_le_bytes(b)
        }))
    }

    /// `n` stored numbers of type `T` from byte `at`, in the order stored, each made a height
    /// by `height` (the format's scale, and NaN for its missing-point marker); refused where
    /// they run past the end. The one decode loop of the fixed-layout readers.
    pub fn heights<T: Sample>(
        &self,
        at: usize,
        n: usize,
        what: &str,
        height: impl Fn(T) -> f64,
    ) -> Result<Vec<f64>> {
        let len = n.saturating_mul(T::WIDTH);
        let raw = self.slice(at, len, what)?;
        let chunks = raw.chunks_exact(T::WIDTH);
        Ok(if self.big {
            chunks.map(|c| height(T::be(c))).collect()
        } else {
            chunks.map(|c| height(T::le(c))).collect()
        })
    }

    /// Text of at most `len` bytes at `at`, up to its first NUL, as Latin-1 (the instruments'
    /// code page), trimmed.
    pub fn text(&self, at: usize, len: usize, what: &str) -> Result<String> {
        Ok(latin1(self.slice(at, len, what)?))
    }
}

/// A number type the instruments store heights as: its width, read from exactly that many
/// bytes in either order, and widened to f64 without loss.
pub trait Sample: Copy + Into<f64> {
    const WIDTH: usize;
    fn le(b: &[u8]) -> Self;
    fn be(b: &[u8]) -> Self;
}

macro_rules! sample {
    ($($t:ty),*) => {$(
        impl Sample for $t {
            const WIDTH: usize = std::mem::size_of::<$t>();
            fn le(b: &[u8]) -> Self {
                <$t>::from_le_bytes(b.try_into().expect("WIDTH bytes"))
            }
            fn be(b: &[u8]) -> Self {
                <$t>::from_be_bytes(b.try_into().expect("WIDTH bytes"))
            }
        }
    )*};
}

sample!(u8, i8, u16, i16, u32, i32, f32, f64);

/// Bytes up to the first NUL as Latin-1 text, trimmed of spaces and control characters.
pub fn latin1(b: &[u8]) -> String {
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    let s: String = b[..end].iter().map(|&c| c as char).collect();
    s.trim_matches(|c: char| c.is_whitespace() || c.is_control())
        .to_string()
}

/// Empty text as `None`.
pub fn some(s: String) -> Option<String> {
    (!s.is_empty()).then_some(s)
}

/// Metres per `unit`, for the units instruments write (µ in Latin-1, in UTF-8, as `u`, or as
/// the MS-DOS code page's 0xE6, which Latin-1 reads as `æ`); `None` for any other.
pub fn metres_per(unit: &str) -> Option<f64> {
    Some(match unit.trim() {
        "m" => 1.0,
        "dm" => 1e-1,
        "cm" => 1e-2,
        "mm" => 1e-3,
        "µm" | "um" | "æm" | "Âµm" | "μm" => 1e-6,
        "nm" => 1e-9,
        "pm" => 1e-12,
        "Å" | "A" => 1e-10,
        _ => return None,
    })
}

/// The grid's points, refused before anything is decoded where the header's sizes cannot
/// be: fewer than 2 × 2, more than the file holds at `width` bytes a point from `at` (a
/// header that lies), or more than memory holds for the grid and its mesh (about 80 bytes a
/// point besides the data).
pub fn grid_points(
    f: &Fields,
    (nx, ny): (usize, usize),
    at: usize,
    width: usize,
    what: &str,
) -> Result<usize> {
    if nx < 2 || ny < 2 {
        return Err(f.error(format!(
            "a {nx} × {ny} grid: a surface needs at least 2 × 2 points"
        )));
    }
    let points = nx
        .checked_mul(ny)
        .filter(|p| p.checked_mul(width).is_some())
        .ok_or_else(|| f.error(format!("{nx} × {ny} points is too many")))?;
    f.slice(
        at,
        points * width,
        &format!("{what} ({nx} × {ny} points of {width} bytes)"),
    )?;
    crate::memory::ensure_fits(f.name, points as u64 * (width as u64 + 80))?;
    Ok(points)
}
