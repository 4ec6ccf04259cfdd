//! The report as a document: headings, paragraphs, tables and figures, rendered to
//! Markdown (`report.md`, figures as relative links) and to one self-contained HTML page
//! (`report.html`, figures embedded as base64 PNG, no script, no external resource).
//!
//! A figure is added with the [`WrittenFigure`] its writer returned: the page embeds the
//! PNG bytes that were written, kept in memory, so nothing is read back from disk. Table
//! CSVs are written by [`DataTable::to_csv`] through `csv::Writer`.

use crate::error::ReportError;
use crate::figures::WrittenFigure;
use base64::Engine as _;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use waverider_analysis::AnalysisError;

/// A cell: the text shown in the report and the value written to the table's CSV (full
/// precision for numbers).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    /// As shown.
    pub shown: String,
    /// As written to the CSV.
    pub raw: String,
}

impl Cell {
    /// Text, shown and written the same.
    pub fn text(t: impl Into<String>) -> Cell {
        let t = t.into();
        Cell {
            shown: t.clone(),
            raw: t,
        }
    }

    /// A number shown with `decimals` decimals and written in full (shortest round-trip
    /// form); NaN or infinite values are shown as `-` and written empty.
    pub fn num(x: f64, decimals: usize) -> Cell {
        if x.is_finite() {
            Cell {
                shown: format!("{x:.decimals$}"),
                raw: format!("{x}"),
            }
        } else {
            Cell {
                shown: "-".into(),
                raw: String::new(),
            }
        }
    }

    /// A number in scientific notation with `digits` significant digits.
    pub fn sci(x: f64, digits: usize) -> Cell {
        let mut c = Cell::num(x, 0);
        if x.is_finite() {
            c.shown = format!("{:.*e}", digits.saturating_sub(1), x);
        }
        c
    }

    /// A number with `digits` significant digits, in plain notation from 10⁻³ to 10⁶ and in
    /// scientific notation outside.
    pub fn sig(x: f64, digits: usize) -> Cell {
        let a = x.abs();
        if x != 0.0 && x.is_finite() && !(1e-3..1e6).contains(&a) {
            return Cell::sci(x, digits);
        }
        let magnitude = if a > 0.0 { a.log10().floor() as i64 } else { 0 };
        let decimals = (digits as i64 - 1 - magnitude).max(0) as usize;
        Cell::num(x, decimals)
    }

    /// An optional number (`-` when absent).
    pub fn opt(x: Option<f64>, decimals: usize) -> Cell {
        Cell::num(x.unwrap_or(f64::NAN), decimals)
    }
}

/// A table of the report; `csv` is the file (relative to the report directory) that holds
/// the same rows in full precision.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataTable {
    /// Caption, one sentence.
    pub caption: String,
    /// Column headers (with units).
    pub columns: Vec<String>,
    /// Rows, as many cells as there are columns.
    pub rows: Vec<Vec<Cell>>,
    /// The CSV of the table, relative to the report directory.
    pub csv: Option<PathBuf>,
}

impl DataTable {
    /// An empty table.
    pub fn new(caption: impl Into<String>, columns: &[&str]) -> DataTable {
        DataTable {
            caption: caption.into(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
            csv: None,
        }
    }

    /// Appends a row (a short row is padded with empty cells, a long one truncated, so
    /// that a table always renders).
    pub fn push(&mut self, mut cells: Vec<Cell>) {
        cells.resize(self.columns.len(), Cell::text(""));
        self.rows.push(cells);
    }

    /// The table as CSV through `csv::Writer` (RFC 4180 quoting where a field needs it):
    /// the header, then one record of raw values per row.
    pub fn to_csv(&self) -> Result<String, AnalysisError> {
        let header: Vec<&str> = self.columns.iter().map(String::as_str).collect();
        let rows = self
            .rows
            .iter()
            .map(|r| r.iter().map(|c| c.raw.as_str()).collect::<Vec<&str>>());
        waverider_analysis::output::csv_string(&header, rows)
    }
}

/// A figure: a PNG written by the report, relative to the report directory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureRef {
    /// The PNG file.
    pub png: PathBuf,
    /// The SVG beside it, if one was written.
    pub svg: Option<PathBuf>,
    /// Caption: what the figure shows and how to read it.
    pub caption: String,
    /// The bytes written to the PNG file, embedded in the HTML page.
    #[serde(skip)]
    pub png_bytes: Vec<u8>,
}

