//! Recorded streams: the file format `crowdtrack run --record` writes and `--replay` reads.
//!
//! One file per stream and view, `<stream>[-<view>].ctrec`, holding the messages exactly as they
//! travelled: each message's user header and records in their own `#[repr(C)]` layout
//! (little-endian, no padding; `messages` asserts the sizes). The records' own layout rather
//! than bincode because a replayer then copies bytes straight into a loaned sample, nothing is
//! parsed per record, and every type stays one definition with no serde derives to keep in step.
//! The price is that a file is tied to the layout; the header names the format version, the
//! stream and the header and record sizes, and readers refuse anything else.
//!
//! ```text
//! file    = magic "CTREC\0\0\n" (8 bytes), version u32, stream u16, reserved u16,
//!           header_size u32, record_size u32, message*
//! message = count u32, header (header_size bytes), records (count * record_size bytes)
//! ```
//!
//! Frame numbers, flags (end of stream) and stamps are kept as sent; a replayer renumbers the
//! sequence and restamps the times.

use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

/// The first bytes of every recording file.
pub const MAGIC: [u8; 8] = *b"CTREC\0\0\n";
/// The format version this code writes and reads.
pub const VERSION: u32 = 1;
/// Bytes before the first message.
pub const FILE_HEADER_BYTES: usize = 24;
/// A message's record count beyond which a file is judged corrupt (a confidence map of a
/// 4K frame has 130,000 cells; a frame of 4K RGB 25 million bytes).
pub const MAX_RECORDS: u32 = 64 << 20;

/// Why a recording cannot be used; names the file and, where it applies, the message.
#[derive(Debug, Error)]
pub enum RecordingError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: not a crowdtrack recording (no CTREC magic)")]
    Foreign { path: PathBuf },
    #[error("{path}: recording format version {found}; this build reads version {VERSION}")]
    Version { path: PathBuf, found: u32 },
    #[error("{path}: holds stream {found} with {header}-byte headers and {record}-byte records; expected {expected}")]
    Layout {
        path: PathBuf,
        found: u16,
        header: u32,
        record: u32,
        expected: String,
    },
    #[error("{path}: truncated: message {message} (byte {offset}) needs {needed} bytes, {left} left")]
    Truncated {
        path: PathBuf,
        message: usize,
        offset: usize,
        needed: usize,
        left: usize,
    },
    #[error("{path}: message {message} (byte {offset}) claims {count} records (corrupt)")]
    Corrupt {
        path: PathBuf,
        message: usize,
        offset: usize,
        count: u32,
    },
}

/// What a recording file holds: which stream (a `StreamKind` wire value) and the sizes of its
/// header and record types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub stream: u16,
    pub header_size: u32,
    pub record_size: u32,
}

/// Writes one stream's messages to a file.
pub struct RecordingWriter {
    out: BufWriter<std::fs::File>,
    path: PathBuf,
    layout: Layout,
    /// Messages written so far.
    pub messages: u64,
}

impl RecordingWriter {
    /// Creates `path` and writes the file header.
    pub fn create(path: &Path, layout: Layout) -> Result<RecordingWriter, RecordingError> {
        let io = |source| RecordingError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut out = BufWriter::new(std::fs::File::create(path).map_err(io)?);
        let mut head = Vec::with_capacity(FILE_HEADER_BYTES);
        head.extend_from_slice(&MAGIC);
        head.extend_from_slice(&VERSION.to_le_bytes());
        head.extend_from_slice(&layout.stream.to_le_bytes());
        head.extend_from_slice(&0u16.to_le_bytes());
        head.extend_from_slice(&layout.header_size.to_le_bytes());
        head.extend_from_slice(&layout.record_size.to_le_bytes());
        out.write_all(&head).map_err(io)?;
        Ok(RecordingWriter {
            out,
            path: path.to_path_buf(),
            layout,
            messages: 0,
        })
    }

    /// Appends one message: its header's bytes and its records' bytes.
    pub fn write(&mut self, header: &[u8], records: &[u8]) -> Result<(), RecordingError> {
        debug_assert_eq!(header.len(), self.layout.header_size as usize);
        debug_assert_eq!(records.len() % self.layout.record_size.max(1) as usize, 0);
        let count = (records.len() / self.layout.record_size.max(1) as usize) as u32;
        let io = |source| RecordingError::Io {
            path: self.path.clone(),
            source,
        };
        self.out.write_all(&count.to_le_bytes()).map_err(io)?;
        self.out.write_all(header).map_err(io)?;
        self.out.write_all(records).map_err(io)?;
        self.messages += 1;
        Ok(())
    }

    /// Flushes the file.
    pub fn finish(mut self) -> Result<u64, RecordingError> {
        self.out.flush().map_err(|source| RecordingError::Io {
            path: self.path.clone(),
            source,
        })?;
        Ok(self.messages)
    }
}

/// One recorded message: byte ranges into [`Recording::bytes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MessageSpan {
    pub header: (usize, usize),
    pub records: (usize, usize),
    pub count: u32,
}

/// A whole recording file, read and checked at once.
pub struct Recording {
    pub path: PathBuf,
    pub layout: Layout,
    pub bytes: Vec<u8>,
    pub messages: Vec<MessageSpan>,
}

