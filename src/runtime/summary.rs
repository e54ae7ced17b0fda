//! The run summary (`summary.json`): timing, phases, per-phase probe statistics and safety events.

pub use super::bridge_stats::BridgeStats;
use serde::Serialize;
use std::collections::BTreeMap;

/// Running mean, min and max of one probe in one phase. Updating allocates nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunningStats {
    pub count: u64,
    pub sum: f64,
    pub min: f64,
    pub max: f64,
}

impl Default for RunningStats {
    fn default() -> Self {
        RunningStats {
            count: 0,
            sum: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl RunningStats {
    pub fn push(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        self.count += 1;
        self.sum += v;
        self.min = self.min.min(v);
        self.max = self.max.max(v);
    }

    pub fn mean(&self) -> Option<f64> {
        (self.count > 0).then(|| self.sum / self.count as f64)
    }
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PhaseSpan {
    pub name: String,
    /// The pass (from 1) of a phase of a `repeat` block.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pass: Option<usize>,
    pub start_s: f64,
    pub end_s: f64,
    /// How the phase ended: `duration`, `condition`, `timeout`, `reaction` or `cut` (another
    /// branch ended its parallel block), absent when the run stopped during it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ended_by: Option<&'static str>,
    /// The script line of the `when` statement that ended it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reaction_line: Option<usize>,
    /// The branch of a parallel block the phase ran in.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub branch: Option<String>,
}

impl PhaseSpan {
    /// A phase that started at `start_s` and has not ended yet.
    pub fn new(name: String, start_s: f64) -> Self {
        PhaseSpan {
            name,
            pass: None,
            start_s,
            end_s: start_s,
            ended_by: None,
            reaction_line: None,
            branch: None,
        }
    }
}

/// One capture as it was taken: its name, the phase (and pass) that took it, when, and its
/// value (a number in SI, or a pose as position and quaternion `[x, y, z, w]`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CaptureRecord {
    pub name: String,
    pub phase: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pass: Option<usize>,
    pub t_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_m: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orientation_xyzw: Option<[f64; 4]>,
}

/// How the task ended: `{"status": "succeeded" | "failed", "message": ...}`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Outcome {
    pub status: &'static str,
    /// The `fail` message (`null` for a success).
    pub message: Option<String>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ProbePhaseStats {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq, Default)]
pub struct ProbeSummary {
    pub per_phase: BTreeMap<String, ProbePhaseStats>,
}

#[derive(Clone, Debug, Serialize, PartialEq, Default)]
pub struct Safety {
    pub saturation_events: u64,
    pub safe_stop: bool,
    /// Why the run stopped early, naming the element and script line where one is to blame.
    pub reason: Option<String>,
    /// What the backend's final sequence sent after the last tick (a real robot only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_stop: Option<crate::runtime::backend::FinalStop>,
}

#[derive(Clone, Debug, Serialize, PartialEq, Default)]
pub struct Summary {
    pub script: String,
    pub backend: String,
    pub seed: u64,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub ticks: u64,
    pub rate_hz: f64,
    pub phases: Vec<PhaseSpan>,
    pub probes: BTreeMap<String, ProbeSummary>,
    /// Every capture taken, in order (a capture in a repeated phase once per pass).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub captures: Vec<CaptureRecord>,
    pub safety: Safety,
    /// How the task ended; absent when the run stopped before it did (`--max-time`, a safe stop).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outcome: Option<Outcome>,
    /// The backend's warnings (`code: message`), empty when there were none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Figures only a real-robot bridge has.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bridge: Option<BridgeStats>,
    /// The `--record` MCAP file: samples written and dropped, messages, a write error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub record: Option<super::record::RecordSummary>,
    /// The `--live` server: its address, samples sent and dropped, messages, clients.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub live: Option<super::record::RecordSummary>,
    /// The script's params and the values the run used (`name`, `unit`, `default`, `value`,
    /// `set`, `bounds`, as in `imp compile --emit json`); absent when it declares none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<serde_json::Value>,
    /// Each `input`: its type and topic, values taken, first and last arrival, stale share;
    /// absent when the script declares none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub inputs: Vec<super::input_tally::InputRecord>,
}

/// A probes × phases table of running statistics, allocated once before the loop.
#[derive(Clone, Debug)]
pub struct ProbeTable {
    num_phases: usize,
    cells: Vec<RunningStats>,
}

impl ProbeTable {
    pub fn new(num_probes: usize, num_phases: usize) -> Self {
        ProbeTable {
            num_phases,
            cells: vec![RunningStats::default(); num_probes * num_phases],
        }
    }

    pub fn push(&mut self, probe: usize, phase: usize, v: f64) {
        if let Some(c) = self.cells.get_mut(probe * self.num_phases + phase) {
            c.push(v);
        }
    }

    pub fn get(&self, probe: usize, phase: usize) -> Option<&RunningStats> {
        self.cells.get(probe * self.num_phases + phase)
    }

    /// The `probes` object of the summary; phases without samples are left out.
    pub fn to_summary(
        &self,
        probe_names: &[String],
        phase_names: &[String],
    ) -> BTreeMap<String, ProbeSummary> {
        let mut out = BTreeMap::new();
        for (pi, pname) in probe_names.iter().enumerate() {
            let mut ps = ProbeSummary::default();
            for (phi, phname) in phase_names.iter().enumerate() {
                if let Some(st) = self.get(pi, phi)
                    && let Some(mean) = st.mean()
                {
                    ps.per_phase.insert(
                        phname.clone(),
                        ProbePhaseStats {
                            mean,
                            min: st.min,
                            max: st.max,
                        },
                    );
                }
            }
            out.insert(pname.clone(), ps);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probe_table_keeps_phases_apart_and_skips_non_finite() {
        let mut t = ProbeTable::new(1, 2);
        t.push(0, 0, 1.0);
        t.push(0, 0, 3.0);
        t.push(0, 1, -2.0);
        t.push(0, 1, f64::NAN);
        let s = t.to_summary(&["f".into()], &["a".into(), "b".into()]);
        let a = &s["f"].per_phase["a"];
        assert_eq!((a.mean, a.min, a.max), (2.0, 1.0, 3.0));
        let b = &s["f"].per_phase["b"];
        assert_eq!((b.mean, b.min, b.max), (-2.0, -2.0, -2.0));
    }

    #[test]
    fn summary_json_has_the_documented_fields() {
        let s = Summary {
            backend: "sim".into(),
            ..Summary::default()
        };
        let j = serde_json::to_value(&s).unwrap();
        for k in [
            "backend",
            "sim_time_s",
            "wall_time_s",
            "ticks",
            "phases",
            "probes",
            "safety",
        ] {
            assert!(j.get(k).is_some(), "missing {k}");
        }
        for k in ["saturation_events", "safe_stop", "reason"] {
            assert!(j["safety"].get(k).is_some(), "missing safety.{k}");
        }
        assert!(j.get("bridge").is_none());
    }
}
