//! A run's trace.csv as the tests read it: named columns of numbers, looked up by time.
#![allow(dead_code)]

use std::path::Path;

pub struct Trace {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Trace {
    /// Reads `path`; a cell that is not a number (the phase column) reads as NaN.
    pub fn read(path: &Path) -> Trace {
        let text = std::fs::read_to_string(path).expect("trace.csv");
        let mut lines = text.lines();
        let names = lines
            .next()
            .expect("header")
            .split(',')
            .map(String::from)
            .collect();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|x| x.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        Trace { names, rows }
    }

    pub fn col(&self, name: &str) -> usize {
        self.names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name}: {:?}", self.names))
    }

    /// The value of column `name` at the last row at or before time `t`.
    pub fn at(&self, name: &str, t: f64) -> f64 {
        let (c, tc) = (self.col(name), self.col("t"));
        self.rows
            .iter()
            .take_while(|r| r[tc] <= t + 1e-9)
            .last()
            .map_or(f64::NAN, |r| r[c])
    }
}
