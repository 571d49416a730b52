//! Holding the CPUs out of deep idle states while latency is measured or matters.
//!
//! On this kind of machine (a KVM guest with the `haltpoll` cpuidle driver and guest halt-polling
//! off) an idle core halts, and waking it costs a VM exit: 30-40 us on every message that meets
//! an idle receiver, for shared memory and sockets alike. Writing 0 to `/dev/cpu_dma_latency`
//! and keeping the file open is the kernel's PM QoS request for "no exit latency" (what rt-tests'
//! cyclictest does by default): idle cores poll instead of halting until the file is closed.

use std::fs::File;
use std::io::Write;

/// The kernel's PM QoS interface for CPU wake-up latency.
pub const CPU_DMA_LATENCY: &str = "/dev/cpu_dma_latency";

/// An open PM QoS request: idle CPUs poll instead of sleeping until this is dropped.
#[derive(Debug)]
pub struct CpuLatencyHold {
    _file: File,
}

impl CpuLatencyHold {
    /// Requests a wake-up latency of 0 us; fails (usually: permission denied, needs root) without
    /// changing anything.
    pub fn acquire() -> std::io::Result<Self> {
        let mut file = std::fs::OpenOptions::new().write(true).open(CPU_DMA_LATENCY)?;
        file.write_all(&0i32.to_ne_bytes())?;
        Ok(Self { _file: file })
    }
}

/// Acquires the hold when `wanted`, with a warning on stderr naming why it could not.
pub fn hold_if(wanted: bool) -> Option<CpuLatencyHold> {
    if !wanted {
        return None;
    }
    match CpuLatencyHold::acquire() {
        Ok(hold) => Some(hold),
        Err(err) => {
            eprintln!("warning: cannot hold {CPU_DMA_LATENCY} at 0 us ({err}); CPUs may sleep deeply between messages");
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn current_target_us() -> i32 {
        let bytes = std::fs::read(CPU_DMA_LATENCY).unwrap();
        i32::from_ne_bytes(bytes[..4].try_into().unwrap())
    }

    #[test]
    fn hold_sets_the_latency_target_to_zero_and_releases_it() {
        match CpuLatencyHold::acquire() {
            Ok(hold) => {
                assert_eq!(current_target_us(), 0);
                drop(hold);
                assert!(current_target_us() > 0, "the request must end with the hold");
            }
            // Without root the request is refused up front, and nothing changes.
            Err(err) => assert_eq!(err.kind(), std::io::ErrorKind::PermissionDenied, "{err}"),
        }
    }
}
