//! What crosses between hosts: one Zenoh sample per message, with the records' bytes as the
//! payload and, as the attachment, the stream's header exactly as it lies in shared memory
//! (`#[repr(C)]`, no padding) followed by the bridge's own message number on that key. Key
//! expressions name the session (shared by the hosts' launchers), the producing and the reading
//! host, the stream and its view: `crowdtrack/<session>/<from>/<to>/<stream>[/<view index>]`.

use std::fmt;
use std::str::FromStr;

use anyhow::{Context, bail};
use crowdtrack_shared::messages::{Plain, bytes_of, copy_from_bytes};
use crowdtrack_shared::transport::{Stream, StreamKind};

/// One stream of a run: its kind and, for per-view streams, the view index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StreamRef {
    pub kind: StreamKind,
    pub view: Option<u16>,
}

impl fmt::Display for StreamRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.view {
            Some(v) => write!(f, "{}/{v}", self.kind.name()),
            None => f.write_str(self.kind.name()),
        }
    }
}

impl FromStr for StreamRef {
    type Err = anyhow::Error;

    /// `particles/0` (per-view streams need the view index) or `samples`.
    fn from_str(s: &str) -> anyhow::Result<StreamRef> {
        let (name, view) = match s.split_once('/') {
            Some((n, v)) => (
                n,
                Some(
                    v.parse::<u16>()
                        .with_context(|| format!("`{s}`: `{v}` is not a view index"))?,
                ),
            ),
            None => (s, None),
        };
        let Some(kind) = StreamKind::ALL
            .into_iter()
            .find(|k| k.name() == name && *k != StreamKind::Timing)
        else {
            bail!(
                "`{s}`: `{name}` is not a stream a bridge forwards (frames, detections, confidence, particles, appearance, feedback, samples, tracks)"
            );
        };
        match (kind.per_view(), view) {
            (true, None) => bail!("`{s}`: {name} is a per-view stream: write {name}/VIEW_INDEX"),
            (false, Some(_)) => bail!("`{s}`: {name} is not per view: write {name}"),
            _ => Ok(StreamRef { kind, view }),
        }
    }
}

/// A local stream the bridge sends, and the hosts that read it (each gets its own key, so the
/// bridge knows when every one of them has subscribed, and notices any one of them leaving).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Outgoing {
    pub stream: StreamRef,
    pub to: Vec<String>,
}

impl fmt::Display for Outgoing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}", self.stream, self.to.join("+"))
    }
}

impl FromStr for Outgoing {
    type Err = anyhow::Error;

    /// `STREAM@HOST[+HOST...]`, e.g. `particles/0@fusion`.
    fn from_str(s: &str) -> anyhow::Result<Outgoing> {
        let (stream, hosts) = s
            .split_once('@')
            .with_context(|| format!("`{s}`: expected STREAM@HOST[+HOST...], e.g. particles/0@fusion"))?;
        let to: Vec<String> = hosts.split('+').map(str::to_string).collect();
        for h in &to {
            check_chunk(h).with_context(|| format!("`{s}`: host"))?;
        }
        Ok(Outgoing {
            stream: stream.parse()?,
            to,
        })
    }
}

/// A stream the bridge receives from another host and publishes here: from which host, and
/// how many local subscribers must be connected before the first message is published (a
/// message published before its reader exists would be lost).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Incoming {
    pub stream: StreamRef,
    pub from: String,
    pub subscribers: usize,
}

impl fmt::Display for Incoming {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}={}", self.stream, self.from, self.subscribers)
    }
}

impl FromStr for Incoming {
    type Err = anyhow::Error;

    /// `STREAM@HOST=SUBSCRIBERS`, e.g. `particles/0@cams=1`.
    fn from_str(s: &str) -> anyhow::Result<Incoming> {
        let (stream, rest) = s
            .split_once('@')
            .with_context(|| format!("`{s}`: expected STREAM@HOST=SUBSCRIBERS, e.g. particles/0@cams=1"))?;
        let (from, n) = rest
            .split_once('=')
            .with_context(|| format!("`{s}`: expected STREAM@HOST=SUBSCRIBERS, e.g. particles/0@cams=1"))?;
        check_chunk(from).with_context(|| format!("`{s}`: host"))?;
        Ok(Incoming {
            stream: stream.parse()?,
            from: from.to_string(),
            subscribers: n
                .parse()
                .with_context(|| format!("`{s}`: `{n}` is not a number of subscribers"))?,
        })
    }
}

/// Session and host names are single key-expression chunks: letters, digits, `-`, `_`, `.`.
pub fn check_chunk(s: &str) -> anyhow::Result<()> {
    if s.is_empty()
        || !s
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
    {
        bail!("`{s}` must be letters, digits, -, _ or . (it is part of a Zenoh key expression)");
    }
    Ok(())
}

/// The key a stream produced on host `from` travels on to host `to`.
pub fn data_key(session: &str, from: &str, to: &str, stream: &StreamRef) -> String {
    format!("crowdtrack/{session}/{from}/{to}/{stream}")
}

