//! Design errors that point at the file, line and column, name the key and say what was expected.

use std::fmt;
use std::ops::Range;

use super::tagged::{path_segments, split_path};

/// Where in the input a problem is.
#[derive(Debug, Clone, PartialEq)]
pub enum Location {
    /// A position in the design file (1-based line and column) and the text of that line.
    File {
        file: String,
        line: usize,
        column: usize,
        snippet: String,
        width: usize,
    },
    /// A `--set path=value` argument.
    Override { file: String, argument: String },
    /// The file as a whole.
    Whole { file: String },
}

/// One problem with a design.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub location: Location,
    /// Dotted path of the offending key, e.g. `gel.thickness.value`.
    pub key: Option<String>,
    pub message: String,
}

/// Everything wrong with a design, or why it could not be read.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    #[error("error: {path}: cannot read design: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{}", render(.0))]
    Invalid(Vec<Diagnostic>),
}

impl DesignError {
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            DesignError::Invalid(d) => d,
            DesignError::Io { .. } => &[],
        }
    }
}

fn render(diags: &[Diagnostic]) -> String {
    diags
        .iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let key = self
            .key
            .as_deref()
            .map(|k| format!("`{k}`: "))
            .unwrap_or_default();
        match &self.location {
            Location::File {
                file,
                line,
                column,
                snippet,
                width,
            } => {
                writeln!(f, "error: {file}:{line}:{column}: {key}{}", self.message)?;
                let gutter = line.to_string().len();
                writeln!(f, "{:gutter$} |", "")?;
                writeln!(f, "{line} | {snippet}")?;
                let pad: String = snippet
                    .chars()
                    .take(column.saturating_sub(1))
                    .map(|c| if c == '\t' { '\t' } else { ' ' })
                    .collect();
                write!(f, "{:gutter$} | {pad}{}", "", "^".repeat((*width).max(1)))
            }
            Location::Override { file, argument } => {
                write!(f, "error: {file}: --set {argument}: {key}{}", self.message)
            }
            Location::Whole { file } => write!(f, "error: {file}: {key}{}", self.message),
        }
    }
}

/// The design text with its parsed spans, to turn dotted paths into line and column.
pub struct SpanIndex<'a> {
    file: &'a str,
    text: &'a str,
    doc: Option<toml_edit::Document<&'a str>>,
    /// `--set` arguments with their parsed key paths: a key under one of them came from the
    /// command line, not the file.
    overrides: Vec<(Vec<String>, String)>,
}

impl<'a> SpanIndex<'a> {
    pub fn new(file: &'a str, text: &'a str, overrides: Vec<(Vec<String>, String)>) -> Self {
        SpanIndex {
            file,
            text,
            doc: toml_edit::Document::parse(text).ok(),
            overrides,
        }
    }

    pub fn file(&self) -> &str {
        self.file
    }

    /// A diagnostic at the byte range `span` of the file.
    pub fn at_span(&self, span: Range<usize>, key: Option<String>, message: String) -> Diagnostic {
        Diagnostic {
            location: location_of(self.file, self.text, span),
            key,
            message,
        }
    }

    /// A diagnostic for the key at `path` (segments; array indices as numbers).
    pub fn at_path(&self, path: &[String], message: String) -> Diagnostic {
        self.at(path, message, false)
    }

    /// Like [`at_path`](Self::at_path) but pointing at the key rather than its value.
    pub fn at_key(&self, path: &[String], message: String) -> Diagnostic {
        self.at(path, message, true)
    }

    fn at(&self, path: &[String], message: String, key_span: bool) -> Diagnostic {
        let key = (!path.is_empty()).then(|| display_path(path));
        for (set_path, argument) in &self.overrides {
            if path.starts_with(set_path) {
                return Diagnostic {
                    location: Location::Override {
                        file: self.file.to_string(),
                        argument: argument.clone(),
                    },
                    key,
                    message,
                };
            }
        }
        match self.span_of(path, key_span) {
            Some(span) => self.at_span(span, key, message),
            None => Diagnostic {
                location: Location::Whole {
                    file: self.file.to_string(),
                },
                key,
                message,
            },
        }
    }

    /// The span of the deepest part of `path` present in the file: the value if the whole path
    /// exists, else the nearest enclosing entry.
    fn span_of(&self, path: &[String], key_span: bool) -> Option<Range<usize>> {
        let doc = self.doc.as_ref()?;
        let mut node = Node::Table(doc.as_table());
        let mut best = None;
        for (depth, seg) in path.iter().enumerate() {
            let Some((value, key, next)) = node.child(seg) else {
                break;
            };
            let last = depth + 1 == path.len();
            best = if last && key_span {
                key.or(value)
            } else {
                value.or(key)
            }
            .or(best);
            node = next;
        }
        best
    }
}

