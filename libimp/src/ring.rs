//! The trace ring: a preallocated single-producer, single-consumer ring of trace rows that the tick fills without a lock or an allocation and that the host drains as CSV text off the real-time thread.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

/// The phase code of a row during a safe stop.
const SAFE_STOP: f64 = -1.0;

/// Rows of `2 + columns` values (t, phase code, the trace's columns), stored as `f64` bits.
pub struct TraceRing {
    width: usize,
    rows: usize,
    slots: Box<[AtomicU64]>,
    /// Rows written (by the tick) and read (by the drain) since the start; `head - tail` rows
    /// are waiting.
    head: AtomicUsize,
    tail: AtomicUsize,
    dropped: AtomicU64,
    /// Set while a drain runs: two drains at once get an error, not a torn row.
    draining: AtomicBool,
    header_sent: AtomicBool,
    header: String,
    labels: Vec<String>,
}

impl TraceRing {
    /// A ring of `rows` rows for `columns` (the trace's columns after `t` and `phase`) and the
    /// schedule's phase `labels`.
    pub fn new(rows: usize, columns: &[String], labels: Vec<String>) -> Self {
        let width = columns.len() + 2;
        let mut header = String::from("t,phase");
        for c in columns {
            header.push(',');
            push_field(&mut header, c);
        }
        header.push('\n');
        TraceRing {
            width,
            rows: rows.max(1),
            slots: (0..width * rows.max(1))
                .map(|_| AtomicU64::new(0))
                .collect(),
            head: AtomicUsize::new(0),
            tail: AtomicUsize::new(0),
            dropped: AtomicU64::new(0),
            draining: AtomicBool::new(false),
            header_sent: AtomicBool::new(false),
            header,
            labels,
        }
    }

    /// Rows lost because the ring was full when the tick wrote them.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Appends a row (the producer: one thread at a time). `phase` is a phase index, or `None`
    /// during a safe stop. Allocates nothing, takes no lock; a full ring drops the row.
    pub fn push(&self, t: f64, phase: Option<usize>, values: &[f64]) {
        let head = self.head.load(Ordering::Relaxed);
        if head - self.tail.load(Ordering::Acquire) >= self.rows {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            return;
        }
        let row = &self.slots[(head % self.rows) * self.width..][..self.width];
        row[0].store(t.to_bits(), Ordering::Relaxed);
        row[1].store(
            phase.map_or(SAFE_STOP, |p| p as f64).to_bits(),
            Ordering::Relaxed,
        );
        for (slot, v) in row[2..].iter().zip(values) {
            slot.store(v.to_bits(), Ordering::Relaxed);
        }
        self.head.store(head + 1, Ordering::Release);
    }

    /// Writes the waiting rows as CSV lines into `out` (the header line first, once), whole
    /// lines only, as many as fit in `cap` bytes. `None` when another drain is running.
    pub fn drain(&self, out: &mut Vec<u8>, cap: usize) -> Option<()> {
        if self.draining.swap(true, Ordering::Acquire) {
            return None;
        }
        if !self.header_sent.load(Ordering::Relaxed) && self.header.len() <= cap {
            out.extend_from_slice(self.header.as_bytes());
            self.header_sent.store(true, Ordering::Relaxed);
        }
        let head = self.head.load(Ordering::Acquire);
        let mut tail = self.tail.load(Ordering::Relaxed);
        let mut line = String::new();
        let mut buf = ryu::Buffer::new();
        while tail < head && self.header_sent.load(Ordering::Relaxed) {
            let row = &self.slots[(tail % self.rows) * self.width..][..self.width];
            let value = |i: usize| f64::from_bits(row[i].load(Ordering::Relaxed));
            line.clear();
            line.push_str(imp_core::runtime::trace::fmt_f64(&mut buf, value(0)));
            line.push(',');
            let code = value(1);
            let label = if code < 0.0 {
                "safe-stop"
            } else {
                self.labels.get(code as usize).map_or("", String::as_str)
            };
            push_field(&mut line, label);
            for i in 2..self.width {
                line.push(',');
                line.push_str(imp_core::runtime::trace::fmt_f64(&mut buf, value(i)));
            }
            line.push('\n');
            if out.len() + line.len() > cap {
                break;
            }
            out.extend_from_slice(line.as_bytes());
            tail += 1;
        }
        self.tail.store(tail, Ordering::Release);
        self.draining.store(false, Ordering::Release);
        Some(())
    }
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn push_field(out: &mut String, field: &str) {
    if field.contains([',', '"', '\n', '\r']) {
        out.push('"');
        out.push_str(&field.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(field);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_come_out_in_order_and_a_full_ring_drops() {
        let ring = TraceRing::new(2, &["a".into(), "b,c".into()], vec!["one".into()]);
        ring.push(0.0, Some(0), &[1.0, 2.5]);
        ring.push(0.001, None, &[f64::NAN, -1.0]);
        ring.push(0.002, Some(0), &[3.0, 4.0]);
        assert_eq!(ring.dropped(), 1);
        let mut out = Vec::new();
        ring.drain(&mut out, 1 << 16).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "t,phase,a,\"b,c\"\n0.0,one,1.0,2.5\n0.001,safe-stop,NaN,-1.0\n"
        );
        // A buffer too small for the next line takes nothing; the row waits.
        ring.push(0.003, Some(0), &[5.0, 6.0]);
        let mut small = Vec::new();
        ring.drain(&mut small, 4).unwrap();
        assert!(small.is_empty());
        ring.drain(&mut small, 100).unwrap();
        assert_eq!(String::from_utf8(small).unwrap(), "0.003,one,5.0,6.0\n");
    }
}
