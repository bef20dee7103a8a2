//! Time as the application sees it. The console uses the system clock; tests and the
//! headless runner may use a clock they move by hand, so nothing in the core sleeps.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// A source of monotonic time, in seconds since the clock started.
pub trait Clock: Send + Sync {
    /// Seconds elapsed since the clock's start.
    fn now(&self) -> f64;
}

/// The machine's monotonic clock.
#[derive(Debug, Clone)]
pub struct SystemClock {
    start: Instant,
}

impl SystemClock {
    /// A clock that reads 0 now.
    pub fn new() -> Self {
        SystemClock {
            start: Instant::now(),
        }
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for SystemClock {
    fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

/// A shared clock reads the same time as the clock it shares.
impl<C: Clock + ?Sized> Clock for Arc<C> {
    fn now(&self) -> f64 {
        (**self).now()
    }
}

/// The machine's clock run faster (or slower) by a constant factor: the headless
/// runner cooks minutes of simulated kitchen in seconds with it.
#[derive(Debug, Clone)]
pub struct ScaledClock {
    start: Instant,
    factor: f64,
}

impl ScaledClock {
    /// A clock that reads 0 now and runs `factor` times as fast as the wall clock
    /// (factors that are not finite and positive count as 1).
    pub fn new(factor: f64) -> Self {
        let factor = if factor.is_finite() && factor > 0.0 {
            factor
        } else {
            1.0
        };
        ScaledClock {
            start: Instant::now(),
            factor,
        }
    }

    /// How many times as fast as the wall clock it runs.
    pub fn factor(&self) -> f64 {
        self.factor
    }
}

impl Clock for ScaledClock {
    fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * self.factor
    }
}

/// A clock that only moves when told to; clones share the same time.
#[derive(Debug, Clone, Default)]
pub struct ManualClock {
    micros: Arc<AtomicU64>,
}

impl ManualClock {
    /// A clock at 0.
    pub fn new() -> Self {
        Self::default()
    }

    /// Moves the clock forward by `seconds` (negative or non-finite values are ignored).
    pub fn advance(&self, seconds: f64) {
        if seconds.is_finite() && seconds > 0.0 {
            self.micros
                .fetch_add((seconds * 1e6).round() as u64, Ordering::SeqCst);
        }
    }
}

impl Clock for ManualClock {
    fn now(&self) -> f64 {
        self.micros.load(Ordering::SeqCst) as f64 / 1e6
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manual_clock_moves_only_when_advanced_and_clones_share_it() {
        let clock = ManualClock::new();
        let other = clock.clone();
        assert_eq!(clock.now(), 0.0);
        clock.advance(1.5);
        clock.advance(-3.0);
        assert!((other.now() - 1.5).abs() < 1e-9);
    }
}
