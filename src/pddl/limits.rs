//! Limits on a whole planning run: one wall-clock deadline and one memory ceiling that
//! parsing, grounding and search all watch, so that a task whose grounding explodes
//! stops on time instead of after the search would have started.

use std::cell::Cell;
use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Which limit a run reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exceeded {
    Time,
    Memory,
    Cancelled,
}

impl fmt::Display for Exceeded {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Exceeded::Time => "time limit reached",
            Exceeded::Memory => "memory limit reached",
            Exceeded::Cancelled => "cancelled",
        })
    }
}

/// A deadline and a resident-memory ceiling shared by every phase of a run.
#[derive(Debug, Clone, Default)]
pub struct Budget {
    started: Option<Instant>,
    deadline: Option<Instant>,
    memory_limit: Option<u64>,
    cancel: Option<Arc<AtomicBool>>,
    /// Most action instances grounding may build, below its own safety cap.
    max_instances: Option<usize>,
    /// Calls to [`Budget::tick`] since the clock and memory were last read.
    ticks: Cell<u32>,
    /// Set once a limit was seen, so that every later check answers at once.
    exceeded: Cell<Option<Exceeded>>,
}

/// How many ticks pass between two reads of the clock; memory is read every
/// `MEMORY_EVERY` clock reads (reading it costs a system call).
const TICKS_PER_CHECK: u32 = 512;
const MEMORY_EVERY: u32 = 16;

impl Budget {
    /// No limit at all.
    pub fn unlimited() -> Budget {
        Budget::default()
    }

    /// Limits counted from now: `time` of wall clock, `memory` bytes of resident memory
    /// of the whole process.
    pub fn new(time: Option<Duration>, memory: Option<u64>) -> Budget {
        let now = Instant::now();
        Budget {
            started: Some(now),
            deadline: time.map(|t| now + t),
            memory_limit: memory,
            ..Budget::default()
        }
    }

    /// Also stops when `flag` is set from another thread.
    pub fn with_cancel(mut self, flag: Option<Arc<AtomicBool>>) -> Budget {
        self.cancel = flag;
        self
    }

    /// Also caps grounding at `n` action instances (it then fails with a size error):
    /// a bound that, unlike time, does not depend on the machine.
    pub fn with_max_instances(mut self, n: usize) -> Budget {
        self.max_instances = Some(n);
        self
    }

    /// The cap on action instances set by [`Budget::with_max_instances`].
    pub(crate) fn max_instances(&self) -> Option<usize> {
        self.max_instances
    }

    /// Time left before the deadline, if there is one.
    pub fn remaining(&self) -> Option<Duration> {
        self.deadline
            .map(|d| d.saturating_duration_since(Instant::now()))
    }

    /// Time since the budget was made.
    pub fn elapsed(&self) -> Duration {
        self.started.map_or(Duration::ZERO, |s| s.elapsed())
    }

    /// The memory ceiling in bytes, if there is one.
    pub fn memory_limit(&self) -> Option<u64> {
        self.memory_limit
    }

    /// A cheap check for hot loops: reads the clock every few hundred calls and the
    /// process's memory more rarely. `Some` once a limit is reached.
    pub(crate) fn tick(&self) -> Option<Exceeded> {
        if let Some(e) = self.exceeded.get() {
            return Some(e);
        }
        let n = self.ticks.get().wrapping_add(1);
        self.ticks.set(n);
        if !n.is_multiple_of(TICKS_PER_CHECK) {
            return None;
        }
        self.check_now(n.is_multiple_of(TICKS_PER_CHECK * MEMORY_EVERY))
    }

    /// Checks every limit now (memory too).
    pub fn check(&self) -> Option<Exceeded> {
        if let Some(e) = self.exceeded.get() {
            return Some(e);
        }
        self.check_now(true)
    }

    fn check_now(&self, with_memory: bool) -> Option<Exceeded> {
        let found = if self
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
        {
            Some(Exceeded::Cancelled)
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some(Exceeded::Time)
        } else if with_memory
            && let Some(limit) = self.memory_limit
            && resident_bytes().is_some_and(|r| r >= limit)
        {
            Some(Exceeded::Memory)
        } else {
            None
        };
        if found.is_some() {
            self.exceeded.set(found);
        }
        found
    }
}

/// The process's resident memory now, where the system reports it.
pub fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unlimited_budget_never_stops() {
        let b = Budget::unlimited();
        for _ in 0..10_000 {
            assert_eq!(b.tick(), None);
        }
        assert_eq!(b.check(), None);
    }

    #[test]
    fn a_passed_deadline_is_seen_and_remembered() {
        let b = Budget::new(Some(Duration::ZERO), None);
        assert_eq!(b.check(), Some(Exceeded::Time));
        assert_eq!(b.tick(), Some(Exceeded::Time));
        assert_eq!(b.remaining(), Some(Duration::ZERO));
    }

    #[test]
    fn a_memory_ceiling_below_the_process_size_is_reached() {
        let b = Budget::new(None, Some(1));
        if resident_bytes().is_some() {
            assert_eq!(b.check(), Some(Exceeded::Memory));
        }
        let roomy = Budget::new(None, Some(u64::MAX));
        assert_eq!(roomy.check(), None);
    }

    #[test]
    fn cancelling_stops_the_run() {
        let flag = Arc::new(AtomicBool::new(false));
        let b = Budget::new(None, None).with_cancel(Some(Arc::clone(&flag)));
        assert_eq!(b.check(), None);
        flag.store(true, Ordering::Relaxed);
        assert_eq!(b.check(), Some(Exceeded::Cancelled));
    }
}