/// One block of the document.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Block {
    /// A section heading; `id` is its HTML anchor.
    Heading {
        /// 1 for the title, 2 for sections, 3 below.
        level: u8,
        /// The text.
        text: String,
        /// Anchor.
        id: String,
    },
    /// A paragraph of plain text.
    Paragraph(String),
    /// A table.
    Table(DataTable),
    /// A figure.
    Figure(FigureRef),
    /// Data files written for the section, relative to the report directory.
    Files(Vec<PathBuf>),
}

/// The report document.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Document {
    /// Title of the page.
    pub title: String,
    /// The blocks, in reading order.
    pub blocks: Vec<Block>,
}

impl Document {
    /// Adds a heading whose anchor is `id`.
    pub fn heading(&mut self, level: u8, id: &str, text: impl Into<String>) {
        self.blocks.push(Block::Heading {
            level,
            text: text.into(),
            id: id.into(),
        });
    }

    /// Adds a paragraph.
    pub fn paragraph(&mut self, text: impl Into<String>) {
        self.blocks.push(Block::Paragraph(text.into()));
    }

    /// Adds a table.
    pub fn table(&mut self, t: DataTable) {
        self.blocks.push(Block::Table(t));
    }

    /// Adds a figure that a figure writer wrote (its paths made relative to `root`; its
    /// PNG bytes kept for the page).
    pub fn figure(&mut self, root: &Path, written: &WrittenFigure, caption: impl Into<String>) {
        let rel = |p: &Path| p.strip_prefix(root).unwrap_or(p).to_path_buf();
        self.blocks.push(Block::Figure(FigureRef {
            png: rel(&written.png),
            svg: Some(rel(&written.svg)),
            caption: caption.into(),
            png_bytes: written.png_bytes.clone(),
        }));
    }

    /// Adds the list of data files of a section.
    pub fn files(&mut self, root: &Path, files: &[PathBuf]) {
        let rel: Vec<PathBuf> = files
            .iter()
            .map(|p| p.strip_prefix(root).unwrap_or(p).to_path_buf())
            .collect();
        if !rel.is_empty() {
            self.blocks.push(Block::Files(rel));
        }
    }

    /// Every figure of the document.
    pub fn figures(&self) -> impl Iterator<Item = &FigureRef> {
        self.blocks.iter().filter_map(|b| match b {
            Block::Figure(f) => Some(f),
            _ => None,
        })
    }

    /// Markdown (GitHub flavour): tables as pipe tables, figures as relative image links.
    pub fn to_markdown(&self) -> String {
        let mut s = format!("# {}\n\n", self.title);
        for b in &self.blocks {
            match b {
                Block::Heading { level, text, .. } => {
                    let _ = writeln!(s, "{} {}\n", "#".repeat(*level as usize), text);
                }
                Block::Paragraph(p) => {
                    let _ = writeln!(s, "{p}\n");
                }
                Block::Table(t) => {
                    let cell = |c: &str| c.replace('|', "\\|").replace('\n', " ");
                    let _ = writeln!(s, "*{}*\n", t.caption);
                    let head: Vec<String> = t.columns.iter().map(|c| cell(c)).collect();
                    let _ = writeln!(s, "| {} |", head.join(" | "));
                    let _ = writeln!(s, "|{}", "---|".repeat(t.columns.len()));
                    for r in &t.rows {
                        let row: Vec<String> = r.iter().map(|c| cell(&c.shown)).collect();
                        let _ = writeln!(s, "| {} |", row.join(" | "));
                    }
                    if let Some(csv) = &t.csv {
                        let _ = write!(s, "\nData: [{0}]({0})\n", slash(csv));
                    }
                    s.push('\n');
                }
                Block::Figure(f) => {
                    let _ = writeln!(s, "![{}]({})\n", f.caption, slash(&f.png));
                    let _ = writeln!(s, "*{}*\n", f.caption);
                }
                Block::Files(files) => {
                    let list: Vec<String> = files
                        .iter()
                        .map(|p| format!("[{0}]({0})", slash(p)))
                        .collect();
                    let _ = writeln!(s, "Files: {}\n", list.join(", "));
                }
            }
        }
        s
    }

