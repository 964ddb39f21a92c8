//! Tables of text cells: a header row, aligned columns, numbers right-aligned. Rendered as
//! plain text for the terminal ([`fmt::Display`]), as Markdown for `report.md` and as HTML
//! for `report.html`, so every report shows the same cells.

use std::fmt;

/// How a column's cells line up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Flush left (text).
    Left,
    /// Flush right (numbers).
    Right,
}

/// The right-aligned columns an HTML table names in its classes (`r1` to `r16`).
pub const HTML_CLASS_COLUMNS: usize = 16;

/// A table of text cells, rendered with [`fmt::Display`].
///
/// ```
/// use quadboat::telemetry::table::{Align, Table};
/// let mut t = Table::new(&[("figure", Align::Left), ("value", Align::Right)]);
/// t.row(["reach", "0.332"]);
/// assert_eq!(t.to_string(), "figure  value\n------  -----\nreach   0.332\n");
/// ```
#[derive(Debug, Clone)]
pub struct Table {
    headers: Vec<String>,
    align: Vec<Align>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headers and alignments.
    pub fn new(columns: &[(&str, Align)]) -> Self {
        Self {
            headers: columns.iter().map(|(h, _)| h.to_string()).collect(),
            align: columns.iter().map(|(_, a)| *a).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row; missing cells are blank and extra cells are dropped.
    pub fn row<I, S>(&mut self, cells: I) -> &mut Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let mut row: Vec<String> = cells.into_iter().map(Into::into).collect();
        row.resize(self.headers.len(), String::new());
        self.rows.push(row);
        self
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when the table has no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The table as Markdown (a pipe table, numbers right-aligned), `|` in cells escaped.
    pub fn markdown(&self) -> String {
        let cells = |row: &[String]| -> String {
            let inner: Vec<String> = row.iter().map(|c| c.replace('|', "\\|")).collect();
            format!("| {} |\n", inner.join(" | "))
        };
        let rule: Vec<String> = self
            .align
            .iter()
            .map(|a| match a {
                Align::Left => "---".to_string(),
                Align::Right => "---:".to_string(),
            })
            .collect();
        let mut out = cells(&self.headers);
        out.push_str(&format!("|{}|\n", rule.join("|")));
        for row in &self.rows {
            out.push_str(&cells(row));
        }
        out
    }

    /// The table as an HTML `<table>`, every cell escaped. Right-aligned columns are named
    /// once in the table's classes (`r2` for the second column, up to [`HTML_CLASS_COLUMNS`];
    /// the page's styles align them), not on every cell, so that a table of many rows stays
    /// small; a right-aligned column past those has the class `num` on each cell.
    pub fn html(&self) -> String {
        use crate::report::html::escape;
        let classes: Vec<String> = (0..self.headers.len())
            .filter(|c| self.align[*c] == Align::Right && *c < HTML_CLASS_COLUMNS)
            .map(|c| format!("r{}", c + 1))
            .collect();
        let cell = |tag: &str, c: usize, text: &str| -> String {
            let class = if self.align[c] == Align::Right && c >= HTML_CLASS_COLUMNS {
                " class=\"num\""
            } else {
                ""
            };
            format!("<{tag}{class}>{}</{tag}>", escape(text))
        };
        let mut out = if classes.is_empty() {
            String::from("<table>\n")
        } else {
            format!("<table class=\"{}\">\n", classes.join(" "))
        };
        out.push_str("<thead><tr>");
        for (c, h) in self.headers.iter().enumerate() {
            out.push_str(&cell("th", c, h));
        }
        out.push_str("</tr></thead>\n<tbody>\n");
        for row in &self.rows {
            out.push_str("<tr>");
            for (c, text) in row.iter().enumerate() {
                out.push_str(&cell("td", c, text));
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody>\n</table>\n");
        out
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let widths: Vec<usize> = (0..self.headers.len())
            .map(|c| {
                self.rows
                    .iter()
                    .map(|r| r[c].chars().count())
                    .chain(std::iter::once(self.headers[c].chars().count()))
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let line = |f: &mut fmt::Formatter<'_>, cells: &[String]| -> fmt::Result {
            let mut out = String::new();
            for (c, cell) in cells.iter().enumerate() {
                if c > 0 {
                    out.push_str("  ");
                }
                let pad = widths[c] - cell.chars().count();
                match self.align[c] {
                    Align::Left => {
                        out.push_str(cell);
                        out.extend(std::iter::repeat_n(' ', pad));
                    }
                    Align::Right => {
                        out.extend(std::iter::repeat_n(' ', pad));
                        out.push_str(cell);
                    }
                }
            }
            writeln!(f, "{}", out.trim_end())
        };
        line(f, &self.headers)?;
        let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
        line(f, &rule)?;
        for row in &self.rows {
            line(f, row)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_align_to_the_widest_cell() {
        let mut t = Table::new(&[("a", Align::Left), ("number", Align::Right)]);
        t.row(["long name", "1.5"]).row(["x", "-12.25"]);
        let s = t.to_string();
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], "a          number");
        assert_eq!(lines[2], "long name     1.5");
        assert_eq!(lines[3], "x          -12.25");
        assert_eq!(t.len(), 2);
    }

    #[test]
    fn markdown_and_html_hold_the_same_cells_escaped() {
        let mut t = Table::new(&[("name", Align::Left), ("n", Align::Right)]);
        t.row(["a|b <c> & \"d\"", "3"]);
        assert_eq!(
            t.markdown(),
            "| name | n |\n|---|---:|\n| a\\|b <c> & \"d\" | 3 |\n"
        );
        assert_eq!(
            t.html(),
            "<table class=\"r2\">\n<thead><tr><th>name</th><th>n</th></tr></thead>\n<tbody>\n\
             <tr><td>a|b &lt;c&gt; &amp; &quot;d&quot;</td><td>3</td></tr>\n\
             </tbody>\n</table>\n"
        );
    }

    #[test]
    fn html_marks_right_aligned_columns_past_the_classes_on_each_cell() {
        let columns: Vec<(&str, Align)> = (0..HTML_CLASS_COLUMNS + 1)
            .map(|_| ("h", Align::Right))
            .collect();
        let mut t = Table::new(&columns);
        t.row(["1"; HTML_CLASS_COLUMNS + 1]);
        let html = t.html();
        assert!(html.starts_with("<table class=\"r1 r2 r3 "), "{html}");
        assert!(html.contains(" r16\">"), "{html}");
        assert!(!html.contains("r17"), "{html}");
        assert_eq!(html.matches(" class=\"num\"").count(), 2, "{html}");
    }

    #[test]
    fn short_rows_are_padded() {
        let mut t = Table::new(&[("a", Align::Left), ("b", Align::Left)]);
        t.row(["only"]);
        assert_eq!(t.to_string().lines().nth(2), Some("only"));
    }
}
