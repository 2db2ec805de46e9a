//! Giving freed memory back, and watching what stays, for runs of days.
//!
//! A decision builds its wake pairs and batches in buffers of megabytes whose sizes follow the
//! wind. glibc's malloc serves them from the heap once the first is freed (it raises its mmap
//! threshold) and keeps the freed pages, so the resident memory of a 500-turbine controller
//! rose in steps for hours, each time the wind made a larger decision than any before.
//!
//! Memory read from outside the process lands inside or between decisions by chance; the
//! session reads it at one point of its cycle instead, right after each decision's pages are
//! handed back, and keeps the least and most of each hour ([`HourlyMemory`]).

use serde::Serialize;

/// Hands the heap's free pages back to the system; the session calls it after each decision,
/// once that decision's buffers are freed. A no-op where the allocator is not glibc's.
pub fn release_free_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns free pages; it is safe to call at any time.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// The process's memory at one instant [bytes].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Usage {
    /// Resident set size.
    pub resident: u64,
    /// Bytes malloc has handed out and not had back (live heap), where the allocator is
    /// glibc's: resident memory that grows while this does not is the allocator's, not ours.
    pub heap_in_use: Option<u64>,
}

/// The process's memory now; `None` where `/proc/self/statm` cannot be read (not Linux).
pub fn usage() -> Option<Usage> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(Usage {
        resident: pages * page_size()?,
        heap_in_use: heap_in_use(),
    })
}

fn page_size() -> Option<u64> {
    // SAFETY: sysconf only reads a system constant.
    let size = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    u64::try_from(size).ok().filter(|&s| s > 0)
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn heap_in_use() -> Option<u64> {
    // SAFETY: mallinfo2 only reads the allocator's counters.
    let info = unsafe { libc::mallinfo2() };
    // Small blocks in the arenas, and the large ones malloc maps by themselves.
    Some((info.uordblks + info.hblkhd) as u64)
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn heap_in_use() -> Option<u64> {
    None
}

/// The least and most of a quantity over an hour [MB].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

impl Range {
    fn at(value: f64) -> Self {
        Range {
            min: value,
            max: value,
        }
    }

    fn add(&mut self, value: f64) {
        self.min = self.min.min(value);
        self.max = self.max.max(value);
    }
}

/// Memory after the decisions of one hour of session time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MemoryHour {
    /// Whole hours from the first decision.
    pub hour: u64,
    pub decisions: u64,
    pub resident_mb: Range,
    pub heap_in_use_mb: Option<Range>,
}

/// Memory after each decision, an entry per hour of session time (24 a day: a node that runs
/// for a year keeps under 9,000).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HourlyMemory {
    first_ns: Option<i64>,
    pub hours: Vec<MemoryHour>,
}

const MB: f64 = 1e6;

impl HourlyMemory {
    /// Adds `usage`, read at session time `now` [ns]. A clock that went back adds to the
    /// latest hour, so hours stay in order.
    pub fn add(&mut self, now: i64, usage: Usage) {
        let first = *self.first_ns.get_or_insert(now);
        let hour = (now.saturating_sub(first).max(0) as u64) / 3_600_000_000_000;
        let resident = usage.resident as f64 / MB;
        let heap = usage.heap_in_use.map(|b| b as f64 / MB);
        match self.hours.last_mut() {
            Some(last) if hour <= last.hour => {
                last.decisions += 1;
                last.resident_mb.add(resident);
                if let (Some(range), Some(h)) = (&mut last.heap_in_use_mb, heap) {
                    range.add(h);
                }
            }
            _ => self.hours.push(MemoryHour {
                hour,
                decisions: 1,
                resident_mb: Range::at(resident),
                heap_in_use_mb: heap.map(Range::at),
            }),
        }
    }

    /// The last hour's most resident memory over the first hour's, − 1 (`None` under two
    /// hours).
    pub fn growth(&self) -> Option<f64> {
        match self.hours.as_slice() {
            [first, .., last] => Some(last.resident_mb.max / first.resident_mb.max - 1.0),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HOUR: i64 = 3_600_000_000_000;

    fn mb(resident: f64) -> Usage {
        Usage {
            resident: (resident * MB) as u64,
            heap_in_use: Some((resident * MB / 2.0) as u64),
        }
    }

    #[test]
    fn hours_keep_their_least_and_most() {
        let mut m = HourlyMemory::default();
        let t0 = 5 * HOUR;
        m.add(t0, mb(20.0));
        m.add(t0 + HOUR / 2, mb(22.0));
        assert_eq!(m.growth(), None);
        m.add(t0 + 2 * HOUR, mb(21.0));
        // The clock went back: the latest hour takes it.
        m.add(t0 + HOUR / 4, mb(24.2));
        assert_eq!(m.hours.len(), 2);
        assert_eq!((m.hours[0].hour, m.hours[0].decisions), (0, 2));
        let range = |h: &MemoryHour| (h.resident_mb.min, h.resident_mb.max);
        assert_eq!(range(&m.hours[0]), (20.0, 22.0));
        assert_eq!(m.hours[0].heap_in_use_mb.unwrap().max, 11.0);
        assert_eq!((m.hours[1].hour, m.hours[1].decisions), (2, 2));
        assert_eq!(range(&m.hours[1]), (21.0, 24.2));
        assert!((m.growth().unwrap() - 0.1).abs() < 1e-9);
    }

    #[test]
    fn this_process_is_resident_and_uses_heap() {
        if !cfg!(target_os = "linux") {
            return;
        }
        let before = usage().expect("/proc/self/statm");
        let block = vec![1u8; 256 << 20];
        let during = usage().unwrap();
        // Other tests run beside this one: half the block is margin for what they free meanwhile.
        assert!(
            during.resident >= before.resident + (128 << 20),
            "{before:?} {during:?}"
        );
        if let (Some(b), Some(d)) = (before.heap_in_use, during.heap_in_use) {
            assert!(d >= b + (128 << 20), "{b} {d}");
        }
        drop(block);
    }
}