/// A place in the parsed file: toml_edit spreads tables, inline tables and arrays over
/// several types; this walks them uniformly.
#[derive(Clone, Copy)]
enum Node<'a> {
    Table(&'a toml_edit::Table),
    Value(&'a toml_edit::Value),
    Tables(&'a toml_edit::ArrayOfTables),
}

impl<'a> Node<'a> {
    fn from_item(item: &'a toml_edit::Item) -> Option<Node<'a>> {
        match item {
            toml_edit::Item::Table(t) => Some(Node::Table(t)),
            toml_edit::Item::Value(v) => Some(Node::Value(v)),
            toml_edit::Item::ArrayOfTables(a) => Some(Node::Tables(a)),
            toml_edit::Item::None => None,
        }
    }

    /// The child `seg` with the spans of its value and of its key.
    #[allow(clippy::type_complexity)]
    fn child(self, seg: &str) -> Option<(Option<Range<usize>>, Option<Range<usize>>, Node<'a>)> {
        let index = seg.parse::<usize>().ok();
        match self {
            Node::Table(t) => {
                let (k, v) = t.get_key_value(seg)?;
                Some((v.span(), k.span(), Node::from_item(v)?))
            }
            Node::Value(toml_edit::Value::InlineTable(t)) => {
                let (k, v) = t.get_key_value(seg)?;
                Some((v.span(), k.span(), Node::from_item(v)?))
            }
            Node::Value(toml_edit::Value::Array(a)) => {
                let v = a.get(index?)?;
                Some((v.span(), None, Node::Value(v)))
            }
            Node::Tables(a) => {
                let t = a.get(index?)?;
                Some((t.span(), None, Node::Table(t)))
            }
            Node::Value(_) => None,
        }
    }
}

/// `program.step[1].duration` from segments.
pub fn display_path(path: &[String]) -> String {
    let mut out = String::new();
    for (k, seg) in path.iter().enumerate() {
        // `voltages` is the one table keyed by numbers (electrode numbers, not indices).
        let in_map = k > 0 && path[k - 1] == "voltages";
        if seg.parse::<usize>().is_ok() && !in_map {
            out.push_str(&format!("[{seg}]"));
        } else {
            if !out.is_empty() {
                out.push('.');
            }
            out.push_str(seg);
        }
    }
    out
}

/// Line, column and the line's text for a byte span.
pub fn location_of(file: &str, text: &str, span: Range<usize>) -> Location {
    let start = span.start.min(text.len());
    let start = (0..=start)
        .rev()
        .find(|&i| text.is_char_boundary(i))
        .unwrap_or(0);
    let line_start = text[..start].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line_end = text[start..]
        .find('\n')
        .map(|i| i + start)
        .unwrap_or(text.len());
    let line = text[..start].matches('\n').count() + 1;
    let column = text[line_start..start].chars().count() + 1;
    let snippet = text[line_start..line_end]
        .trim_end_matches('\r')
        .to_string();
    let end = span.end.clamp(start, line_end);
    let width = text.get(start..end).map(|s| s.chars().count()).unwrap_or(1);
    Location::File {
        file: file.to_string(),
        line,
        column,
        snippet,
        width,
    }
}

/// Turns a serde error (its path and message) into a diagnostic, with a suggestion for an
/// unknown key or variant.
pub fn from_serde(index: &SpanIndex<'_>, outer_path: &str, message: &str) -> Diagnostic {
    let mut path: Vec<String> = path_segments(outer_path)
        .into_iter()
        .filter(|s| !s.is_empty() && s != "?")
        .collect();
    let (inner, message) = split_path(message);
    path.extend(inner);
    // toml's own messages end with a location we replace by ours.
    let message = readable_float(message.trim());
    if let Some((field, expected)) = parse_unknown(&message, "unknown field `") {
        if path.last() != Some(&field) {
            path.push(field.clone());
        }
        let hint = suggestion(&field, &expected);
        return index.at_key(
            &path,
            format!(
                "unknown key `{field}`{hint}; expected one of {}",
                expected.join(", ")
            ),
        );
    }
    if let Some((variant, expected)) = parse_unknown(&message, "unknown variant `") {
        let hint = suggestion(&variant, &expected);
        return index.at_path(
            &path,
            format!(
                "unknown value `{variant}`{hint}; expected one of {}",
                expected.join(", ")
            ),
        );
    }
    if let Some(rest) = message.strip_prefix("missing field `") {
        let (field, tail) = rest.split_once('`').unwrap_or((rest, ""));
        return index.at_path(&path, format!("missing required key `{field}`{tail}"));
    }
    index.at_path(&path, message)
}

/// serde spells a float given for an integer out in full (`floating point `1000…000``, 301
/// digits for 1e300): print it as [`crate::num::num`] does.
fn readable_float(message: &str) -> String {
    const AT: &str = "floating point `";
    let Some(start) = message.find(AT).map(|k| k + AT.len()) else {
        return message.to_string();
    };
    let Some(len) = message[start..].find('`') else {
        return message.to_string();
    };
    match message[start..start + len].parse::<f64>() {
        Ok(x) => format!(
            "{}{}{}",
            &message[..start],
            crate::num::num(x),
            &message[start + len..]
        ),
        Err(_) => message.to_string(),
    }
}

/// `unknown field `x`, expected one of `a`, `b`` → ("x", ["`a`", "`b`"]).
fn parse_unknown(message: &str, prefix: &str) -> Option<(String, Vec<String>)> {
    let rest = message.strip_prefix(prefix)?;
    let (name, tail) = rest.split_once('`')?;
    let expected: Vec<String> = tail
        .split('`')
        .skip(1)
        .step_by(2)
        .map(|s| format!("`{s}`"))
        .collect();
    Some((name.to_string(), expected))
}

/// ", did you mean `length`?" when one expected name is close.
fn suggestion(given: &str, expected: &[String]) -> String {
    expected
        .iter()
        .map(|e| e.trim_matches('`'))
        .map(|e| (strsim::damerau_levenshtein(given, e), e))
        .filter(|(dist, e)| *dist <= 2.max(e.len() / 3))
        .min()
        .map(|(_, e)| format!(" (did you mean `{e}`?)"))
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based() {
        let text = "a = 1\nbb = 22\n";
        match location_of("f", text, 11..13) {
            Location::File { line, column, .. } => assert_eq!((line, column), (2, 6)),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn suggests_near_keys_only() {
        let exp = vec!["`length`".to_string(), "`width`".to_string()];
        assert!(suggestion("lenght", &exp).contains("length"));
        assert_eq!(suggestion("colour", &exp), "");
    }
}
