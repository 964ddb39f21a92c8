//! The building blocks of the HTML reports: text escaping, a page of sections with inline
//! styles, tables, and figures whose SVG is read from a plot file and inlined.
//!
//! Everything put into a page as text goes through [`escape`]; only SVG written by the plot
//! functions (see [`svg_element`]) and this module's own markup are inserted unescaped.

use crate::telemetry::table::{Table, HTML_CLASS_COLUMNS};
use crate::telemetry::writer::{write_text, WriteError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The page's styles: readable tables, figures no wider than the page.
const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1100px;\
padding:0 1em;color:#222;line-height:1.4}\
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:1.8em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:0.6em 0;font-size:0.92em}\
th,td{border:1px solid #ccc;padding:0.25em 0.6em;text-align:left;vertical-align:top}\
th{background:#f2f2f2}td.num,th.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}\
figure.plot{margin:1em 0}figure.plot svg{max-width:100%;height:auto;display:block}\
figcaption{font-size:0.9em;color:#555}pre.table{font-size:0.85em;overflow-x:auto}.meta{color:#555}.note{background:#fff4d6;\
padding:0.4em 0.8em;border-left:4px solid #e0a800}";

/// Most rows a table is shown with as an HTML table; a longer one is shown as text.
pub const MAX_TABLE_ROWS: usize = 500;

/// The styles that right-align the columns a table names in its classes (see
/// [`Table::html`]): `.r2 td:nth-child(2)` and so on.
fn right_aligned_columns_style() -> String {
    let cells: Vec<String> = (1..=HTML_CLASS_COLUMNS)
        .map(|c| format!(".r{c} td:nth-child({c}),.r{c} th:nth-child({c})"))
        .collect();
    format!(
        "{}{{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}}",
        cells.join(",")
    )
}

/// `text` with `&`, `<`, `>`, `"` and `'` replaced by character references, safe in element
/// content and in quoted attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The `<svg>` element of an SVG document written by the plot functions: the text from its
/// `<svg` tag on, without an XML declaration or doctype before it.
///
/// # Errors
/// [`WriteError::Io`] naming the file when it cannot be read, or (as
/// [`std::io::ErrorKind::InvalidData`]) when it holds no `<svg` element.
pub fn svg_element(path: &Path) -> Result<String, WriteError> {
    let io = |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    let text = std::fs::read_to_string(path).map_err(io)?;
    let start = text.find("<svg").ok_or_else(|| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "not an SVG image: no <svg> element",
        ))
    })?;
    Ok(text[start..].trim_end().to_string())
}

/// A page being built: sections appended in order, then [`Page::finish`]ed.
#[derive(Debug, Clone)]
pub struct Page {
    title: String,
    body: String,
}

impl Page {
    /// An empty page with this title (also its first heading).
    pub fn new(title: &str) -> Self {
        let mut page = Self {
            title: title.to_string(),
            body: String::new(),
        };
        page.heading(1, title);
        page
    }

    /// A heading of `level` (1 to 6; others are clamped).
    pub fn heading(&mut self, level: u8, text: &str) -> &mut Self {
        let level = level.clamp(1, 6);
        let _ = writeln!(self.body, "<h{level}>{}</h{level}>", escape(text));
        self
    }

    /// A paragraph of plain text, with an optional class (`meta`, `note`).
    pub fn paragraph(&mut self, class: Option<&str>, text: &str) -> &mut Self {
        let class = class.map_or(String::new(), |c| format!(" class=\"{}\"", escape(c)));
        let _ = writeln!(self.body, "<p{class}>{}</p>", escape(text));
        self
    }

    /// A table: an HTML table up to [`MAX_TABLE_ROWS`] rows, past that the same cells as
    /// aligned text in one `<pre>` block (a browser lays out a text block of 10,000 lines far
    /// faster than 10,000 table rows).
    pub fn table(&mut self, table: &Table) -> &mut Self {
        if table.len() <= MAX_TABLE_ROWS {
            self.body.push_str(&table.html());
        } else {
            let _ = writeln!(
                self.body,
                "<pre class=\"table\">{}</pre>",
                escape(&table.to_string())
            );
        }
        self
    }

