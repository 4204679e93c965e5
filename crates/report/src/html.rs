//! The report as one self-contained HTML page (inline SVG and CSS, no scripts, no network), rendered
//! from the [`Report`] model with `maud`, which escapes every text it is given.
//!
//! Escaping: `&`, `<`, `>` and `"` become character references (maud's), in text and attribute
//! values alike (every attribute is double-quoted); control characters other than tab, line feed and
//! carriage return, and the non-characters U+FFFE and U+FFFF, become U+FFFD, so that the page is
//! also well-formed XML wherever its markup is. A cell's tip is its `title` (shown on hover), its
//! note a smaller line under the value, the best value of a column highlighted.

use maud::{Markup, PreEscaped, Render, html};

use crate::model::{
    Block, Cell, Drawing, Figure, MarksKey, ParagraphKind, Report, Row, Section, Span, Status, Table,
    TableKind, Text,
};

/// The report's style sheet (inline: the report is a single file). Figures are shown at their own
/// size, never scaled down (their text stays legible at 100 % zoom); a figure wider than the page
/// scrolls horizontally in its frame.
const STYLE: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
         h1{font-size:1.7em;margin-bottom:.2em}h2{margin-top:1.8em;border-bottom:1px solid #ddd;padding-bottom:.2em}\
         table{border-collapse:collapse;margin:.8em 0}td,th{border:1px solid #ccc;padding:.3em .6em;text-align:right}\
         th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}.note{color:#555;font-size:.92em}\
         .fig{overflow-x:auto;border:1px solid #eee;padding:.5em;margin:.8em 0}.fig svg{max-width:none;height:auto}.ok{color:#1a7f37;font-weight:600}.pivot th{text-align:center}.best{font-weight:700;background:#e6f4ea}.und{display:block;color:#666;font-size:.8em;font-weight:400}details{margin:.8em 0}summary{cursor:pointer;color:#0b5cad}.bad{color:#b22;font-weight:600}";

/// Text as the page shows it: escaped by maud, with the characters that no HTML or XML document may
/// hold replaced by U+FFFD.
struct Esc<'a>(&'a str);

impl Render for Esc<'_> {
    fn render_to(&self, buffer: &mut String) {
        let text = clean(self.0);
        text.as_str().render_to(buffer);
    }
}

/// `s` with every control character but tab, line feed and carriage return, and U+FFFE and U+FFFF,
/// replaced by U+FFFD.
fn clean(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '\t' | '\n' | '\r' => c,
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => '\u{FFFD}',
            c => c,
        })
        .collect()
}

/// Text as the page writes it: `s` escaped (as every text of the report is).
pub fn escape(s: &str) -> String {
    Esc(s).render().into_string()
}

fn text(t: &Text) -> Markup {
    html! {
        @for s in &t.0 {
            @match s {
                Span::Plain(p) => (Esc(p)),
                Span::Strong(p) => b { (Esc(p)) },
            }
        }
    }
}

fn heading(level: usize, h: &str) -> Markup {
    html! {
        @match level {
            0..=2 => h2 { (Esc(h)) },
            3 => h3 { (Esc(h)) },
            4 => h4 { (Esc(h)) },
            5 => h5 { (Esc(h)) },
            _ => h6 { (Esc(h)) },
        }
    }
}

fn section(s: &Section, level: usize) -> Markup {
    html! {
        (heading(level, &s.heading))
        @for b in &s.blocks { (block(b, level + 1)) }
    }
}

/// A cell's content: its text and, under it, its note.
fn cell_content(c: &Cell) -> Markup {
    html! {
        (Esc(&c.text))
        @if !c.note.is_empty() { span class="und" { (Esc(&c.note)) } }
    }
}

/// A cell's class: its status, else whether it is the best of its column.
fn cell_class(c: &Cell) -> Option<&'static str> {
    match c.status {
        Some(Status::Ok) => Some("ok"),
        Some(Status::Bad) => Some("bad"),
        None => c.best.then_some("best"),
    }
}

fn th(c: &Cell) -> Markup {
    let span = (c.span > 1).then_some(c.span);
    let tip = (!c.tip.is_empty()).then(|| Esc(&c.tip));
    html! { th colspan=[span] class=[cell_class(c)] title=[tip] { (cell_content(c)) } }
}

fn td(c: &Cell) -> Markup {
    let span = (c.span > 1).then_some(c.span);
    let tip = (!c.tip.is_empty()).then(|| Esc(&c.tip));
    html! { td colspan=[span] class=[cell_class(c)] title=[tip] { (cell_content(c)) } }
}

fn row(r: &Row) -> Markup {
    html! {
        tr {
            @for c in &r.cells {
                @if r.total { (th(c)) } @else { (td(c)) }
            }
        }
    }
}

fn table(t: &Table) -> Markup {
    let class = match t.kind {
        TableKind::Plain => None,
        TableKind::Pivot => Some("pivot"),
    };
    html! {
        table class=[class] {
            @for h in &t.header { tr { @for c in h { (th(c)) } } }
            @for r in &t.rows { (row(r)) }
        }
    }
}

fn figure(f: &Figure) -> Markup {
    let class = match f.drawing {
        Drawing::Graph => "fig graph",
        _ => "fig",
    };
    // The drawing is an SVG document of the drawing crates, which escape their own text.
    html! { div class=(class) { (PreEscaped(&f.svg)) } }
}

/// The key of the tables' marks: the note is under each number, the tip on hover, the best
/// highlighted.
fn marks_key(k: &MarksKey) -> Markup {
    let line = format!(
        "{} Under each number: {}. Hover over a number for {}. Highlighted: {}.",
        k.lead, k.note, k.tip, k.best
    );
    html! { p class="note" { (Esc(&line)) } }
}

fn block(b: &Block, level: usize) -> Markup {
    html! {
        @match b {
            Block::Paragraph(p) => {
                @match p.kind {
                    ParagraphKind::Body => p { (text(&p.text)) },
                    ParagraphKind::Note => p class="note" { (text(&p.text)) },
                    ParagraphKind::Paper => p class="paper" { (text(&p.text)) },
                }
            },
            Block::Section(s) => (section(s, level)),
            Block::Table(t) => (table(t)),
            Block::KeyValues(kv) => {
                table { @for (k, v) in kv { tr { td { (Esc(k)) } td { (Esc(v)) } } } }
            },
            Block::List(items) => ul { @for i in items { li { (text(i)) } } },
            Block::Figure(f) => (figure(f)),
            Block::MarksKey(k) => (marks_key(k)),
            Block::Collapsed { summary, blocks } => {
                details {
                    summary { (Esc(summary)) }
                    @for b in blocks { (block(b, level)) }
                }
            },
        }
    }
}

/// The report as a self-contained HTML page.
pub fn render(r: &Report) -> String {
    let page = html! {
        (PreEscaped("<!DOCTYPE html>\n"))
        html lang="en" {
            head {
                meta charset="utf-8";
                title { (Esc(&r.title)) }
                style { (PreEscaped(STYLE)) }
            }
            body {
                h1 { (Esc(&r.title)) }
                @for b in &r.intro { (block(b, 2)) }
                @for s in &r.sections { (section(s, 2)) }
            }
        }
    };
    let mut s = page.into_string();
    s.push('\n');
    s
}
