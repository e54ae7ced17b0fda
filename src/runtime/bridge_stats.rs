//! Run statistics of a real-robot bridge: a fixed-size histogram of state ages (median, p99) and
//! counters. One type serves the bridge (which counts), the run summary (which serialises four
//! of its figures) and the bridge's own summary lines.

use serde::ser::{Serialize, SerializeStruct, Serializer};
use std::time::Duration;

/// A histogram of durations with 1 µs bins up to `max`, plus an overflow bin. Allocated once;
/// recording never allocates.
#[derive(Clone, Debug, PartialEq)]
pub struct DurationHistogram {
    bins: Vec<u64>,
    num_overflow: u64,
    num_samples: u64,
    max_ns: u64,
    max_seen_ns: u64,
}

impl DurationHistogram {
    const BIN_NS: u64 = 1_000;

    pub fn new(max: Duration) -> DurationHistogram {
        let max_ns = (max.as_nanos() as u64).max(Self::BIN_NS);
        DurationHistogram {
            bins: vec![0; max_ns.div_ceil(Self::BIN_NS) as usize],
            num_overflow: 0,
            num_samples: 0,
            max_ns,
            max_seen_ns: 0,
        }
    }

    pub fn record(&mut self, d: Duration) {
        let ns = d.as_nanos().min(u64::MAX as u128) as u64;
        self.num_samples += 1;
        self.max_seen_ns = self.max_seen_ns.max(ns);
        match self.bins.get_mut((ns / Self::BIN_NS) as usize) {
            Some(b) => *b += 1,
            None => self.num_overflow += 1,
        }
    }

    pub fn num_samples(&self) -> u64 {
        self.num_samples
    }

    /// The largest duration recorded.
    pub fn max(&self) -> Option<Duration> {
        (self.num_samples > 0).then(|| Duration::from_nanos(self.max_seen_ns))
    }

    /// The `q`-quantile (0..=1), to within one 1 µs bin (the bin's upper edge). Samples above
    /// the histogram's range report the largest value seen.
    pub fn quantile(&self, q: f64) -> Option<Duration> {
        if self.num_samples == 0 {
            return None;
        }
        let q = if q.is_finite() {
            q.clamp(0.0, 1.0)
        } else {
            0.5
        };
        let rank = ((q * self.num_samples as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, &c) in self.bins.iter().enumerate() {
            seen += c;
            if seen >= rank {
                let edge = (i as u64 + 1) * Self::BIN_NS;
                return Some(Duration::from_nanos(edge.min(self.max_seen_ns.max(1))));
            }
        }
        Some(Duration::from_nanos(self.max_seen_ns.max(self.max_ns)))
    }

    pub fn median(&self) -> Option<Duration> {
        self.quantile(0.5)
    }

    pub fn p99(&self) -> Option<Duration> {
        self.quantile(0.99)
    }

    pub fn clear(&mut self) {
        self.bins.iter_mut().for_each(|b| *b = 0);
        self.num_overflow = 0;
        self.num_samples = 0;
        self.max_seen_ns = 0;
    }
}

/// Counters the bridge keeps for the run summary.
#[derive(Clone, Debug, PartialEq)]
pub struct BridgeStats {
    /// Age of each accepted state when the control loop read it (now − header stamp).
    pub state_age: DurationHistogram,
    pub num_states_received: u64,
    /// States older than the newest one in the same burst, dropped unread.
    pub num_states_superseded: u64,
    /// States rejected for being older than the configured maximum age.
    pub num_states_stale: u64,
    /// States rejected as malformed (NaN, unknown joint, mismatched lengths).
    pub num_states_invalid: u64,
    pub num_commands_published: u64,
    /// Publishes refused because the reliable send window was full (never waited on).
    pub num_publish_would_block: u64,
    /// Ticks that took longer than the control period (reported by the caller).
    pub num_loop_overruns: u64,
    pub num_watchdog_trips: u64,
}

impl Default for BridgeStats {
    fn default() -> Self {
        BridgeStats {
            state_age: DurationHistogram::new(Duration::from_millis(200)),
            num_states_received: 0,
            num_states_superseded: 0,
            num_states_stale: 0,
            num_states_invalid: 0,
            num_commands_published: 0,
            num_publish_would_block: 0,
            num_loop_overruns: 0,
            num_watchdog_trips: 0,
        }
    }
}

impl BridgeStats {
    /// The summary as JSON (durations in milliseconds, `null` when there were no states).
    pub fn summary_json(&self) -> serde_json::Value {
        let ms = |d: Option<Duration>| d.map(|d| d.as_secs_f64() * 1e3);
        serde_json::json!({
            "state_age_median_ms": ms(self.state_age.median()),
            "state_age_p99_ms": ms(self.state_age.p99()),
            "num_states_received": self.num_states_received,
            "num_states_superseded": self.num_states_superseded,
            "num_states_stale": self.num_states_stale,
            "num_states_invalid": self.num_states_invalid,
            "num_commands_published": self.num_commands_published,
            "num_publish_would_block": self.num_publish_would_block,
            "num_loop_overruns": self.num_loop_overruns,
            "num_watchdog_trips": self.num_watchdog_trips,
        })
    }

