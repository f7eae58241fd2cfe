//! Memory the machine can give a run: refuse, before starting, what would not fit, with the
//! estimate in the message.

use crate::error::{Error, Result};

/// Bytes available: MemAvailable from /proc/meminfo, capped by `FACETVIS_MEMORY_LIMIT` (bytes,
/// for a share of a cluster node) when set.
pub fn available() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        let line = s
            .lines()
            .find(|l| l.starts_with("MemAvailable:"))?
            .to_string();
        line.split_whitespace()
            .nth(1)?
            .parse::<u64>()
            .ok()
            .map(|kb| kb * 1024)
    });
    let limit = std::env::var("FACETVIS_MEMORY_LIMIT")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok());
    match (meminfo, limit) {
        (Some(a), Some(l)) => Some(a.min(l)),
        (a, l) => a.or(l),
    }
}

/// Fails when `bytes` (an estimate for `what`) exceeds what is available.
pub fn ensure_fits(what: &str, bytes: u64) -> Result<()> {
    if let Some(avail) = available() {
        if bytes > avail {
            return Err(Error::new(
                what,
                format!(
                    "needs about {} MiB (estimated) but only {} MiB of memory is available",
                    bytes.div_ceil(1 << 20),
                    avail >> 20
                ),
            ));
        }
    }
    Ok(())
}