/// The key `host`'s bridge answers clock queries on (its CLOCK_MONOTONIC, for offsets).
pub fn clock_key(session: &str, host: &str) -> String {
    format!("crowdtrack/{session}/{host}/clock")
}

/// The liveliness token a host's bridge holds while it runs.
pub fn alive_key(session: &str, host: &str) -> String {
    format!("crowdtrack/{session}/{host}/alive")
}

/// Bytes of the attachment of a message: its header, then the bridge's message number.
pub fn attachment<S: Stream>(header: &S::Header, number: u64) -> Vec<u8>
where
    S::Header: Plain,
{
    let mut out = Vec::with_capacity(std::mem::size_of::<S::Header>() + 8);
    out.extend_from_slice(bytes_of(std::slice::from_ref(header)));
    out.extend_from_slice(&number.to_le_bytes());
    out
}

/// A message as it arrived from another host, checked against the stream's layout.
pub struct Arrived<S: Stream> {
    pub header: S::Header,
    pub number: u64,
    /// Records in the payload.
    pub count: usize,
}

/// Reads a sample's attachment and checks its payload's length against the stream's record
/// size and the header's count; errors name the key.
pub fn decode<S: Stream>(key: &str, attachment: Option<&[u8]>, payload_len: usize) -> anyhow::Result<Arrived<S>>
where
    S::Header: Plain,
{
    let h = std::mem::size_of::<S::Header>();
    let Some(a) = attachment else {
        bail!("{key}: a message without its header attachment (not sent by a crowdtrack bridge)");
    };
    if a.len() != h + 8 {
        bail!(
            "{key}: header attachment of {} bytes, expected {} ({} header + 8): another version of crowdtrack?",
            a.len(),
            h + 8,
            std::any::type_name::<S::Header>()
        );
    }
    let mut header = S::Header::default();
    copy_from_bytes(std::slice::from_mut(&mut header), &a[..h]);
    let number = u64::from_le_bytes(a[h..].try_into().expect("eight bytes"));
    let record = std::mem::size_of::<S::Record>();
    let count = header_count::<S>(&header);
    if payload_len != count * record {
        bail!("{key}: payload of {payload_len} bytes, but its header says {count} records of {record} bytes");
    }
    Ok(Arrived { header, number, count })
}

fn header_count<S: Stream>(h: &S::Header) -> usize {
    use crowdtrack_shared::transport::Header;
    h.stream().count as usize
}

#[cfg(test)]
mod tests {
    use crowdtrack_shared::messages::{ParticlesHeader, StreamHeader};
    use crowdtrack_shared::transport::ParticlesStream;

    use super::*;

    #[test]
    fn stream_names_parse_and_print_back() {
        for s in ["particles/0", "feedback/2", "samples", "tracks", "frames/1"] {
            assert_eq!(s.parse::<StreamRef>().unwrap().to_string(), s);
        }
        for (bad, says) in [
            ("particles", "per-view"),
            ("samples/1", "not per view"),
            ("timing", "not a stream"),
            ("particles/x", "not a view index"),
        ] {
            let e = bad.parse::<StreamRef>().unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
        let o: Outgoing = "particles/1@fusion+other".parse().unwrap();
        assert_eq!(o.to_string(), "particles/1@fusion+other");
        assert_eq!(
            (o.stream.to_string(), o.to),
            ("particles/1".into(), vec!["fusion".into(), "other".into()])
        );
        for bad in ["particles/1", "particles/1@", "particles/1@a+", "particles@a"] {
            assert!(bad.parse::<Outgoing>().is_err(), "{bad}");
        }
        let i: Incoming = "particles/1@cams=2".parse().unwrap();
        assert_eq!(i.to_string(), "particles/1@cams=2");
        assert_eq!(
            (i.stream.to_string(), i.from.as_str(), i.subscribers),
            ("particles/1".into(), "cams", 2)
        );
        for bad in [
            "particles/1",
            "particles/1@cams",
            "particles/1@c a=1",
            "particles/1@cams=x",
        ] {
            assert!(bad.parse::<Incoming>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_header_crosses_byte_for_byte_and_bad_lengths_are_named() {
        let header = ParticlesHeader {
            stream: StreamHeader {
                run: 7,
                frame: 12,
                view: 1,
                flags: 0,
                count: 6,
                sequence: 3,
                ..StreamHeader::default()
            },
            trackers: 2,
            particles_per_tracker: 3,
        };
        let a = attachment::<ParticlesStream>(&header, 41);
        let record = std::mem::size_of::<crowdtrack_shared::messages::Particle>();
        let got = decode::<ParticlesStream>("k", Some(&a), 6 * record).unwrap();
        assert_eq!((got.header, got.number, got.count), (header, 41, 6));
        let e = decode::<ParticlesStream>("k", Some(&a), 5 * record)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("6 records"), "{e}");
        let e = decode::<ParticlesStream>("k", Some(&a[..10]), 0)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("attachment of 10 bytes"), "{e}");
        assert!(decode::<ParticlesStream>("k", None, 0).is_err());
    }
}
