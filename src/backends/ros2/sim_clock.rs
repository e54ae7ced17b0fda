//! Simulation time for the bridge: the `/clock` reader (`rosgraph_msgs/Clock`) whose newest
//! time is the run's clock, with the wall-clock limit on `/clock` itself.

use super::bridge::create_subscription;
use super::msg::Clock;
use crate::diagnostics::Diagnostic;
use ros2_client::{Node, Subscription};
use std::time::{Duration, Instant};

/// Diagnostic code when `/clock` stops (or never starts) under simulation time.
pub const CLOCK_STOPPED: &str = "imp::ros2-clock-stopped";
/// The clock topic of ROS 2's `use_sim_time`.
pub const CLOCK_TOPIC: &str = "/clock";
/// The default wall-clock limit on `/clock`'s silence.
pub const DEFAULT_CLOCK_TIMEOUT: Duration = Duration::from_millis(500);

/// How the bridge runs on simulation time.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SimClockConfig {
    pub topic: String,
    /// Longest wall-clock time without a `/clock` message before the watchdog trips.
    pub wall_timeout: Duration,
}

impl Default for SimClockConfig {
    fn default() -> Self {
        SimClockConfig {
            topic: CLOCK_TOPIC.into(),
            wall_timeout: DEFAULT_CLOCK_TIMEOUT,
        }
    }
}

/// The `/clock` reader: the newest simulation time (ns, never going back) and when on the
/// wall clock a message last arrived.
pub struct SimClock {
    config: SimClockConfig,
    reader: Subscription<Clock>,
    now_ns: Option<u64>,
    last_arrival: Instant,
    num_received: u64,
    /// Set once the wall limit was exceeded; the latch of the watchdog keeps the stop.
    stalled_for: Option<Duration>,
}

impl SimClock {
    pub fn new(node: &mut Node, config: SimClockConfig, depth: usize) -> Result<Self, Diagnostic> {
        let reader = create_subscription::<Clock>(node, &config.topic, depth)?;
        Ok(SimClock {
            config,
            reader,
            now_ns: None,
            last_arrival: Instant::now(),
            num_received: 0,
            stalled_for: None,
        })
    }

    /// Takes every `/clock` message delivered; returns whether `/clock` has now been silent
    /// for longer than the wall limit (counted from creation before the first message).
    pub fn poll(&mut self) -> bool {
        while let Ok(Some((msg, _))) = self.reader.take() {
            let t = msg.clock.to_nanos().max(0) as u64;
            self.now_ns = Some(self.now_ns.map_or(t, |n| n.max(t)));
            self.last_arrival = Instant::now();
            self.num_received += 1;
        }
        let silence = self.last_arrival.elapsed();
        if silence > self.config.wall_timeout && self.stalled_for.is_none() {
            self.stalled_for = Some(silence);
        }
        self.stalled_for.is_some()
    }

    /// The newest simulation time, ns (`None` before the first message).
    pub fn now_ns(&self) -> Option<u64> {
        self.now_ns
    }

    pub fn num_received(&self) -> u64 {
        self.num_received
    }

    /// Re-arms the wall limit (start-up, before the loop).
    pub fn rearm(&mut self) {
        self.last_arrival = Instant::now();
        self.stalled_for = None;
    }

    /// Why the run stopped, when `/clock` went silent.
    pub fn stall_diagnostic(&self) -> Option<Diagnostic> {
        let silence = self.stalled_for?;
        let message = match self.now_ns {
            None => format!(
                "no simulation time arrived on `{}` within {:.0} ms (wall clock); the robot is held in the safe state",
                self.config.topic,
                silence.as_secs_f64() * 1e3
            ),
            Some(t) => format!(
                "the simulation clock on `{}` stopped at {:.3} s: no message for {:.0} ms of wall-clock time (limit {:.0} ms); the robot is held in the safe state",
                self.config.topic,
                t as f64 * 1e-9,
                silence.as_secs_f64() * 1e3,
                self.config.wall_timeout.as_secs_f64() * 1e3
            ),
        };
        Some(Diagnostic::error(CLOCK_STOPPED, message).with_help(
            "with --use-sim-time (or `clock sim`) the simulator must publish rosgraph_msgs/Clock on /clock: check that it runs and is not paused, or raise --clock-timeout-ms for a very slow simulation",
        ))
    }
}

/// Longest wall-clock wait for a new state under simulation time before the loop ticks again
/// on the state it has (a paused simulation still lets the run see Ctrl-C).
pub const NEW_STATE_WAIT: Duration = Duration::from_millis(100);

impl super::bridge::Bridge {
    /// Under simulation time, the loop's pace: reads until a new state is accepted, the
    /// watchdog latches (a silent `/clock`, or no state for the watchdog's simulation time),
    /// or [`NEW_STATE_WAIT`] passes.
    pub fn wait_for_new_state(&mut self) -> Result<super::bridge::StateRead, Diagnostic> {
        let deadline = Instant::now() + NEW_STATE_WAIT;
        loop {
            let read = self.read_state()?;
            if read.fresh || read.watchdog_tripped() || Instant::now() >= deadline {
                return Ok(read);
            }
            std::thread::sleep(Duration::from_micros(50));
        }
    }
}
