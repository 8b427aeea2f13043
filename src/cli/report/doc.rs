//! The report as a small document model, rendered to Markdown (figures as
//! linked `.svg` files) and to self-contained HTML (figures inline, no
//! external resource of any kind).

use std::fmt::Write as _;

/// A piece of the report.
pub enum Block {
    /// A heading of level 1 to 3.
    Heading(u8, String),
    /// A paragraph of plain text.
    Paragraph(String),
    /// A table: header and rows of cells.
    Table(Vec<String>, Vec<Vec<String>>),
    /// A figure: its SVG file name (in the output directory), the SVG text,
    /// and a caption.
    Figure {
        file: String,
        svg: String,
        caption: String,
    },
}

/// Escapes text for HTML.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Escapes text for Markdown: as for HTML, which Markdown passes through
/// raw (a problem named `<script>…` ran in a viewer of `report.md`), and
/// the backslash, brackets and backquote, so that no link, image or code
/// span can form (a name `[x](javascript:…)` made a live link). Both
/// render as the characters they stand for. A line break or other control
/// character becomes a space, so that text stays on its line: a name with
/// a newline split its table row and put a heading of its own in the
/// document.
fn md(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in esc(s).chars() {
        if matches!(c, '\\' | '[' | ']' | '`') {
            out.push('\\');
        }
        out.push(if c.is_control() { ' ' } else { c });
    }
    out
}

/// Escapes a Markdown table cell.
fn cell(s: &str) -> String {
    md(s).replace('|', "\\|")
}

/// A file name as a link target: every byte but unreserved ones
/// percent-encoded (`usage_a b.svg` and `grasp_a?b.svg` broke their links).
fn link(file: &str) -> String {
    file.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

/// The Markdown rendering.
pub fn markdown(title: &str, blocks: &[Block]) -> String {
    let mut out = format!("# {}\n\n", md(title));
    for b in blocks {
        match b {
            Block::Heading(level, text) => {
                let _ = writeln!(out, "{} {}\n", "#".repeat(*level as usize + 1), md(text));
            }
            Block::Paragraph(text) => {
                let _ = writeln!(out, "{}\n", md(text));
            }
            Block::Table(header, rows) => {
                let _ = writeln!(
                    out,
                    "| {} |",
                    header
                        .iter()
                        .map(|h| cell(h))
                        .collect::<Vec<_>>()
                        .join(" | ")
                );
                let _ = writeln!(
                    out,
                    "|{}|",
                    header.iter().map(|_| "---").collect::<Vec<_>>().join("|")
                );
                for r in rows {
                    let _ = writeln!(
                        out,
                        "| {} |",
                        r.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | ")
                    );
                }
                out.push('\n');
            }
            Block::Figure { file, caption, .. } => {
                let _ = writeln!(
                    out,
                    "![{}]({})\n\n*{}*\n",
                    md(caption),
                    link(file),
                    md(caption)
                );
            }
        }
    }
    out
}

const STYLE: &str = "body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em;color:#222;line-height:1.4}\
table{border-collapse:collapse;margin:1em 0;font-size:0.9em}\
th,td{border:1px solid #ccc;padding:0.25em 0.6em;text-align:right}\
th{background:#f2f2f2}td:first-child,th:first-child{text-align:left}\
figure{margin:1.5em 0}figcaption{font-style:italic;color:#555}\
figure svg{max-width:100%;height:auto}";

/// The self-contained HTML rendering: one file, SVG figures inline, the
/// style in the page, no script, no link to anything.
pub fn html(title: &str, blocks: &[Block]) -> String {
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        esc(title),
        esc(title)
    );
    for b in blocks {
        match b {
            Block::Heading(level, text) => {
                let l = level + 1;
                let _ = writeln!(out, "<h{l}>{}</h{l}>", esc(text));
            }
            Block::Paragraph(text) => {
                let _ = writeln!(out, "<p>{}</p>", esc(text));
            }
            Block::Table(header, rows) => {
                out.push_str("<table>\n<tr>");
                for h in header {
                    let _ = write!(out, "<th>{}</th>", esc(h));
                }
                out.push_str("</tr>\n");
                for r in rows {
                    out.push_str("<tr>");
                    for c in r {
                        let _ = write!(out, "<td>{}</td>", esc(c));
                    }
                    out.push_str("</tr>\n");
                }
                out.push_str("</table>\n");
            }
            Block::Figure { svg, caption, .. } => {
                // The SVG as it is, without its XML declaration.
                let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
                let _ = writeln!(
                    out,
                    "<figure>\n{body}\n<figcaption>{}</figcaption>\n</figure>",
                    esc(caption)
                );
            }
        }
    }
    out.push_str("</body>\n</html>\n");
    out
}