    /// Milliseconds of a duration, NaN (serialised as `null`) when there is none.
    fn ms(d: Option<Duration>) -> f64 {
        d.map_or(f64::NAN, |d| d.as_secs_f64() * 1e3)
    }

    /// Lines for the run summary.
    pub fn summary_lines(&self) -> Vec<String> {
        let ms = |d: Option<Duration>| {
            d.map(|d| format!("{:.3} ms", d.as_secs_f64() * 1e3))
                .unwrap_or_else(|| "n/a".into())
        };
        vec![
            format!(
                "state age: median {}, p99 {} ({} states)",
                ms(self.state_age.median()),
                ms(self.state_age.p99()),
                self.state_age.num_samples()
            ),
            format!(
                "states: {} received, {} superseded in bursts, {} stale, {} invalid",
                self.num_states_received,
                self.num_states_superseded,
                self.num_states_stale,
                self.num_states_invalid
            ),
            format!(
                "commands: {} published, {} refused (send window full)",
                self.num_commands_published, self.num_publish_would_block
            ),
            format!(
                "loop overruns: {}, watchdog trips: {}",
                self.num_loop_overruns, self.num_watchdog_trips
            ),
        ]
    }
}

/// The run summary's `bridge` object: the state-age median and p99 in milliseconds, loop
/// overruns and watchdog trips.
impl Serialize for BridgeStats {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut s = serializer.serialize_struct("BridgeStats", 4)?;
        s.serialize_field("state_age_median_ms", &Self::ms(self.state_age.median()))?;
        s.serialize_field("state_age_p99_ms", &Self::ms(self.state_age.p99()))?;
        s.serialize_field("loop_overruns", &self.num_loop_overruns)?;
        s.serialize_field("watchdog_trips", &self.num_watchdog_trips)?;
        s.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_p99_of_known_samples() {
        let mut h = DurationHistogram::new(Duration::from_millis(10));
        for us in 1..=100u64 {
            h.record(Duration::from_micros(us) - Duration::from_nanos(500));
        }
        assert_eq!(h.median(), Some(Duration::from_micros(50)));
        assert_eq!(h.p99(), Some(Duration::from_micros(99)));
        assert_eq!(h.num_samples(), 100);
    }

    #[test]
    fn summary_reports_ages_and_counters() {
        let mut s = BridgeStats::default();
        assert!(s.summary_json()["state_age_median_ms"].is_null());
        s.state_age.record(Duration::from_micros(250));
        s.num_watchdog_trips = 1;
        s.num_loop_overruns = 4;
        let j = s.summary_json();
        assert_eq!(j["state_age_median_ms"], 0.25);
        assert_eq!(j["num_watchdog_trips"], 1);
        let lines = s.summary_lines().join("\n");
        assert!(lines.contains("median 0.250 ms"), "{lines}");
        assert!(
            lines.contains("loop overruns: 4, watchdog trips: 1"),
            "{lines}"
        );
    }

    #[test]
    fn overflow_reports_largest_seen() {
        let mut h = DurationHistogram::new(Duration::from_millis(1));
        h.record(Duration::from_millis(5));
        assert_eq!(h.median(), Some(Duration::from_millis(5)));
        assert_eq!(DurationHistogram::new(Duration::from_millis(1)).p99(), None);
    }

    #[test]
    fn run_summary_form_has_four_figures() {
        let mut s = BridgeStats::default();
        let j = serde_json::to_value(&s).unwrap();
        assert!(j["state_age_median_ms"].is_null());
        assert_eq!(j["watchdog_trips"], 0);
        s.state_age.record(Duration::from_micros(1500));
        s.num_loop_overruns = 2;
        let j = serde_json::to_value(&s).unwrap();
        assert_eq!(j.as_object().unwrap().len(), 4);
        assert!((j["state_age_median_ms"].as_f64().unwrap() - 1.5).abs() < 2e-3);
        assert_eq!(j["loop_overruns"], 2);
    }
}