impl Recording {
    /// Reads `path`, which must hold `expected` (the stream and sizes a replayer will send);
    /// every message is checked to lie wholly in the file.
    pub fn open(path: &Path, expected: Layout, expected_name: &str) -> Result<Recording, RecordingError> {
        let p = || path.to_path_buf();
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .map_err(|source| RecordingError::Io { path: p(), source })?;
        if bytes.len() < FILE_HEADER_BYTES || bytes[..8] != MAGIC {
            return Err(RecordingError::Foreign { path: p() });
        }
        let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        let version = u32_at(8);
        if version != VERSION {
            return Err(RecordingError::Version {
                path: p(),
                found: version,
            });
        }
        let layout = Layout {
            stream: u16::from_le_bytes([bytes[12], bytes[13]]),
            header_size: u32_at(16),
            record_size: u32_at(20),
        };
        if layout != expected {
            return Err(RecordingError::Layout {
                path: p(),
                found: layout.stream,
                header: layout.header_size,
                record: layout.record_size,
                expected: format!(
                    "{expected_name} (stream {}, {}-byte headers, {}-byte records)",
                    expected.stream, expected.header_size, expected.record_size
                ),
            });
        }
        let (hs, rs) = (layout.header_size as usize, layout.record_size as usize);
        let mut messages = Vec::new();
        let mut at = FILE_HEADER_BYTES;
        while at < bytes.len() {
            let left = bytes.len() - at;
            let truncated = |needed| RecordingError::Truncated {
                path: p(),
                message: messages.len(),
                offset: at,
                needed,
                left,
            };
            if left < 4 + hs {
                return Err(truncated(4 + hs));
            }
            let count = u32_at(at);
            if count > MAX_RECORDS {
                return Err(RecordingError::Corrupt {
                    path: p(),
                    message: messages.len(),
                    offset: at,
                    count,
                });
            }
            let needed = 4 + hs + count as usize * rs;
            if left < needed {
                return Err(truncated(needed));
            }
            messages.push(MessageSpan {
                header: (at + 4, at + 4 + hs),
                records: (at + 4 + hs, at + needed),
                count,
            });
            at += needed;
        }
        Ok(Recording {
            path: path.to_path_buf(),
            layout,
            bytes,
            messages,
        })
    }

    /// The header bytes of message `i`.
    pub fn header(&self, i: usize) -> &[u8] {
        let (a, b) = self.messages[i].header;
        &self.bytes[a..b]
    }

    /// The record bytes of message `i`.
    pub fn records(&self, i: usize) -> &[u8] {
        let (a, b) = self.messages[i].records;
        &self.bytes[a..b]
    }
}

/// The file of `stream` (and `view`, for per-view streams) in a recording folder.
pub fn file_name(stream: &str, view: Option<&str>) -> String {
    match view {
        Some(v) => format!("{stream}-{v}.ctrec"),
        None => format!("{stream}.ctrec"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: Layout = Layout {
        stream: 2,
        header_size: 8,
        record_size: 4,
    };

    fn write(path: &Path, messages: &[(&[u8], &[u8])]) {
        let mut w = RecordingWriter::create(path, L).unwrap();
        for (h, r) in messages {
            w.write(h, r).unwrap();
        }
        assert_eq!(w.finish().unwrap(), messages.len() as u64);
    }

    #[test]
    fn messages_come_back_as_written() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.ctrec");
        write(&path, &[(&[1; 8], &[2; 12]), (&[3; 8], &[]), (&[4; 8], &[5; 4])]);
        let r = Recording::open(&path, L, "detections").unwrap();
        assert_eq!(r.messages.len(), 3);
        assert_eq!(r.header(0), &[1; 8]);
        assert_eq!(r.records(0), &[2; 12]);
        assert_eq!(r.messages[0].count, 3);
        assert_eq!(r.records(1), &[] as &[u8]);
        assert_eq!(r.header(2), &[4; 8]);
        assert_eq!(r.records(2), &[5; 4]);
    }

    #[test]
    fn truncated_foreign_and_other_layouts_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.ctrec");
        write(&path, &[(&[1; 8], &[2; 12]), (&[3; 8], &[6; 8])]);
        let full = std::fs::read(&path).unwrap();
        std::fs::write(&path, &full[..full.len() - 3]).unwrap();
        let e = Recording::open(&path, L, "detections").err().unwrap().to_string();
        assert!(e.contains("d.ctrec: truncated: message 1"), "{e}");
        std::fs::write(&path, b"frame,id,x,y\n1,2,3,4\n1,2,3,4\n").unwrap();
        let e = Recording::open(&path, L, "detections").err().unwrap().to_string();
        assert!(e.contains("not a crowdtrack recording"), "{e}");
        std::fs::write(&path, &full).unwrap();
        let other = Layout { record_size: 6, ..L };
        let e = Recording::open(&path, other, "detections").err().unwrap().to_string();
        assert!(e.contains("4-byte records; expected detections"), "{e}");
        let mut v2 = full.clone();
        v2[8] = 2;
        std::fs::write(&path, &v2).unwrap();
        let e = Recording::open(&path, L, "detections").err().unwrap().to_string();
        assert!(e.contains("version 2"), "{e}");
        let mut huge = full;
        huge[FILE_HEADER_BYTES..FILE_HEADER_BYTES + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        std::fs::write(&path, &huge).unwrap();
        let e = Recording::open(&path, L, "detections").err().unwrap().to_string();
        assert!(e.contains("corrupt"), "{e}");
    }
}
