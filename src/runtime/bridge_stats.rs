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

/// Running mean, spread and range of the offset between a state's arrival on this machine's
/// clock and its header stamp (in the robot's clock, which may be simulation time from 0).
/// Allocation-free.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OffsetStats {
    num: u64,
    /// Offset of the first sample, ns; the others are accumulated relative to it.
    first_ns: i64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl OffsetStats {
    /// Records `arrival_ns − stamp_ns`.
    pub fn record(&mut self, offset_ns: i64) {
        if self.num == 0 {
            self.first_ns = offset_ns;
        }
        let x = offset_ns.saturating_sub(self.first_ns) as f64;
        self.num += 1;
        let d = x - self.mean;
        self.mean += d / self.num as f64;
        self.m2 += d * (x - self.mean);
        if self.num == 1 {
            (self.min, self.max) = (x, x);
        } else {
            self.min = self.min.min(x);
            self.max = self.max.max(x);
        }
    }

    pub fn num_samples(&self) -> u64 {
        self.num
    }

    /// Mean offset, s (arrival clock minus stamp clock).
    pub fn mean_s(&self) -> Option<f64> {
        (self.num > 0).then_some((self.first_ns as f64 + self.mean) * 1e-9)
    }

    /// Standard deviation of the offset, ms: the stamps' jitter against arrival.
    pub fn jitter_ms(&self) -> Option<f64> {
        (self.num > 0).then(|| (self.m2 / self.num as f64).sqrt() * 1e-6)
    }

    /// Largest minus smallest offset, ms.
    pub fn range_ms(&self) -> Option<f64> {
        (self.num > 0).then_some((self.max - self.min) * 1e-6)
    }
}

/// Counters the bridge keeps for the run summary.
#[derive(Clone, Debug, PartialEq)]
pub struct BridgeStats {
    /// Age of each accepted state when the control loop read it: time since it arrived, on this
    /// machine's monotonic clock (header stamps do not enter).
    pub state_age: DurationHistogram,
    /// Arrival minus header stamp of each accepted state.
    pub stamp_offset: OffsetStats,
    /// States whose header stamp was older than the last accepted one's, dropped.
    pub num_states_out_of_order: u64,
    /// Joints on the wire that no arm drives (fingers, mimic joints), skipped.
    pub ignored_joints: Vec<String>,
    /// Joint values skipped, one per ignored joint per state.
    pub num_ignored_joint_values: u64,
    /// Each command topic with the joints it carries, in message order.
    pub command_topics: Vec<(String, Vec<String>)>,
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
    /// How late the loop woke after each tick's deadline on the fixed grid: the loop period's
    /// jitter (a late tick counts its whole lateness).
    pub wake_lateness: DurationHistogram,
    pub num_watchdog_trips: u64,
    /// State samples from a writer other than the one states are taken from (each refused).
    pub num_foreign_state_samples: u64,
    /// DDS Security: `enclave /imp of keystore DIR`; `None`: unsecured.
    pub security: Option<String>,
}

impl Default for BridgeStats {
    fn default() -> Self {
        BridgeStats {
            state_age: DurationHistogram::new(Duration::from_millis(200)),
            stamp_offset: OffsetStats::default(),
            num_states_out_of_order: 0,
            ignored_joints: Vec::new(),
            num_ignored_joint_values: 0,
            command_topics: Vec::new(),
            num_states_received: 0,
            num_states_superseded: 0,
            num_states_stale: 0,
            num_states_invalid: 0,
            num_commands_published: 0,
            num_publish_would_block: 0,
            num_loop_overruns: 0,
            wake_lateness: DurationHistogram::new(Duration::from_millis(50)),
            num_watchdog_trips: 0,
            num_foreign_state_samples: 0,
            security: None,
        }
    }
}

impl BridgeStats {
    /// The command topics as JSON: `[{"topic": .., "joints": [..]}, ..]`.
    pub fn command_topics_json(&self) -> serde_json::Value {
        self.command_topics
            .iter()
            .map(|(topic, joints)| serde_json::json!({ "topic": topic, "joints": joints }))
            .collect()
    }

