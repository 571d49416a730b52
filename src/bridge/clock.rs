//! Clock offsets between hosts. CLOCK_MONOTONIC is per host, so a stamp taken on another host
//! must be moved into this host's clock before latencies are computed. Each bridge answers
//! queries for its clock; the other side asks a number of times (NTP's exchange, reduced to
//! one clock read per side) and keeps the exchange with the shortest round trip: the remote
//! read happened within that round trip, so half of it bounds the error of the estimate.

use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use crowdtrack_shared::messages::monotonic_ns;
use serde::Serialize;
use zenoh::Wait;

/// One exchange: this host's clock when asking and when the answer came, and the remote clock
/// read in between (nanoseconds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Exchange {
    pub asked_ns: u64,
    pub remote_ns: u64,
    pub answered_ns: u64,
}

/// How far another host's clock is from this one's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct ClockOffset {
    /// This host's clock minus the remote's: add it to a remote stamp to get a local one.
    pub offset_ns: i64,
    /// The true offset lies within this of `offset_ns` (half the best round trip).
    pub uncertainty_ns: u64,
    /// Exchanges the estimate was made from.
    pub exchanges: usize,
}

impl ClockOffset {
    /// A remote stamp in this host's clock (0, "not stamped", stays 0).
    pub fn local(self, remote_ns: u64) -> u64 {
        if remote_ns == 0 {
            0
        } else {
            (remote_ns as i64 + self.offset_ns).max(1) as u64
        }
    }
}

/// The estimate from the exchange with the shortest round trip (`None` without exchanges).
pub fn estimate(exchanges: &[Exchange]) -> Option<ClockOffset> {
    let best = exchanges
        .iter()
        .filter(|e| e.answered_ns >= e.asked_ns)
        .min_by_key(|e| e.answered_ns - e.asked_ns)?;
    let rtt = best.answered_ns - best.asked_ns;
    let midpoint = best.asked_ns as i128 + rtt as i128 / 2;
    Some(ClockOffset {
        offset_ns: (midpoint - best.remote_ns as i128) as i64,
        uncertainty_ns: rtt.div_ceil(2),
        exchanges: exchanges.len(),
    })
}

/// Answers clock queries on `key` for as long as the returned queryable lives.
pub fn serve(session: &zenoh::Session, key: &str) -> anyhow::Result<zenoh::query::Queryable<()>> {
    let reply_key = key.to_string();
    session
        .declare_queryable(key)
        .callback(move |query| {
            let _ = query
                .reply(reply_key.as_str(), monotonic_ns().to_le_bytes().to_vec())
                .wait();
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("{key}: cannot answer clock queries: {e}"))
}

/// Asks the clock on `key` `count` times (waiting up to `deadline` for it to answer at all)
/// and estimates its offset.
pub fn measure(session: &zenoh::Session, key: &str, count: usize, deadline: Instant) -> anyhow::Result<ClockOffset> {
    let mut exchanges = Vec::with_capacity(count);
    while exchanges.len() < count {
        let asked_ns = monotonic_ns();
        let replies = session
            .get(key)
            .timeout(Duration::from_millis(500))
            .wait()
            .map_err(|e| anyhow::anyhow!("{key}: cannot ask the clock: {e}"))?;
        let mut answered = false;
        while let Ok(reply) = replies.recv() {
            let answered_ns = monotonic_ns();
            if let Ok(sample) = reply.result() {
                let bytes = sample.payload().to_bytes();
                let remote_ns = u64::from_le_bytes(
                    bytes
                        .as_ref()
                        .try_into()
                        .with_context(|| format!("{key}: a clock answer of {} bytes, not 8", bytes.len()))?,
                );
                exchanges.push(Exchange {
                    asked_ns,
                    remote_ns,
                    answered_ns,
                });
                answered = true;
            }
        }
        if !answered {
            if Instant::now() > deadline {
                bail!("{key}: the other host's bridge did not answer (is its launcher running, and reachable?)");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
    Ok(estimate(&exchanges).expect("at least one exchange"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shortest_round_trip_gives_the_offset_and_bounds_it() {
        // Remote clock = local - 1_000_000; one-way delays vary; the remote reads its clock
        // somewhere inside each round trip.
        let truth = 1_000_000i64;
        let ex = |asked: u64, there: u64, back: u64| Exchange {
            asked_ns: asked,
            remote_ns: (asked + there) - truth as u64,
            answered_ns: asked + there + back,
        };
        let exchanges = [
            ex(5_000_000, 900, 4000),
            ex(6_000_000, 120, 100),
            ex(7_000_000, 3000, 50),
        ];
        let e = estimate(&exchanges).unwrap();
        assert_eq!(e.uncertainty_ns, 110);
        assert!((e.offset_ns - truth).unsigned_abs() <= e.uncertainty_ns, "{e:?}");
        assert_eq!(e.local(0), 0);
        assert_eq!(e.local(10), (10 + e.offset_ns) as u64);
        assert!(estimate(&[]).is_none());
    }
}
