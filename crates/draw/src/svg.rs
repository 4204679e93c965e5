//! Writing SVG: the font stacks, the document's root element, and elements attribute by attribute.
//!
//! Every drawing is written straight into a `String` (no tree is built): [`Root`] opens the
//! document, [`Element`] writes one element with its attributes (numbers by [`num`], text escaped
//! by [`xml_escape`] or [`xml_escape_line`]) and, if it has any, its text.

use std::fmt::Write as _;

use crate::text::{num, xml_escape, xml_escape_line};

/// The SVG namespace.
pub const SVG_NS: &str = "http://www.w3.org/2000/svg";

/// System sans-serif fonts, for titles, labels and legends.
pub const SANS: &str = "system-ui,-apple-system,'Segoe UI',Helvetica,Arial,'DejaVu Sans',sans-serif";

/// System monospace fonts, for names that are identifiers (modules of an information graph).
pub const MONO: &str =
    "ui-monospace,SFMono-Regular,Menlo,Consolas,'DejaVu Sans Mono','Liberation Mono',monospace";

/// How an element's text and text attributes are escaped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Escape {
    /// [`xml_escape`]: tabs and line breaks kept.
    #[default]
    Exact,
    /// [`xml_escape_line`]: tabs and line breaks written as spaces (labels of one line).
    OneLine,
}

impl Escape {
    /// `s` escaped this way.
    pub fn apply(self, s: &str) -> String {
        match self {
            Escape::Exact => xml_escape(s),
            Escape::OneLine => xml_escape_line(s),
        }
    }
}

/// The opening tag of an SVG document:
/// `<svg xmlns=… [version="1.1"] width height viewBox font-family role="img" [aria-label]>`.
///
/// ```
/// use dyndiag_draw::svg::{Root, SANS};
/// let mut s = String::new();
/// Root::new(200.0, 100.5, SANS).write(&mut s);
/// assert!(s.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"200\" height=\"100.5\" viewBox=\"0 0 200 100.5\""));
/// assert!(s.ends_with(" role=\"img\">"));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root<'a> {
    /// Width and height of the drawing in user units (the `viewBox`).
    pub view: (f64, f64),
    /// Displayed width and height in pixels (`width`, `height`); `None`: those of the view.
    pub size: Option<(f64, f64)>,
    /// Declare `version="1.1"`.
    pub version: bool,
    /// The default font family (written as it is: a list of families, quoted with `'`).
    pub font_family: &'a str,
    /// The accessible name (`aria-label`), escaped by [`xml_escape`].
    pub aria_label: Option<&'a str>,
}

impl<'a> Root<'a> {
    /// A root of `width` × `height` user units shown at that size in pixels, in `font_family`.
    pub fn new(width: f64, height: f64, font_family: &'a str) -> Root<'a> {
        Root {
            view: (width, height),
            size: None,
            version: false,
            font_family,
            aria_label: None,
        }
    }

    /// Write the opening tag.
    pub fn write(&self, out: &mut String) {
        let (w, h) = self.view;
        let (sw, sh) = self.size.unwrap_or(self.view);
        let _ = write!(out, "<svg xmlns=\"{SVG_NS}\"");
        if self.version {
            out.push_str(" version=\"1.1\"");
        }
        let _ = write!(
            out,
            " width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" font-family=\"{}\" role=\"img\"",
            num(sw),
            num(sh),
            num(w),
            num(h),
            self.font_family
        );
        if let Some(label) = self.aria_label {
            let _ = write!(out, " aria-label=\"{}\"", xml_escape(label));
        }
        out.push('>');
    }
}

/// One element being written into a string: the start tag is opened by [`Element::new`], then
/// attributes are added in order and the element is ended by [`Element::close`] (no content),
/// [`Element::open`] (content follows, and the caller writes the end tag) or [`Element::text`].
///
/// ```
/// use dyndiag_draw::svg::Element;
/// let mut s = String::new();
/// Element::new(&mut s, "text").num("x", 1.5).num("y", 2.0).attr("class", "a&b").text("<1>");
/// Element::new(&mut s, "line").num("x1", 0.0).raw(" stroke=\"#333\"").close();
/// assert_eq!(s, "<text x=\"1.5\" y=\"2\" class=\"a&amp;b\">&lt;1&gt;</text><line x1=\"0\" stroke=\"#333\"/>");
/// ```
#[must_use = "an element is written up to its end only by close, open or text"]
pub struct Element<'o> {
    out: &'o mut String,
    name: &'static str,
    escape: Escape,
}

impl<'o> Element<'o> {
    /// Start element `name`; its text is escaped by [`xml_escape`] unless [`Element::one_line`]
    /// says otherwise.
    pub fn new(out: &'o mut String, name: &'static str) -> Element<'o> {
        out.push('<');
        out.push_str(name);
        Element {
            out,
            name,
            escape: Escape::Exact,
        }
    }

    /// Escape the element's text and text attributes as [`xml_escape_line`] does.
    pub fn one_line(mut self) -> Self {
        self.escape = Escape::OneLine;
        self
    }

    /// Attribute `key` with the number `v` (by [`num`]).
    pub fn num(self, key: &str, v: f64) -> Self {
        let _ = write!(self.out, " {key}=\"{}\"", num(v));
        self
    }

    /// Attribute `key` with the text `v`, escaped.
    pub fn attr(self, key: &str, v: &str) -> Self {
        let _ = write!(self.out, " {key}=\"{}\"", self.escape.apply(v));
        self
    }

    /// Attributes written as they are: `attrs` is empty or starts with a space (e.g.
    /// ` stroke-dasharray="7 4"`), its values already escaped.
    pub fn raw(self, attrs: &str) -> Self {
        self.out.push_str(attrs);
        self
    }

    /// End the element without content: `/>`.
    pub fn close(self) {
        self.out.push_str("/>");
    }

    /// End the start tag: `>`; the caller writes the content and the end tag.
    pub fn open(self) {
        self.out.push('>');
    }

    /// The text `s`, escaped, as the element's content, and the end tag.
    pub fn text(self, s: &str) {
        let _ = write!(self.out, ">{}</{}>", self.escape.apply(s), self.name);
    }
}

/// A `<title>` (an accessible name, shown as a tooltip) holding `s`, escaped by `escape`.
pub fn title(out: &mut String, s: &str, escape: Escape) {
    let e = Element::new(out, "title");
    let e = if escape == Escape::OneLine {
        e.one_line()
    } else {
        e
    };
    e.text(s);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_root_with_every_attribute() {
        let mut s = String::new();
        Root {
            view: (100.0, 50.0),
            size: Some((200.0, 100.0)),
            version: true,
            font_family: MONO,
            aria_label: Some("a \"b\"\nc"),
        }
        .write(&mut s);
        assert_eq!(
            s,
            format!(
                "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"200\" height=\"100\" \
                 viewBox=\"0 0 100 50\" font-family=\"{MONO}\" role=\"img\" aria-label=\"a &quot;b&quot;\nc\">"
            )
        );
    }

    #[test]
    fn elements_escape_as_asked() {
        let mut s = String::new();
        Element::new(&mut s, "g").attr("data-x", "a\nb").open();
        title(&mut s, "t\tu", Escape::OneLine);
        title(&mut s, "t\tu", Escape::Exact);
        Element::new(&mut s, "text")
            .one_line()
            .attr("data-y", "c\rd")
            .text("e\nf");
        s.push_str("</g>");
        assert_eq!(
            s,
            "<g data-x=\"a\nb\"><title>t u</title><title>t\tu</title>\
             <text data-y=\"c d\">e f</text></g>"
        );
    }
}
