//! Memory that input asks for, checked before it is allocated.
//!
//! An image of the largest size (32768×32768) takes 12 GiB as floats; a framebuffer of that
//! size cannot be had on every machine, and where the system over-commits, an allocation that
//! succeeds can still end in the out-of-memory killer once it is written. So a request sized
//! by input is compared with the memory the system has available (Linux: `MemAvailable` plus
//! free swap) and tried (reserved and released: untouched, that costs no pages) before the
//! work that needs it starts; a request that fails says how much memory it needs.

use crate::{Error, Result};

/// Memory the system can give this process now (Linux: `MemAvailable` + `SwapFree` of
/// /proc/meminfo); None where it is not known.
pub fn available_bytes() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let field = |name: &str| -> Option<u64> {
        let line = info.lines().find(|l| l.starts_with(name))?;
        let kib: u64 = line[name.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
        Some(kib * 1024)
    };
    Some(field("MemAvailable:")? + field("SwapFree:").unwrap_or(0))
}

/// `count × size` bytes, or None on overflow.
pub fn bytes_for(count: u64, size: u64) -> Option<u64> {
    count.checked_mul(size)
}

/// Checks that `bytes` of memory can be had for `what` (a phrase: "a 32768x32768 render"):
/// no more than the system has available, and an allocation of that size succeeds.
pub fn check_available(what: &str, bytes: u64) -> Result<()> {
    let fail = |why: String| Err(Error::msg(format!("{what} needs {} of memory: {why}", human_bytes(bytes))));
    if let Some(avail) = available_bytes()
        && bytes > avail
    {
        return fail(format!("more than this system has available ({})", human_bytes(avail)));
    }
    let Ok(n) = usize::try_from(bytes) else {
        return fail("more than this machine can address".into());
    };
    let mut probe: Vec<u8> = Vec::new();
    if probe.try_reserve_exact(n).is_err() {
        return fail("the allocation failed".into());
    }
    Ok(())
}

/// A zeroed vector of `n` elements, or an error naming `what` and the bytes it needed.
pub fn try_zeroed_vec<T: bytemuck::Zeroable>(n: usize, what: &str) -> Result<Vec<T>> {
    bytemuck::allocation::try_zeroed_vec(n).map_err(|_| {
        let bytes = (n as u64).saturating_mul(std::mem::size_of::<T>() as u64);
        Error::msg(format!("{what} needs {} of memory: the allocation failed", human_bytes(bytes)))
    })
}

/// "1.5 GiB", "12.0 MiB", "300 bytes".
pub fn human_bytes(n: u64) -> String {
    human_bytes_digits(n, 1)
}

/// `n` in the unit [`human_bytes`] picks, with `digits` decimals.
fn human_bytes_digits(n: u64, digits: usize) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if n < 1024 {
        return format!("{n} bytes");
    }
    let mut v = n as f64 / 1024.0;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    format!("{v:.digits$} {}", UNITS[unit])
}

/// `a` and `b` as [`human_bytes`] writes them, with as many decimals as it takes (up to 3) for
/// two different sizes to read differently: "1.001 GiB" beside "1.000 GiB", not "1.0 GiB"
/// twice (sizes closer than that need their bytes beside them).
pub fn human_bytes_apart(a: u64, b: u64) -> (String, String) {
    let mut digits = 1;
    loop {
        let (x, y) = (human_bytes_digits(a, digits), human_bytes_digits(b, digits));
        if x != y || a == b || digits == 3 {
            return (x, y);
        }
        digits += 1;
    }
}
