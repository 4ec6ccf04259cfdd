//! Plain-text tables for the human output.

use std::fmt::Write;

/// Aligned `name  value  unit` lines under a title.
#[derive(Default)]
pub struct KeyValues {
    rows: Vec<(String, String, String)>,
}

impl KeyValues {
    /// Adds a row.
    pub fn row(&mut self, name: &str, value: impl std::fmt::Display, unit: &str) -> &mut Self {
        self.rows
            .push((name.to_string(), value.to_string(), unit.to_string()));
        self
    }

    /// Renders with a title line.
    pub fn render(&self, title: &str) -> String {
        let wn = self
            .rows
            .iter()
            .map(|r| r.0.chars().count())
            .max()
            .unwrap_or(0);
        let wv = self
            .rows
            .iter()
            .map(|r| r.1.chars().count())
            .max()
            .unwrap_or(0);
        let mut s = format!("{title}\n");
        for (n, v, u) in &self.rows {
            let line = format!("  {n:<wn$}  {v:<wv$}  {u}");
            let _ = writeln!(s, "{}", line.trim_end());
        }
        s
    }
}

/// A table with a header row; columns right-aligned.
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column names.
    pub fn new(header: &[&str]) -> Table {
        Table {
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row (as many cells as header columns).
    pub fn push(&mut self, row: Vec<String>) {
        self.rows.push(row);
    }

    /// Renders the table, indented by two spaces.
    pub fn render(&self) -> String {
        let n = self.header.len();
        let mut w = vec![0; n];
        for r in std::iter::once(&self.header).chain(self.rows.iter()) {
            for (i, c) in r.iter().enumerate().take(n) {
                w[i] = w[i].max(c.chars().count());
            }
        }
        let mut s = String::new();
        for r in std::iter::once(&self.header).chain(self.rows.iter()) {
            let cells: Vec<String> = (0..n)
                .map(|i| {
                    let c = r.get(i).map(String::as_str).unwrap_or("");
                    format!("{c:>width$}", width = w[i])
                })
                .collect();
            let _ = writeln!(s, "  {}", cells.join("  "));
        }
        s
    }
}

/// A number in a compact engineering format: fixed for moderate magnitudes, exponent
/// otherwise.
pub fn num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if !x.is_finite() {
        format!("{x}")
    } else if (1e-3..1e6).contains(&x.abs()) {
        // Six significant digits, trailing zeros dropped.
        let digits = (5 - x.abs().log10().floor() as i32).clamp(0, 8) as usize;
        let s = format!("{x:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.4e}")
    }
}

/// A complex number `re ± im i`.
pub fn complex(re: f64, im: f64) -> String {
    if im == 0.0 {
        num(re)
    } else if im > 0.0 {
        format!("{} + {}i", num(re), num(im))
    } else {
        format!("{} - {}i", num(re), num(-im))
    }
}
