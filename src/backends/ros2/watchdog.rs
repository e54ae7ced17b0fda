//! The bridge's watchdog: pure logic, stepped once per control tick, that latches a safe state
//! when no fresh joint state has arrived for too long.

use crate::control::saturation::calc_damping_hold;
use std::time::Duration;

/// How long the control loop may go without a fresh state before the watchdog trips.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WatchdogConfig {
    pub timeout: Duration,
}

impl Default for WatchdogConfig {
    /// 20 ms: twenty ticks at 1 kHz.
    fn default() -> Self {
        WatchdogConfig {
            timeout: Duration::from_millis(20),
        }
    }
}

/// What the control loop should do this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WatchdogStatus {
    /// States are fresh: command the controller's torque.
    Ok,
    /// Latched: command the safe torque until [`Watchdog::reset`].
    Safe(TripCause),
}

/// Why the watchdog tripped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TripCause {
    /// No fresh state for `silence` (at least the timeout).
    StateTimeout { silence: Duration },
    /// The caller asked for the safe state (bad message, overrun policy, user stop, …).
    Requested,
}

/// The watchdog. Times are a monotonic control-rate clock, in nanoseconds from any origin.
/// Once tripped it stays latched whatever arrives; only [`Watchdog::reset`] (a new run) clears
/// it.
#[derive(Clone, Debug)]
pub struct Watchdog {
    config: WatchdogConfig,
    last_fresh_ns: u64,
    tripped: Option<TripCause>,
    tripped_at_ns: u64,
    num_trips: u64,
}

impl Watchdog {
    /// A watchdog armed at `now_ns`: the first fresh state must arrive within the timeout.
    pub fn new(config: WatchdogConfig, now_ns: u64) -> Watchdog {
        Watchdog {
            config,
            last_fresh_ns: now_ns,
            tripped: None,
            tripped_at_ns: 0,
            num_trips: 0,
        }
    }

    pub fn config(&self) -> WatchdogConfig {
        self.config
    }

    /// Clears the latch and re-arms at `now_ns`. Only a new run or an explicit operator reset
    /// calls this; DDS events never do. The trip count is kept.
    pub fn reset(&mut self, now_ns: u64) {
        self.last_fresh_ns = now_ns;
        self.tripped = None;
    }

    /// Steps the watchdog once per control tick. `fresh` says whether a fresh, valid state
    /// arrived since the previous tick.
    pub fn on_tick(&mut self, now_ns: u64, fresh: bool) -> WatchdogStatus {
        if let Some(cause) = self.tripped {
            return WatchdogStatus::Safe(cause);
        }
        if fresh {
            self.last_fresh_ns = now_ns.max(self.last_fresh_ns);
            return WatchdogStatus::Ok;
        }
        let silence = Duration::from_nanos(now_ns.saturating_sub(self.last_fresh_ns));
        if silence >= self.config.timeout {
            self.trip(now_ns, TripCause::StateTimeout { silence })
        } else {
            WatchdogStatus::Ok
        }
    }

    /// Latches the safe state now, for a reason other than a timeout.
    pub fn trip_now(&mut self, now_ns: u64) -> WatchdogStatus {
        match self.tripped {
            Some(cause) => WatchdogStatus::Safe(cause),
            None => self.trip(now_ns, TripCause::Requested),
        }
    }

    fn trip(&mut self, now_ns: u64, cause: TripCause) -> WatchdogStatus {
        self.tripped = Some(cause);
        self.tripped_at_ns = now_ns;
        self.num_trips += 1;
        WatchdogStatus::Safe(cause)
    }

    pub fn is_safe(&self) -> bool {
        self.tripped.is_some()
    }

    /// When the latch was set (same clock as `on_tick`), if it is set.
    pub fn tripped_at_ns(&self) -> Option<u64> {
        self.tripped.map(|_| self.tripped_at_ns)
    }

    /// The clock time of the last fresh state.
    pub fn last_fresh_ns(&self) -> u64 {
        self.last_fresh_ns
    }

    pub fn num_trips(&self) -> u64 {
        self.num_trips
    }
}

