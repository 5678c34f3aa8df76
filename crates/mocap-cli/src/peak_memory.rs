//! The process's peak memory, for the figure `label` prints.

/// The peak resident set size of this process so far, in megabytes (10^6 bytes): Linux's
/// `VmHWM` in `/proc/self/status`. `None` where that is not available.
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0 / 1e6)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_peak_is_at_least_what_this_process_holds() {
        let Some(before) = super::peak_rss_mb() else {
            eprintln!("SKIP: no /proc/self/status here");
            return;
        };
        // 64 MB touched: the peak cannot stay below it.
        let block = vec![1u8; 64 << 20];
        let after = super::peak_rss_mb().unwrap();
        assert!(block.iter().step_by(4096).all(|&b| b == 1));
        assert!(after >= 64.0 && after >= before, "{before} -> {after}");
    }
}