    /// One self-contained HTML page: every figure's PNG bytes are embedded as a
    /// `data:image/png;base64` URI (standard alphabet, padded); the style sheet is inline;
    /// nothing is fetched. A figure whose bytes are not a PNG is an error naming its file.
    pub fn to_html(&self) -> Result<String, ReportError> {
        let mut s = String::new();
        let _ = write!(
            s,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
            esc(&self.title),
            esc(&self.title)
        );
        s.push_str(&self.toc_html());
        for b in &self.blocks {
            match b {
                Block::Heading { level, text, id } => {
                    let l = (*level).clamp(2, 6);
                    let _ = writeln!(s, "<h{l} id=\"{}\">{}</h{l}>", esc(id), esc(text));
                }
                Block::Paragraph(p) => {
                    let _ = writeln!(s, "<p>{}</p>", esc(p));
                }
                Block::Table(t) => {
                    let _ = write!(s, "<table>\n<caption>{}", esc(&t.caption));
                    if let Some(csv) = &t.csv {
                        let _ = write!(s, " (data: <code>{}</code>)", esc(&slash(csv)));
                    }
                    s.push_str("</caption>\n<thead><tr>");
                    for c in &t.columns {
                        let _ = write!(s, "<th>{}</th>", esc(c));
                    }
                    s.push_str("</tr></thead>\n<tbody>\n");
                    for r in &t.rows {
                        s.push_str("<tr>");
                        for c in r {
                            // Text left-aligned, numbers right-aligned.
                            let class = if c.raw.parse::<f64>().is_ok() || c.raw.is_empty() {
                                ""
                            } else {
                                " class=\"t\""
                            };
                            let _ = write!(s, "<td{class}>{}</td>", esc(&c.shown));
                        }
                        s.push_str("</tr>\n");
                    }
                    s.push_str("</tbody>\n</table>\n");
                }
                Block::Figure(f) => {
                    let bytes = &f.png_bytes;
                    let (w, h) = png_size(bytes).ok_or_else(|| AnalysisError::InvalidInput {
                        name: format!("figure {}", f.png.display()),
                        value: bytes.len() as f64,
                        reason: "is not a PNG file (bytes shown)".into(),
                    })?;
                    let _ = writeln!(
                        s,
                        "<figure><img src=\"data:image/png;base64,{}\" width=\"{w}\" height=\"{h}\" \
                         alt=\"{}\" data-file=\"{}\"><figcaption>{}</figcaption></figure>",
                        base64::engine::general_purpose::STANDARD.encode(bytes),
                        esc(&f.caption),
                        esc(&slash(&f.png)),
                        esc(&f.caption)
                    );
                }
                Block::Files(files) => {
                    let list: Vec<String> = files
                        .iter()
                        .map(|p| format!("<code>{}</code>", esc(&slash(p))))
                        .collect();
                    let _ = writeln!(s, "<p class=\"files\">Files: {}</p>", list.join(", "));
                }
            }
        }
        s.push_str("</body>\n</html>\n");
        Ok(s)
    }

