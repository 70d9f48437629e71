//! A periodic tick for control loops that is tighter than the tokio timer (1 ms granularity):
//! sleep on the timer until shortly before the deadline, then yield until it passes. Ticks are
//! scheduled on a fixed grid (`start + k·period`); a late tick does not shift later ones, and
//! ticks more than one period late are skipped (reported by [`Tick::missed`]).

use std::time::{Duration, Instant};

/// How long before the deadline the timer sleep ends; the rest is spent yielding.
const SPIN: Duration = Duration::from_micros(1500);

/// A fixed-rate ticker.
#[derive(Debug)]
pub struct Ticker {
    start: Instant,
    period: Duration,
    next: u64,
}

/// One tick: its index on the grid, when it was due, and how many were skipped before it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// Index on the grid (0 = the first tick, due at start).
    pub index: u64,
    /// When the tick was due.
    pub due: Instant,
    /// Ticks skipped since the previous one (the loop was more than a period late).
    pub missed: u64,
}

impl Ticker {
    /// A ticker with the first tick due now.
    pub fn new(period: Duration) -> Self {
        Self { start: Instant::now(), period: period.max(Duration::from_micros(100)), next: 0 }
    }

    /// The period.
    pub fn period(&self) -> Duration {
        self.period
    }

    /// Waits for the next tick.
    pub async fn tick(&mut self) -> Tick {
        let mut missed = 0;
        // Skip ticks that are already more than one period overdue.
        loop {
            let due = self.start + self.period * self.next as u32;
            if Instant::now() > due + self.period {
                self.next += 1;
                missed += 1;
            } else {
                break;
            }
        }
        let index = self.next;
        let due = self.start + self.period * index as u32;
        self.next += 1;
        if let Some(early) = due.checked_sub(SPIN)
            && Instant::now() < early
        {
            tokio::time::sleep_until(early.into()).await;
        }
        while Instant::now() < due {
            tokio::task::yield_now().await;
        }
        Tick { index, due, missed }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn ticks_on_the_grid() {
        let mut t = Ticker::new(Duration::from_millis(4));
        let first = t.tick().await;
        for _ in 0..20 {
            let k = t.tick().await;
            assert!(Instant::now() >= k.due);
            assert_eq!(k.due.duration_since(first.due), Duration::from_millis(4) * (k.index as u32));
        }
    }
}
