//! Internally tagged enums (`kind = "rectangle"`) that keep the path of an error.
//!
//! serde's own `#[serde(tag = "kind")]` buffers the table and loses where inside it an error
//! happened, so a user would be told "invalid type" for the whole inline table. Here the tag is
//! read first and the variant deserialised with `serde_path_to_error`; the inner path travels
//! up inside the error message between two markers and `design::error` stitches it back onto the
//! outer path.

/// Separates an inner path from the message in an error raised inside a tagged variant.
pub(crate) const PATH_MARK: char = '\u{1f}';

/// Encodes `path` and `message` so that [`split_path`] can recover them.
pub(crate) fn mark(path: &str, message: impl std::fmt::Display) -> String {
    format!("{PATH_MARK}{path}{PATH_MARK}{message}")
}

/// Splits an error message into the nested path segments it carries and the final message.
pub(crate) fn split_path(message: &str) -> (Vec<String>, String) {
    let mut segments = Vec::new();
    let mut rest = message;
    while let Some(stripped) = rest.strip_prefix(PATH_MARK) {
        match stripped.split_once(PATH_MARK) {
            Some((path, tail)) => {
                segments.extend(
                    path_segments(path)
                        .into_iter()
                        .filter(|s| !s.is_empty() && s != "?"),
                );
                rest = tail;
            }
            None => break,
        }
    }
    (segments, rest.to_string())
}

/// Splits `a.b[2].c` (serde_path_to_error's notation) into `["a", "b", "2", "c"]`.
pub(crate) fn path_segments(path: &str) -> Vec<String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut part = part;
        while let Some(open) = part.find('[') {
            if open > 0 {
                out.push(part[..open].to_string());
            }
            let close = part[open..]
                .find(']')
                .map(|c| c + open)
                .unwrap_or(part.len());
            out.push(part[open + 1..close].to_string());
            part = &part[(close + 1).min(part.len())..];
        }
        if !part.is_empty() {
            out.push(part.to_string());
        }
    }
    out
}

/// Deserialises one variant's fields from the remaining table, keeping the error path.
pub(crate) fn variant<T, E>(table: toml::Table) -> Result<T, E>
where
    T: serde::de::DeserializeOwned,
    E: serde::de::Error,
{
    serde_path_to_error::deserialize(toml::Value::Table(table))
        .map_err(|e| E::custom(mark(&e.path().to_string(), e.inner())))
}

/// Implements `Deserialize` for an enum whose variants wrap one struct each, selected by a tag key.
macro_rules! tagged_enum {
    ($name:ident, $tag:literal, { $($kind:literal => $variant:ident($ty:ty)),+ $(,)? }) => {
        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                use serde::de::Error;
                let mut table = toml::Table::deserialize(d)?;
                const KINDS: &[&str] = &[$($kind),+];
                let kind = match table.remove($tag) {
                    Some(toml::Value::String(s)) => s,
                    Some(other) => {
                        return Err(D::Error::custom($crate::design::tagged::mark(
                            $tag,
                            format!("invalid type: {}, expected a string naming the kind, one of {}",
                                other.type_str(), $crate::design::tagged::quoted(KINDS)),
                        )))
                    }
                    None => {
                        return Err(D::Error::custom(format!(
                            "missing field `{}` (one of {})", $tag, $crate::design::tagged::quoted(KINDS)
                        )))
                    }
                };
                match kind.as_str() {
                    $($kind => $crate::design::tagged::variant::<$ty, D::Error>(table).map($name::$variant),)+
                    other => Err(D::Error::custom($crate::design::tagged::mark(
                        $tag,
                        format!("unknown variant `{}`, expected one of {}", other, $crate::design::tagged::quoted(KINDS)),
                    ))),
                }
            }
        }
    };
}
pub(crate) use tagged_enum;

/// `a`, `b`, `c` — the way serde lists alternatives, so suggestions parse one format.
pub(crate) fn quoted(items: &[&str]) -> String {
    items
        .iter()
        .map(|s| format!("`{s}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_marks_concatenate() {
        let msg = mark("gel.outline", mark("length", "invalid type"));
        let (segs, rest) = split_path(&msg);
        assert_eq!(segs, vec!["gel", "outline", "length"]);
        assert_eq!(rest, "invalid type");
    }

    #[test]
    fn brackets_become_segments() {
        assert_eq!(
            path_segments("program.step[2].duration"),
            vec!["program", "step", "2", "duration"]
        );
    }
}
