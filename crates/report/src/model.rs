//! The report as a document: sections of paragraphs, tables, key-value lists, lists, figures and
//! notes, built once from a run's outcome ([`crate::build::build`]) and rendered by
//! [`crate::html::render`] and [`crate::markdown::render`].
//!
//! The model holds text, never markup: every string is what a reader should see, and each renderer
//! escapes it for its format. What differs between the formats (a tip on hover, a note under a
//! number, a highlight) is said by the model as what it is ([`Cell::tip`], [`Cell::note`],
//! [`Cell::best`]), and each renderer shows it its own way.

/// The whole report.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The title: the page's title and its first heading.
    pub title: String,
    /// What stands under the title, before the first section.
    pub intro: Vec<Block>,
    /// The top-level sections (the second level of headings).
    pub sections: Vec<Section>,
}

/// A section: a heading and what follows it, subsections included (one heading level down).
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// The heading.
    pub heading: String,
    /// The section's content, in order; a [`Block::Section`] is a subsection, and blocks after it
    /// belong to this section again.
    pub blocks: Vec<Block>,
}

impl Section {
    /// A section of `heading` with `blocks`.
    pub fn new(heading: impl Into<String>, blocks: Vec<Block>) -> Self {
        Section {
            heading: heading.into(),
            blocks,
        }
    }
}

/// One piece of a section.
#[derive(Clone, Debug, PartialEq)]
pub enum Block {
    /// A paragraph.
    Paragraph(Paragraph),
    /// A subsection.
    Section(Section),
    /// A table with a header.
    Table(Table),
    /// Named values, one per line: (what, value).
    KeyValues(Vec<(String, String)>),
    /// A list of items, each one text.
    List(Vec<Text>),
    /// A drawing.
    Figure(Figure),
    /// What the marks of the tables' cells mean ([`Cell::note`], [`Cell::tip`], [`Cell::best`]).
    MarksKey(MarksKey),
    /// Blocks a reader opens when they want them (HTML: collapsed).
    Collapsed {
        /// What they are.
        summary: String,
        /// The blocks.
        blocks: Vec<Block>,
    },
}

/// What a paragraph is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParagraphKind {
    /// The report's own text.
    Body,
    /// A note: how something was computed or is shown.
    Note,
    /// A comparison with the paper's published figures.
    Paper,
}

/// A paragraph of one kind.
#[derive(Clone, Debug, PartialEq)]
pub struct Paragraph {
    /// What it is.
    pub kind: ParagraphKind,
    /// Its text.
    pub text: Text,
}

impl Block {
    /// A paragraph of the report's own text.
    pub fn paragraph(text: impl Into<Text>) -> Self {
        Block::Paragraph(Paragraph {
            kind: ParagraphKind::Body,
            text: text.into(),
        })
    }

    /// A note.
    pub fn note(text: impl Into<Text>) -> Self {
        Block::Paragraph(Paragraph {
            kind: ParagraphKind::Note,
            text: text.into(),
        })
    }

    /// A comparison with the paper.
    pub fn paper(text: impl Into<Text>) -> Self {
        Block::Paragraph(Paragraph {
            kind: ParagraphKind::Paper,
            text: text.into(),
        })
    }
}

/// Text: plain and strong spans, in order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Text(pub Vec<Span>);

/// A span of text.
#[derive(Clone, Debug, PartialEq)]
pub enum Span {
    /// Plain text.
    Plain(String),
    /// Text to stand out.
    Strong(String),
}

impl Text {
    /// Plain text.
    pub fn plain(s: impl Into<String>) -> Self {
        Text(vec![Span::Plain(s.into())])
    }

    /// This text followed by plain `s`.
    pub fn then(mut self, s: impl Into<String>) -> Self {
        self.0.push(Span::Plain(s.into()));
        self
    }

    /// This text followed by strong `s`.
    pub fn strong(mut self, s: impl Into<String>) -> Self {
        self.0.push(Span::Strong(s.into()));
        self
    }

    /// The text without its marks.
    pub fn flat(&self) -> String {
        self.0
            .iter()
            .map(|s| match s {
                Span::Plain(t) | Span::Strong(t) => t.as_str(),
            })
            .collect()
    }
}

impl From<String> for Text {
    fn from(s: String) -> Self {
        Text::plain(s)
    }
}

impl From<&str> for Text {
    fn from(s: &str) -> Self {
        Text::plain(s)
    }
}

/// What kind of table, for the renderers' styles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableKind {
    /// A table of rows of values.
    Plain,
    /// A campaign's pivot: one row per bank, one column per cell of the grid, under a header of
    /// fault groups and disturbance levels.
    Pivot,
}

/// A table: header rows, then rows of cells. The first column names the row; the others hold
/// values (left and right aligned).
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// What kind of table.
    pub kind: TableKind,
    /// The header rows (cells may span several columns).
    pub header: Vec<Vec<Cell>>,
    /// The rows.
    pub rows: Vec<Row>,
}

/// A row of a table's body.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Whether the row sums up the rows above it (shown like the header).
    pub total: bool,
    /// The cells.
    pub cells: Vec<Cell>,
}

impl Row {
    /// A row of plain cells.
    pub fn of(cells: impl IntoIterator<Item = String>) -> Self {
        Row {
            total: false,
            cells: cells.into_iter().map(Cell::new).collect(),
        }
    }
}

/// Whether a value is as it should be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// As it should be (no fault missed).
    Ok,
    /// Not (a fault missed).
    Bad,
}

/// A cell of a table.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cell {
    /// The text shown (empty: an empty cell).
    pub text: String,
    /// Columns it spans (1 but in group headers).
    pub span: usize,
    /// Details of the value (interval, counts); empty for none.
    pub tip: String,
    /// A second, smaller line with the value (`12 undet.`); empty for none.
    pub note: String,
    /// Whether this is the best value of its column.
    pub best: bool,
    /// Whether the value is as it should be, where that is judged.
    pub status: Option<Status>,
}

impl Cell {
    /// A cell showing `text`.
    pub fn new(text: impl Into<String>) -> Self {
        Cell {
            text: text.into(),
            span: 1,
            ..Cell::default()
        }
    }

    /// A header cell spanning `span` columns.
    pub fn spanning(text: impl Into<String>, span: usize) -> Self {
        Cell {
            span,
            ..Cell::new(text)
        }
    }
}

/// Which drawing a figure is (for where a caller wrote it beside the report, [`Figure::file`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drawing {
    /// The information graph with its computational paths (the paper's Figure 2).
    Graph,
    /// The live run's timeline.
    Timeline,
    /// Unit `i`'s probability of a wrong decision (the paper's Figure 3).
    ErrorProbability(usize),
    /// Unit `i`'s banks side by side.
    Banks(usize),
}

/// A drawing: inline SVG, and the file beside the report holding it if the caller writes one.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Which drawing.
    pub drawing: Drawing,
    /// What it shows, in words (a text alternative).
    pub title: String,
    /// The SVG document.
    pub svg: String,
    /// The file beside the report that holds this drawing, if the caller writes one (`dyndiag run`
    /// writes the information graph's `figure2.svg` left to right, whatever direction fits the
    /// page).
    pub file: Option<String>,
}

/// What the marks of the tables' cells mean; each renderer says how it shows them.
#[derive(Clone, Debug, PartialEq)]
pub struct MarksKey {
    /// What the tables are of (runs, seed), before the key.
    pub lead: String,
    /// What a cell's note says ([`Cell::note`]).
    pub note: String,
    /// What a cell's tip says ([`Cell::tip`]).
    pub tip: String,
    /// What the best value of a column is ([`Cell::best`]).
    pub best: String,
}