    /// Table of contents: the level-2 headings.
    fn toc_html(&self) -> String {
        let mut s = String::from("<nav><ol>\n");
        for b in &self.blocks {
            if let Block::Heading { level: 2, text, id } = b {
                let _ = writeln!(s, "<li><a href=\"#{}\">{}</a></li>", esc(id), esc(text));
            }
        }
        s.push_str("</ol></nav>\n");
        s
    }
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;\
line-height:1.45;color:#222}table{border-collapse:collapse;margin:1em 0;font-size:0.85em}\
caption{text-align:left;font-style:italic;padding:0.3em 0}th,td{border:1px solid #bbb;\
padding:0.2em 0.5em;text-align:right}th{background:#eee}td:first-child,th:first-child\
,td.t{text-align:left}figure{margin:1.5em 0}img{max-width:100%;height:auto;border:1px solid #ddd}\
figcaption{font-size:0.9em;color:#444}.files{font-size:0.8em;color:#555}code{font-size:0.95em}";

/// A relative path with `/` separators (links work the same on every platform).
fn slash(p: &Path) -> String {
    p.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// HTML text escaping (`&`, `<`, `>`, `"`, `'`).
pub fn esc(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            c => s.push(c),
        }
    }
    s
}

/// Width and height of a PNG from its IHDR chunk (bytes 16..24 after the 8-byte
/// signature and the chunk header), or `None` if `bytes` is not a PNG.
pub fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
    if bytes.len() < 24 || bytes[..8] != SIGNATURE || &bytes[12..16] != b"IHDR" {
        return None;
    }
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    Some((be(16), be(20)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_and_html_escape_and_list() {
        let mut d = Document {
            title: "T <1>".into(),
            ..Document::default()
        };
        d.heading(2, "a", "Section & more");
        let mut t = DataTable::new("cap", &["x", "y|z"]);
        t.push(vec![Cell::num(1.0 / 3.0, 2), Cell::text("<2>")]);
        t.push(vec![Cell::text("3")]);
        t.csv = Some(PathBuf::from("tables/t.csv"));
        d.table(t);
        let md = d.to_markdown();
        assert!(md.contains("| x | y\\|z |"), "{md}");
        assert!(md.contains("| 3 |  |"), "{md}");
        assert!(md.contains("[tables/t.csv](tables/t.csv)"), "{md}");
        assert!(md.contains("| 0.33 | <2> |"), "{md}");
        let Block::Table(t) = &d.blocks[1] else {
            panic!("a table")
        };
        assert_eq!(
            t.to_csv().unwrap(),
            format!("x,y|z\n{},<2>\n3,\n", 1.0f64 / 3.0),
            "full precision in the CSV"
        );
        let html = d.to_html().unwrap();
        assert!(html.contains("<title>T &lt;1&gt;</title>"));
        assert!(html.contains("<li><a href=\"#a\">Section &amp; more</a></li>"));
        assert!(html.contains("<td class=\"t\">&lt;2&gt;</td>"));
        assert!(!html.contains("<2>"));
    }

    #[test]
    fn significant_digits() {
        assert_eq!(Cell::sig(0.0381234, 4).shown, "0.03812");
        assert_eq!(Cell::sig(11.95651, 4).shown, "11.96");
        assert_eq!(Cell::sig(1.0e-4, 4).shown, "1.000e-4");
        assert_eq!(Cell::sig(0.0, 4).shown, "0.000");
        assert_eq!(Cell::sig(1.0e-4, 4).raw, "0.0001");
    }

    /// RFC 4180 quoting of the table CSV, as the hand-written quoting did: a field with a
    /// comma, a quote or a line break is quoted (quotes doubled), any other is not.
    #[test]
    fn table_csv_quotes_only_where_needed() {
        let mut t = DataTable::new("q", &["a,b", "plain"]);
        t.push(vec![Cell::text("say \"x\""), Cell::text("two\nlines")]);
        t.push(vec![Cell::text("ok"), Cell::num(f64::NAN, 1)]);
        assert_eq!(
            t.to_csv().unwrap(),
            "\"a,b\",plain\n\"say \"\"x\"\"\",\"two\nlines\"\nok,\n"
        );
    }

    #[test]
    fn figures_embed_the_bytes_written() {
        let dir = tempfile::tempdir().unwrap();
        // A 3×2 PNG: signature, IHDR (13 bytes of data), no further chunks needed for the
        // size read.
        let mut png = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13];
        png.extend_from_slice(b"IHDR");
        png.extend_from_slice(&3u32.to_be_bytes());
        png.extend_from_slice(&2u32.to_be_bytes());
        png.extend_from_slice(&[8, 2, 0, 0, 0]);
        let written = WrittenFigure {
            png: dir.path().join("f.png"),
            svg: dir.path().join("f.svg"),
            png_bytes: png.clone(),
        };
        let mut d = Document::default();
        d.figure(dir.path(), &written, "a figure");
        // Nothing is read from disk: there is no f.png.
        let html = d.to_html().unwrap();
        let start = html.find("base64,").unwrap() + 7;
        let end = start + html[start..].find('"').unwrap();
        assert_eq!(decode_base64(&html[start..end]), png);
        assert!(html.contains("width=\"3\" height=\"2\""));
        assert!(html.contains("data-file=\"f.png\""));
        // Not a PNG: a clear error, not a broken page.
        let mut bad = d.clone();
        if let Block::Figure(f) = &mut bad.blocks[0] {
            f.png_bytes = b"GIF89a".to_vec();
        }
        let e = bad.to_html().unwrap_err();
        assert!(e.to_string().contains("f.png"), "{e}");
    }

    fn decode_base64(text: &str) -> Vec<u8> {
        base64::engine::general_purpose::STANDARD
            .decode(text)
            .expect("valid padded base64")
    }

    /// The RFC 4648 §10 test vectors: the page's encoding gives the RFC's text, and that
    /// text decodes to the RFC's bytes.
    #[test]
    fn the_page_encoding_is_rfc4648_base64() {
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(
                base64::engine::general_purpose::STANDARD.encode(plain),
                coded
            );
            assert_eq!(decode_base64(coded), plain.as_bytes());
        }
    }
}