/// The torque commanded while the watchdog is latched.
#[derive(Clone, Debug, PartialEq)]
pub enum SafeMode {
    /// Zero torque on every joint.
    Zero,
    /// A damping-only hold τ = −B·q̇ with one damping coefficient per joint (N·m·s/rad).
    Damping(Vec<f64>),
}

/// Writes the safe torque for joint velocities `qd` into `out`. A non-finite velocity (or a
/// missing one) gives zero torque on that joint.
pub fn calc_safe_torque(mode: &SafeMode, qd: &[f64], out: &mut [f64]) {
    match mode {
        SafeMode::Zero => out.iter_mut().for_each(|t| *t = 0.0),
        SafeMode::Damping(b) => calc_damping_hold(b, qd, out),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    /// Runs a 1 kHz clock; states arrive every tick while `arriving(tick)` is true.
    fn run(
        wd: &mut Watchdog,
        ticks: std::ops::Range<u64>,
        arriving: impl Fn(u64) -> bool,
    ) -> Option<u64> {
        let mut first_safe = None;
        for k in ticks {
            let st = wd.on_tick(k * MS, arriving(k));
            if st != WatchdogStatus::Ok && first_safe.is_none() {
                first_safe = Some(k);
            }
        }
        first_safe
    }

    #[test]
    fn trips_within_twice_the_period_after_states_stop() {
        let mut wd = Watchdog::new(WatchdogConfig::default(), 0);
        // States at 1 kHz for 500 ms, then silence.
        let first_safe = run(&mut wd, 0..1000, |k| k < 500).expect("watchdog must trip");
        let last_state = 499;
        let delay_ms = first_safe - last_state;
        assert!(delay_ms >= 20, "tripped too early: {delay_ms} ms");
        assert!(delay_ms <= 40, "tripped too late: {delay_ms} ms");
        assert_eq!(wd.num_trips(), 1);
    }

    #[test]
    fn stays_latched_when_states_resume() {
        let mut wd = Watchdog::new(WatchdogConfig::default(), 0);
        run(&mut wd, 0..100, |k| k < 50);
        assert!(wd.is_safe());
        // States resume: still safe on every tick, and no second trip is counted.
        for k in 100..300 {
            assert!(matches!(
                wd.on_tick(k * MS, true),
                WatchdogStatus::Safe(TripCause::StateTimeout { .. })
            ));
        }
        assert_eq!(wd.num_trips(), 1);
        // Only an explicit reset clears it.
        wd.reset(300 * MS);
        assert_eq!(wd.on_tick(301 * MS, true), WatchdogStatus::Ok);
    }

    #[test]
    fn never_trips_while_states_are_fresh_and_jittery() {
        let mut wd = Watchdog::new(WatchdogConfig::default(), 0);
        // A state every 15 ms (under the 20 ms timeout).
        assert_eq!(run(&mut wd, 0..2000, |k| k % 15 == 0), None);
    }

    #[test]
    fn trips_if_no_first_state_arrives() {
        let cfg = WatchdogConfig {
            timeout: Duration::from_millis(5),
        };
        let mut wd = Watchdog::new(cfg, 0);
        assert_eq!(run(&mut wd, 0..20, |_| false), Some(5));
    }

    #[test]
    fn requested_trip_latches() {
        let mut wd = Watchdog::new(WatchdogConfig::default(), 0);
        assert_eq!(
            wd.trip_now(3 * MS),
            WatchdogStatus::Safe(TripCause::Requested)
        );
        assert_eq!(wd.tripped_at_ns(), Some(3 * MS));
        assert_eq!(
            wd.on_tick(4 * MS, true),
            WatchdogStatus::Safe(TripCause::Requested)
        );
    }

    #[test]
    fn safe_torque_is_zero_or_damping() {
        let mut out = [9.0; 3];
        calc_safe_torque(&SafeMode::Zero, &[1.0, 2.0, 3.0], &mut out);
        assert_eq!(out, [0.0; 3]);
        calc_safe_torque(
            &SafeMode::Damping(vec![2.0, 0.5, 1.0]),
            &[1.0, -2.0, f64::NAN],
            &mut out,
        );
        assert_eq!(out, [-2.0, 1.0, 0.0]);
    }
}