    /// A figure: the SVG element `svg` (from [`svg_element`]) under an escaped caption.
    pub fn figure(&mut self, caption: &str, svg: &str) -> &mut Self {
        let _ = writeln!(
            self.body,
            "<figure class=\"plot\">\n{svg}\n<figcaption>{}</figcaption>\n</figure>",
            escape(caption)
        );
        self
    }

    /// The whole document.
    pub fn finish(&self) -> String {
        let columns = right_aligned_columns_style();
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{}</title>\n<style>{STYLE}{columns}</style>\n</head>\n<body>\n{}</body>\n</html>\n",
            escape(&self.title),
            self.body
        )
    }

    /// Writes the document to `dir/name`; returns the path.
    ///
    /// # Errors
    /// [`WriteError`] naming the folder or file.
    pub fn write(&self, dir: &Path, name: &str) -> Result<PathBuf, WriteError> {
        write_text(dir, name, &self.finish())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_replaces_the_markup_characters() {
        assert_eq!(
            escape(r#"<b>"A" & 'B'</b>"#),
            "&lt;b&gt;&quot;A&quot; &amp; &#39;B&#39;&lt;/b&gt;"
        );
        assert_eq!(escape("plain ü"), "plain ü");
    }

    #[test]
    fn a_page_escapes_its_title_headings_and_captions() {
        let mut page = Page::new("run <x> & y");
        page.heading(2, "a<b")
            .paragraph(Some("meta"), "1 < 2")
            .figure("c&d", "<svg></svg>");
        let html = page.finish();
        assert!(html.starts_with("<!DOCTYPE html>\n"));
        assert!(html.contains("<title>run &lt;x&gt; &amp; y</title>"));
        assert!(html.contains("<h1>run &lt;x&gt; &amp; y</h1>"));
        assert!(html.contains("<h2>a&lt;b</h2>"));
        assert!(html.contains("<p class=\"meta\">1 &lt; 2</p>"));
        assert!(html.contains("<svg></svg>\n<figcaption>c&amp;d</figcaption>"));
        assert!(!html.contains("<x>"));
    }

    #[test]
    fn a_long_table_is_shown_as_text() {
        use crate::telemetry::table::Align;
        let mut t = Table::new(&[("n", Align::Right), ("cause", Align::Left)]);
        for k in 0..MAX_TABLE_ROWS {
            t.row([k.to_string(), "a<b".to_string()]);
        }
        let mut page = Page::new("t");
        page.table(&t);
        assert!(page.finish().contains("<td>a&lt;b</td>"));
        t.row(["last", "c&d"]);
        let mut page = Page::new("t");
        page.table(&t);
        let html = page.finish();
        assert!(!html.contains("<td>"), "{html}");
        assert!(
            html.contains("<pre class=\"table\">   n  cause\n"),
            "{html}"
        );
        assert!(html.contains("last  c&amp;d\n</pre>"), "{html}");
    }

    #[test]
    fn svg_element_drops_the_prolog_and_rejects_other_files() {
        let dir = tempfile::tempdir().unwrap();
        let svg = dir.path().join("a.svg");
        std::fs::write(&svg, "<?xml version=\"1.0\"?>\n<svg width=\"2\"></svg>\n").unwrap();
        assert_eq!(svg_element(&svg).unwrap(), "<svg width=\"2\"></svg>");
        let txt = dir.path().join("b.svg");
        std::fs::write(&txt, "hello").unwrap();
        let e = svg_element(&txt).unwrap_err().to_string();
        assert!(e.contains("b.svg") && e.contains("no <svg>"), "{e}");
        let e = svg_element(&dir.path().join("missing.svg"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.svg"), "{e}");
    }
}
