//! The run trace: one CSV row per recorded tick, written through a preallocated buffer and flushed often so that a fault or Ctrl-C loses nothing already recorded.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;

/// Writes `trace.csv`: a header of column names, then rows of `time, phase, values...` (with
/// parallel blocks, `time, phase, phase.BRANCH..., values...`).
pub struct TraceWriter {
    out: csv::Writer<BufWriter<File>>,
    num_values: usize,
    num_branches: usize,
    rows_since_flush: usize,
    flush_every: usize,
    num_rows: u64,
}

impl TraceWriter {
    /// Creates the file and writes the header `t,phase,<columns...>`.
    pub fn create(path: &Path, columns: &[String], flush_every: usize) -> io::Result<Self> {
        Self::create_with_branches(path, columns, &[], flush_every)
    }

    /// [`TraceWriter::create`] with a `phase.BRANCH` column after `phase` for each branch of
    /// the task's parallel blocks.
    pub fn create_with_branches(
        path: &Path,
        columns: &[String],
        branches: &[String],
        flush_every: usize,
    ) -> io::Result<Self> {
        let file = File::create(path)?;
        let mut out = csv::WriterBuilder::new()
            .flexible(false)
            .from_writer(BufWriter::with_capacity(1 << 16, file));
        let branch_cols: Vec<String> = branches.iter().map(|b| format!("phase.{b}")).collect();
        let mut header = vec!["t", "phase"];
        header.extend(branch_cols.iter().map(String::as_str));
        header.extend(columns.iter().map(String::as_str));
        out.write_record(&header).map_err(io::Error::other)?;
        out.flush()?;
        Ok(TraceWriter {
            out,
            num_values: columns.len(),
            num_branches: branches.len(),
            rows_since_flush: 0,
            flush_every: flush_every.max(1),
            num_rows: 0,
        })
    }

    pub fn num_rows(&self) -> u64 {
        self.num_rows
    }

    /// Appends one row. `values` must have one entry per column. Allocates nothing.
    pub fn write_row(&mut self, t: f64, phase: &str, values: &[f64]) -> io::Result<()> {
        self.write_row_branches(t, phase, std::iter::empty(), values)
    }

    /// Appends one row with each branch's phase label (`""` for a branch not running).
    /// Allocates nothing.
    pub fn write_row_branches<'s>(
        &mut self,
        t: f64,
        phase: &str,
        branches: impl Iterator<Item = &'s str>,
        values: &[f64],
    ) -> io::Result<()> {
        if values.len() != self.num_values {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "trace row has {} values, header has {}",
                    values.len(),
                    self.num_values
                ),
            ));
        }
        let mut buf = ryu::Buffer::new();
        self.out
            .write_field(fmt_f64(&mut buf, t))
            .map_err(io::Error::other)?;
        self.out.write_field(phase).map_err(io::Error::other)?;
        let mut n = 0;
        for b in branches.take(self.num_branches) {
            self.out.write_field(b).map_err(io::Error::other)?;
            n += 1;
        }
        for _ in n..self.num_branches {
            self.out.write_field("").map_err(io::Error::other)?;
        }
        for &v in values {
            self.out
                .write_field(fmt_f64(&mut buf, v))
                .map_err(io::Error::other)?;
        }
        self.out
            .write_record(None::<&[u8]>)
            .map_err(io::Error::other)?;
        self.num_rows += 1;
        self.rows_since_flush += 1;
        if self.rows_since_flush >= self.flush_every {
            self.flush()?;
        }
        Ok(())
    }

    /// Pushes everything written so far to the file.
    pub fn flush(&mut self) -> io::Result<()> {
        self.rows_since_flush = 0;
        // csv's flush also flushes the inner BufWriter into the file.
        self.out.flush()
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// A value as `trace.csv` writes it: ryu's shortest form, or `NaN`, `inf`, `-inf`.
pub fn fmt_f64(buf: &mut ryu::Buffer, v: f64) -> &str {
    if v.is_finite() {
        buf.format_finite(v)
    } else if v.is_nan() {
        "NaN"
    } else if v > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}

/// A trace read back from disk: column names and column-major values, for plots and tests.
#[derive(Debug, Default)]
pub struct Trace {
    pub columns: Vec<String>,
    pub t: Vec<f64>,
    pub phase: Vec<String>,
    /// The `phase.BRANCH` columns of a task with parallel blocks: each branch's name and its
    /// phase label per row (empty while the branch does not run).
    pub branches: Vec<(String, Vec<String>)>,
    pub values: Vec<Vec<f64>>,
}

impl Trace {
    pub fn read(path: &Path) -> io::Result<Trace> {
        let mut rdr = csv::Reader::from_path(path).map_err(io::Error::other)?;
        let headers = rdr.headers().map_err(io::Error::other)?.clone();
        let nb = headers
            .iter()
            .skip(2)
            .take_while(|h| h.starts_with("phase."))
            .count();
        let skip = 2 + nb;
        let columns: Vec<String> = headers.iter().skip(skip).map(str::to_string).collect();
        let mut tr = Trace {
            values: vec![Vec::new(); columns.len()],
            columns,
            branches: headers
                .iter()
                .skip(2)
                .take(nb)
                .map(|h| (h["phase.".len()..].to_string(), Vec::new()))
                .collect(),
            ..Trace::default()
        };
        for rec in rdr.records() {
            let rec = rec.map_err(io::Error::other)?;
            let num = |s: &str| -> io::Result<f64> {
                s.parse::<f64>().map_err(|e| {
                    io::Error::new(
                        io::ErrorKind::InvalidData,
                        format!("bad number `{s}` in trace: {e}"),
                    )
                })
            };
            tr.t.push(num(rec.get(0).unwrap_or(""))?);
            tr.phase.push(rec.get(1).unwrap_or("").to_string());
            for (i, (_, col)) in tr.branches.iter_mut().enumerate() {
                col.push(rec.get(i + 2).unwrap_or("").to_string());
            }
            for (i, col) in tr.values.iter_mut().enumerate() {
                col.push(num(rec.get(i + skip).unwrap_or(""))?);
            }
        }
        Ok(tr)
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .position(|c| c == name)
            .map(|i| self.values[i].as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_and_survive_without_explicit_close() {
        let dir = std::env::temp_dir().join(format!("imp-trace-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("trace.csv");
        let cols = vec!["q0".to_string(), "tau0".to_string()];
        let mut w = TraceWriter::create(&path, &cols, 1000).unwrap();
        w.write_row(0.0, "hold", &[0.5, -1.25]).unwrap();
        w.write_row(0.001, "hold", &[f64::NAN, 2.0]).unwrap();
        assert!(w.write_row(0.002, "hold", &[1.0]).is_err());
        // Forgotten writers still flush what they recorded.
        std::mem::drop(w);
        let tr = Trace::read(&path).unwrap();
        assert_eq!(tr.columns, cols);
        assert_eq!(tr.t, vec![0.0, 0.001]);
        assert_eq!(tr.column("tau0").unwrap(), &[-1.25, 2.0]);
        assert!(tr.column("q0").unwrap()[1].is_nan());
        assert_eq!(tr.phase, vec!["hold", "hold"]);
        std::fs::remove_dir_all(&dir).ok();
    }
}