    /// The summary as JSON (durations in milliseconds, `null` when there were no states).
    pub fn summary_json(&self) -> serde_json::Value {
        let ms = |d: Option<Duration>| d.map(|d| d.as_secs_f64() * 1e3);
        serde_json::json!({
            "state_age_median_ms": ms(self.state_age.median()),
            "state_age_p99_ms": ms(self.state_age.p99()),
            "stamp_offset_s": self.stamp_offset.mean_s(),
            "stamp_jitter_ms": self.stamp_offset.jitter_ms(),
            "stamp_offset_range_ms": self.stamp_offset.range_ms(),
            "num_states_received": self.num_states_received,
            "num_states_superseded": self.num_states_superseded,
            "num_states_out_of_order": self.num_states_out_of_order,
            "ignored_joints": self.ignored_joints,
            "num_ignored_joint_values": self.num_ignored_joint_values,
            "command_topics": self.command_topics_json(),
            "num_states_stale": self.num_states_stale,
            "num_states_invalid": self.num_states_invalid,
            "num_commands_published": self.num_commands_published,
            "num_publish_would_block": self.num_publish_would_block,
            "num_loop_overruns": self.num_loop_overruns,
            "wake_late_p50_ms": ms(self.wake_lateness.median()),
            "wake_late_p99_ms": ms(self.wake_lateness.p99()),
            "wake_late_max_ms": ms(self.wake_lateness.max()),
            "num_watchdog_trips": self.num_watchdog_trips,
            "num_foreign_state_samples": self.num_foreign_state_samples,
            "security": self.security,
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
                "states: {} received, {} superseded in bursts, {} out of order, {} stale, {} invalid",
                self.num_states_received,
                self.num_states_superseded,
                self.num_states_out_of_order,
                self.num_states_stale,
                self.num_states_invalid
            ),
            format!(
                "header stamps: offset {} s from arrival, jitter {} ms",
                self.stamp_offset
                    .mean_s()
                    .map_or_else(|| "n/a".into(), |s| format!("{s:.6}")),
                self.stamp_offset
                    .jitter_ms()
                    .map_or_else(|| "n/a".into(), |s| format!("{s:.3}"))
            ),
            format!(
                "ignored joints on the wire: {} ({} values)",
                if self.ignored_joints.is_empty() {
                    "none".to_string()
                } else {
                    self.ignored_joints.join(", ")
                },
                self.num_ignored_joint_values
            ),
            format!(
                "commands: {} published on {}, {} refused (send window full)",
                self.num_commands_published,
                self.command_topics
                    .iter()
                    .map(|(t, j)| format!("`{t}` [{}]", j.join(", ")))
                    .collect::<Vec<_>>()
                    .join(" and "),
                self.num_publish_would_block
            ),
            format!(
                "loop overruns: {}, watchdog trips: {}; woke after the deadline by p50 {}, p99 {}, max {}",
                self.num_loop_overruns,
                self.num_watchdog_trips,
                ms(self.wake_lateness.median()),
                ms(self.wake_lateness.p99()),
                ms(self.wake_lateness.max())
            ),
            format!(
                "DDS Security: {}; states from other writers: {}",
                self.security.as_deref().unwrap_or("off"),
                self.num_foreign_state_samples
            ),
        ]
    }
}

/// The run summary's `bridge` object: the state-age median and p99 in milliseconds, loop
/// overruns, watchdog trips, and what was published where (count, topics and joint order), so
/// a run whose commands nobody consumed still shows what it sent.
impl Serialize for BridgeStats {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut s = serializer.serialize_struct("BridgeStats", 9)?;
        s.serialize_field("state_age_median_ms", &Self::ms(self.state_age.median()))?;
        s.serialize_field("state_age_p99_ms", &Self::ms(self.state_age.p99()))?;
        s.serialize_field("loop_overruns", &self.num_loop_overruns)?;
        s.serialize_field("wake_late_p50_ms", &Self::ms(self.wake_lateness.median()))?;
        s.serialize_field("wake_late_p99_ms", &Self::ms(self.wake_lateness.p99()))?;
        s.serialize_field("wake_late_max_ms", &Self::ms(self.wake_lateness.max()))?;
        s.serialize_field("watchdog_trips", &self.num_watchdog_trips)?;
        s.serialize_field("commands_published", &self.num_commands_published)?;
        s.serialize_field("command_topics", &self.command_topics_json())?;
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
    fn issue_13_stamp_offset_of_sim_time_stamps() {
        // Sim time from 0 against a wall clock at 1.7e9 s: a huge offset, a small jitter.
        let mut o = OffsetStats::default();
        assert!(o.mean_s().is_none());
        let wall0 = 1_700_000_000_000_000_000i64;
        for k in 0..1000i64 {
            let jitter = if k % 2 == 0 { 100_000 } else { -100_000 };
            o.record(wall0 + k * 1_000_000 + jitter - k * 1_000_000);
        }
        assert!((o.mean_s().unwrap() - 1.7e9).abs() < 1e-3);
        assert!(
            (o.jitter_ms().unwrap() - 0.1).abs() < 1e-6,
            "{:?}",
            o.jitter_ms()
        );
        assert!((o.range_ms().unwrap() - 0.2).abs() < 1e-9);
        let s = BridgeStats {
            stamp_offset: o,
            command_topics: vec![("/c".into(), vec!["a".into(), "b".into()])],
            num_commands_published: 7,
            ..BridgeStats::default()
        };
        let j = serde_json::to_value(&s).unwrap();
        assert_eq!(j["commands_published"], 7);
        assert_eq!(j["command_topics"][0]["joints"][1], "b");
        let lines = s.summary_lines().join("\n");
        assert!(lines.contains("7 published on `/c` [a, b]"), "{lines}");
        assert!(s.summary_json()["stamp_jitter_ms"].as_f64().is_some());
    }

    #[test]
    fn overflow_reports_largest_seen() {
        let mut h = DurationHistogram::new(Duration::from_millis(1));
        h.record(Duration::from_millis(5));
        assert_eq!(h.median(), Some(Duration::from_millis(5)));
        assert_eq!(DurationHistogram::new(Duration::from_millis(1)).p99(), None);
    }

    #[test]
    fn run_summary_form_has_nine_figures() {
        let mut s = BridgeStats::default();
        let j = serde_json::to_value(&s).unwrap();
        assert!(j["state_age_median_ms"].is_null());
        assert_eq!(j["watchdog_trips"], 0);
        s.state_age.record(Duration::from_micros(1500));
        s.num_loop_overruns = 2;
        s.wake_lateness.record(Duration::from_micros(40));
        s.wake_lateness.record(Duration::from_micros(900));
        let j = serde_json::to_value(&s).unwrap();
        assert_eq!(j.as_object().unwrap().len(), 9);
        assert!((j["state_age_median_ms"].as_f64().unwrap() - 1.5).abs() < 2e-3);
        assert_eq!(j["loop_overruns"], 2);
        assert!((j["wake_late_max_ms"].as_f64().unwrap() - 0.9).abs() < 1e-9);
        assert!(j["wake_late_p50_ms"].as_f64().unwrap() <= 0.041);
    }
}
