//! Seeded damage to a file's bytes, for robustness tests: every parser is fed many damaged
//! copies of the real files and must answer each with a value or an error naming the file,
//! never a panic or an abort.

/// Numbers a damaged file may hold instead of a sensible one.
const ABSURD: [&str; 12] = [
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "4294967296",
    "99999999999999999999",
    "1e-320",
    "",
    "0x1F",
];

/// Bytes that mean something to the formats read here (markup, separators, quotes, JPEG
/// markers), inserted at random.
const MEANINGFUL: &[u8] = b"<>/\"'=,;:#[]{}\n\r\t \\\0\xff\xd8\xd9\xc0";

/// A deterministic generator of damaged copies (splitmix64: no dependency, same damage on
/// every machine for the same seed).
pub struct Mutator {
    state: u64,
}

impl Mutator {
    pub fn new(seed: u64) -> Mutator {
        Mutator { state: seed }
    }

    fn next(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    /// A damaged copy of `original` (one to three damages) and what was done, for the report
    /// of a failing case.
    pub fn mutate(&mut self, original: &[u8]) -> (Vec<u8>, String) {
        let mut bytes = original.to_vec();
        let mut done = Vec::new();
        for _ in 0..1 + self.below(3) {
            let len = bytes.len();
            let at = self.below(len + 1);
            match self.below(7) {
                0 if len > 0 => {
                    let i = at.min(len - 1);
                    bytes[i] = self.next() as u8;
                    done.push(format!("byte {i} changed"));
                }
                1 => {
                    let n = (1 + self.below(64)).min(len - at);
                    bytes.drain(at..at + n);
                    done.push(format!("{n} bytes deleted at {at}"));
                }
                2 => {
                    let n = (1 + self.below(256)).min(len - at);
                    let copy = bytes[at..at + n].to_vec();
                    bytes.splice(at..at, copy);
                    done.push(format!("{n} bytes repeated at {at}"));
                }
                3 => {
                    bytes.truncate(at);
                    done.push(format!("truncated to {at} bytes"));
                }
                4 => {
                    // A number replaced by an absurd one.
                    let digits: Vec<usize> = (0..len).filter(|&i| bytes[i].is_ascii_digit()).collect();
                    if let Some(&start) = digits.get(self.below(digits.len())) {
                        let mut end = start;
                        while end < len && (bytes[end].is_ascii_digit() || matches!(bytes[end], b'.' | b'e' | b'-')) {
                            end += 1;
                        }
                        let new = ABSURD[self.below(ABSURD.len())];
                        bytes.splice(start..end, new.bytes());
                        done.push(format!("number at {start} replaced by `{new}`"));
                    }
                }
                5 => {
                    let n = 1 + self.below(8);
                    let insert: Vec<u8> = (0..n).map(|_| MEANINGFUL[self.below(MEANINGFUL.len())]).collect();
                    bytes.splice(at..at, insert);
                    done.push(format!("{n} markup bytes inserted at {at}"));
                }
                _ => {
                    let n = 1 + self.below(16);
                    let insert: Vec<u8> = (0..n).map(|_| self.next() as u8).collect();
                    bytes.splice(at..at, insert);
                    done.push(format!("{n} random bytes inserted at {at}"));
                }
            }
        }
        (bytes, done.join(", "))
    }
}

/// What [`survive`] saw: damaged copies refused with the file named, and accepted.
#[derive(Clone, Copy, Debug)]
pub struct Survival {
    pub refused: usize,
    pub accepted: usize,
}

/// Feeds `n` damaged copies of `original`, each written as `dir/<name>`, to `parse`. `Err`
/// lists every copy that panicked or whose error did not name the file (`name`), and says so
/// when no copy at all was refused (a parser that accepts anything checks nothing).
pub fn survive(
    dir: &std::path::Path,
    name: &str,
    original: &[u8],
    n: usize,
    seed: u64,
    parse: impl Fn(&std::path::Path) -> Result<(), String>,
) -> Result<Survival, String> {
    use std::panic::{AssertUnwindSafe, catch_unwind};
    let path = dir.join(name);
    let mut mutator = Mutator::new(seed);
    let mut failures = Vec::new();
    let mut seen = Survival {
        refused: 0,
        accepted: 0,
    };
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for case in 0..n {
        let (bytes, what) = mutator.mutate(original);
        if let Err(e) = std::fs::write(&path, &bytes) {
            failures.push(format!("writing {}: {e}", path.display()));
            break;
        }
        match catch_unwind(AssertUnwindSafe(|| parse(&path))) {
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                failures.push(format!("case {case} ({what}): panic: {msg}"));
            }
            Ok(Err(e)) if !e.contains(name) => {
                failures.push(format!("case {case} ({what}): error without the file: {e}"))
            }
            Ok(Err(_)) => seen.refused += 1,
            Ok(Ok(())) => seen.accepted += 1,
        }
    }
    std::panic::set_hook(hook);
    if seen.refused == 0 && failures.is_empty() {
        failures.push(format!("no damaged copy was refused ({} accepted)", seen.accepted));
    }
    if failures.is_empty() {
        Ok(seen)
    } else {
        Err(format!(
            "{name}: {} of {n} failed:\n{}",
            failures.len(),
            failures.join("\n")
        ))
    }
}

/// How many damaged copies per file a robustness test makes: `CROWDTRACK_MUTATIONS` if set
/// (the longer run docs/reliability.md gives), else `default`.
pub fn cases(default: usize) -> usize {
    std::env::var("CROWDTRACK_MUTATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_damages_the_same_way() {
        let text = b"<a x=\"12.5\">3,4,5</a>".repeat(10);
        let (a, what_a) = Mutator::new(7).mutate(&text);
        let (b, what_b) = Mutator::new(7).mutate(&text);
        assert_eq!((a.clone(), what_a), (b, what_b));
        let mut m = Mutator::new(8);
        let changed = (0..50).filter(|_| m.mutate(&text).0 != text).count();
        assert!(changed > 40, "{changed} of 50 copies damaged");
        // What survive() catches: panics, errors without the file, and parsers refusing nothing.
        let dir = std::env::temp_dir().join(format!("ct-mutate-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let refuse = |p: &std::path::Path| Err(format!("{}: bad", p.display()));
        assert!(survive(&dir, "f.txt", &text, 20, 1, refuse).is_ok());
        let e = survive(&dir, "f.txt", &text, 20, 1, |_| -> Result<(), String> {
            panic!("boom")
        })
        .unwrap_err();
        assert!(e.contains("panic: boom"), "{e}");
        let e = survive(&dir, "f.txt", &text, 20, 1, |_| Err("bad".into())).unwrap_err();
        assert!(e.contains("error without the file"), "{e}");
        let e = survive(&dir, "f.txt", &text, 20, 1, |_| Ok(())).unwrap_err();
        assert!(e.contains("no damaged copy was refused"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
        // Empty input is damaged without panicking.
        let mut m = Mutator::new(1);
        for _ in 0..100 {
            m.mutate(b"");
        }
    }
}
