//! How much memory this process may still allocate, to refuse work that would not fit
//! before allocating it: Rust aborts the whole process (and the Python interpreter with
//! it) when an allocation fails, so the stages whose sizes come from the input estimate
//! their memory and compare it with this.

/// Bytes this process may still allocate: the smaller of the address space left under
/// `RLIMIT_AS` (`ulimit -v`; the soft limit minus the current virtual size) and the
/// system's available memory plus free swap. `None` when unknown (not Linux, `/proc`
/// unreadable) or unlimited.
pub fn available_bytes() -> Option<u64> {
    let limit = address_space_left();
    let system = system_available();
    match (limit, system) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

fn address_space_left() -> Option<u64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    let soft = line["Max address space".len()..]
        .split_whitespace()
        .next()?;
    let soft: u64 = soft.parse().ok()?; // "unlimited" does not parse: no limit
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let vm_kb: u64 = kb_field(&status, "VmSize:")?;
    Some(soft.saturating_sub(vm_kb * 1024))
}

fn system_available() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let avail = kb_field(&info, "MemAvailable:")?;
    let swap = kb_field(&info, "SwapFree:").unwrap_or(0);
    Some((avail + swap) * 1024)
}

/// The value in kB of a `Name:   123 kB` line.
fn kb_field(text: &str, name: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(name))?;
    line[name.len()..].split_whitespace().next()?.parse().ok()
}

#[cfg(test)]
mod tests {
    #[test]
    fn available_memory_is_known_on_linux() {
        if cfg!(target_os = "linux") {
            let b = super::available_bytes().expect("/proc is readable");
            assert!(b > 1 << 20, "{b}");
        }
    }

    #[test]
    fn kb_fields() {
        let t = "MemTotal:  100 kB\nMemAvailable:   42 kB\n";
        assert_eq!(super::kb_field(t, "MemAvailable:"), Some(42));
        assert_eq!(super::kb_field(t, "SwapFree:"), None);
    }
}
