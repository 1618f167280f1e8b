//! Cooperative per-file time limits (`--timeout`).
//!
//! Rayon tasks cannot be killed, so long-running kernels poll a [`Deadline`] at coarse
//! intervals (per chunk of work) and return [`TimedOut`]; the pipeline turns that into a
//! `failed` entry of kind `timeout` and the batch goes on.

use std::time::{Duration, Instant};

/// A point in time after which work on a file should stop, or none.
#[derive(Clone, Copy, Debug, Default)]
pub struct Deadline(Option<Instant>);

/// Returned by work that stopped because its [`Deadline`] passed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the time limit ran out")]
pub struct TimedOut;

impl Deadline {
    /// No limit.
    pub fn none() -> Self {
        Deadline(None)
    }

    /// A limit `limit` from now (none when `limit` is `None`).
    pub fn after(limit: Option<Duration>) -> Self {
        Deadline(limit.map(|d| Instant::now() + d))
    }

    /// Whether the limit has passed.
    #[inline]
    pub fn expired(&self) -> bool {
        self.0.is_some_and(|t| Instant::now() >= t)
    }

    /// `Err(TimedOut)` when the limit has passed.
    #[inline]
    pub fn check(&self) -> Result<(), TimedOut> {
        if self.expired() {
            Err(TimedOut)
        } else {
            Ok(())
        }
    }
}
