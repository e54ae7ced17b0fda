"""The MuJoCo robot's state writer with faults of its own, for imp's network-fault tests: it
delays (--delay-ms D --jitter-ms J: each sample leaves D +- J ms after it was made, uniform),
reorders (--reorder P: a sample is held back and sent after the next one with probability P %),
duplicates (--duplicate P: a sample is written twice with probability P %) and restarts
(--restart-after S: S seconds of wall time after the first command the writer is deleted and a
new one, with a new GUID, takes over 50 ms later, as a restarted robot driver would).

RTPS filters duplicates and reorders at its own level, so these are the peer's own samples
that arrive late, twice or out of order; packet loss and partitions are the network's
(nftables in the test's network namespace).
"""

import random
import time

from cyclonedds.pub import DataWriter


def add_arguments(ap):
    ap.add_argument("--delay-ms", type=float, default=0.0)
    ap.add_argument("--jitter-ms", type=float, default=0.0)
    ap.add_argument("--reorder", type=float, default=0.0, help="percent of samples")
    ap.add_argument("--duplicate", type=float, default=0.0, help="percent of samples")
    ap.add_argument("--restart-after", type=float, help="s of wall time after the first command")
    ap.add_argument("--fault-seed", type=int, default=1)


class FaultyWriter:
    def __init__(self, dp, topic, qos, args):
        self.dp, self.topic, self.qos, self.args = dp, topic, qos, args
        self.writer = DataWriter(dp, topic, qos=qos)
        self.rng = random.Random(args.fault_seed)
        self.queue = []  # (due, seq, sample), sent in order of `due`
        self.held = None  # a sample held back to be sent after the next one
        self.seq = 0
        self.restart_at = None
        self.restarted = False
        self.counts = {"num_delayed": 0, "num_reordered": 0, "num_duplicated": 0,
                       "num_writer_restarts": 0}

    def on_first_command(self):
        if self.args.restart_after is not None and self.restart_at is None:
            self.restart_at = time.monotonic() + self.args.restart_after

    def write(self, sample):
        a = self.args
        if not (a.delay_ms or a.jitter_ms or a.reorder or a.duplicate):
            self.writer.write(sample)  # no fault of the writes: straight through
            return
        now = time.monotonic()
        delay = a.delay_ms + (self.rng.uniform(-a.jitter_ms, a.jitter_ms) if a.jitter_ms else 0.0)
        if delay > 0:
            self.counts["num_delayed"] += 1
        self.seq += 1
        self.queue.append((now + max(delay, 0.0) * 1e-3, self.seq, sample))
        self.pump()

    def _send(self, sample):
        if self.held is None and self.rng.uniform(0, 100) < self.args.reorder:
            self.held = sample
            return
        self.writer.write(sample)
        if self.rng.uniform(0, 100) < self.args.duplicate:
            self.writer.write(sample)
            self.counts["num_duplicated"] += 1
        if self.held is not None and self.held is not sample:
            self.writer.write(self.held)  # older stamp after a newer one
            self.counts["num_reordered"] += 1
            self.held = None

    def pump(self):
        now = time.monotonic()
        if self.restart_at is not None and not self.restarted and now >= self.restart_at:
            self.restarted = True
            old, self.writer = self.writer, None
            old.__del__()  # dds_delete: the writer goes away, as a stopping driver's does
            time.sleep(0.05)
            self.writer = DataWriter(self.dp, self.topic, qos=self.qos)
            self.counts["num_writer_restarts"] += 1
        self.queue.sort()
        while self.queue and self.queue[0][0] <= now:
            _, _, sample = self.queue.pop(0)
            self._send(sample)
