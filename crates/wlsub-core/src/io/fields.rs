//! The fields of one line of a point file, whatever wrote it: commas (RFC 4180, with quoted
//! fields), semicolons or tabs (spreadsheets' regional and text exports, where a decimal comma
//! is read as a decimal point), or runs of spaces (`numpy.savetxt`, gnuplot and `.xyz` files).
//!
//! A file has one separator, taken from its first line of numbers: the first of `;`, tab, `,`
//! and spaces that splits that line into numbers only (or, if none does, the first that occurs
//! in it, for the error message), unless an Excel separator line (`sep=;`) before it names it.

use std::borrow::Cow;

use crate::error::quote;

/// What separates the fields of a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Separator {
    /// `,` (a decimal comma is no number here).
    Comma,
    /// `;`, with decimal commas read as decimal points.
    Semicolon,
    /// A tab, with decimal commas read as decimal points.
    Tab,
    /// One or more spaces (or tabs).
    Spaces,
}

impl Separator {
    /// The candidates, in the order a line tries them.
    const ORDER: [Separator; 4] = [
        Separator::Semicolon,
        Separator::Tab,
        Separator::Comma,
        Separator::Spaces,
    ];

    /// Whether `content` (a trimmed line) holds this separator outside quotes.
    fn occurs_in(self, content: &str) -> bool {
        let mut quoted = false;
        content.chars().any(|c| {
            if c == '"' {
                quoted = !quoted;
            }
            !quoted
                && match self {
                    Separator::Comma => c == ',',
                    Separator::Semicolon => c == ';',
                    Separator::Tab => c == '\t',
                    Separator::Spaces => c.is_whitespace(),
                }
        })
    }

    /// The separator of a first line of numbers (see the module's documentation), or `None`
    /// for a line of one field.
    pub(super) fn of_numbers(content: &str) -> Option<Separator> {
        let present: Vec<Separator> = Self::ORDER
            .into_iter()
            .filter(|s| s.occurs_in(content))
            .collect();
        present
            .iter()
            .copied()
            .find(|&s| {
                split(content, s).is_ok_and(|fields| {
                    fields.len() > 1 && fields.iter().all(|f| number(f, s).is_ok())
                })
            })
            .or(present.first().copied())
    }

    /// The separator of a header line: the first of `;`, tab and `,` in it, else spaces.
    pub(super) fn of_header(content: &str) -> Separator {
        Self::ORDER
            .into_iter()
            .find(|s| s.occurs_in(content))
            .unwrap_or(Separator::Spaces)
    }

    /// The separator an Excel separator line names (`sep=;`, `sep=,`, `sep=` and a tab or a
    /// space; `SEP=` in any case), or `None` if `line` (untrimmed, without its line end) is
    /// no such line. A line naming another separator is an error.
    pub(super) fn of_directive(line: &str) -> Option<Result<Separator, String>> {
        let line = line.trim_start_matches(|c: char| c.is_whitespace() && c != '\t');
        let key = line
            .get(..4)
            .filter(|key| key.eq_ignore_ascii_case("sep="))?;
        let rest = &line[key.len()..];
        let named = rest.chars().next().and_then(|c| {
            let sep = match c {
                ',' => Separator::Comma,
                ';' => Separator::Semicolon,
                '\t' => Separator::Tab,
                ' ' => Separator::Spaces,
                _ => return None,
            };
            // Trailing spaces, or the separator repeated (empty cells after the line).
            rest[1..]
                .chars()
                .all(|t| t == c || t.is_whitespace())
                .then_some(sep)
        });
        Some(named.ok_or_else(|| {
            format!(
                "{} is a separator line (as Excel reads one) naming no separator this reader \
                 knows: write sep=, or sep=; or sep= and a tab or a space",
                quote(line.trim_end())
            )
        }))
    }

    /// The separator as one character, as a line written with it holds it.
    pub(super) fn char(self) -> char {
        match self {
            Separator::Comma => ',',
            Separator::Semicolon => ';',
            Separator::Tab => '\t',
            Separator::Spaces => ' ',
        }
    }

    /// Whether a decimal comma is read as a decimal point.
    fn decimal_comma(self) -> bool {
        matches!(self, Separator::Semicolon | Separator::Tab)
    }

    /// The separator as a message names it.
    pub(super) fn name(self) -> &'static str {
        match self {
            Separator::Comma => "commas",
            Separator::Semicolon => "semicolons",
            Separator::Tab => "tabs",
            Separator::Spaces => "spaces",
        }
    }
}

/// The fields of `content` (a trimmed line) split at `sep`, each trimmed and unquoted: a field
/// in double quotes may hold the separator, and `""` in it is one quote. Fails on a quote that
/// is not closed or text after a closing quote.
pub(super) fn split(content: &str, sep: Separator) -> Result<Vec<Cow<'_, str>>, String> {
    if sep == Separator::Spaces {
        return content.split_whitespace().map(|w| unquote(w, w)).collect();
    }
    let is_sep = |c: char| match sep {
        Separator::Comma => c == ',',
        Separator::Semicolon => c == ';',
        Separator::Tab => c == '\t',
        Separator::Spaces => c.is_whitespace(),
    };
    let mut fields = Vec::new();
    let mut rest = content;
    loop {
        let start = rest.trim_start_matches(|c: char| c.is_whitespace() && !is_sep(c));
        if let Some(body) = start.strip_prefix('"') {
            // The closing quote is the first one not doubled.
            let mut end = None;
            let mut chars = body.char_indices().peekable();
            while let Some((i, c)) = chars.next() {
                if c == '"' {
                    if chars.peek().is_some_and(|&(_, n)| n == '"') {
                        chars.next();
                    } else {
                        end = Some(i);
                        break;
                    }
                }
            }
            let Some(end) = end else {
                return Err(format!("the quote of {} is not closed", quote(start)));
            };
            let after =
                body[end + 1..].trim_start_matches(|c: char| c.is_whitespace() && !is_sep(c));
            let field = &start[..end + 2];
            fields.push(unquote(field, field)?);
            match after.chars().next() {
                None => return Ok(fields),
                Some(c) if is_sep(c) => rest = &after[c.len_utf8()..],
                Some(_) => {
                    return Err(format!("{} has text after its closing quote", quote(start)));
                }
            }
        } else {
            match start.find(is_sep) {
                Some(i) => {
                    fields.push(Cow::Borrowed(start[..i].trim()));
                    rest = &start[i + start[i..].chars().next().map_or(1, char::len_utf8)..];
                }
                None => {
                    fields.push(Cow::Borrowed(start.trim()));
                    return Ok(fields);
                }
            }
        }
    }
}

/// `field` without its surrounding double quotes (`""` inside is one quote), or as it is if it
/// is not quoted; `whole` names it in the error.
fn unquote<'a>(field: &'a str, whole: &str) -> Result<Cow<'a, str>, String> {
    if !field.starts_with('"') {
        return Ok(Cow::Borrowed(field));
    }
    let inner = field
        .strip_suffix('"')
        .filter(|_| field.len() >= 2)
        .map(|s| &s[1..])
        .ok_or_else(|| format!("the quote of {} is not closed", quote(whole)))?;
    Ok(if inner.contains("\"\"") {
        Cow::Owned(inner.replace("\"\"", "\""))
    } else {
        Cow::Borrowed(inner.trim())
    })
}

/// Whether `field` is a number with one decimal comma (`-1,25`, `3,5e-2`): digits on both sides
/// of it and no decimal point.
fn has_decimal_comma(field: &str) -> bool {
    let digits = field.trim_start_matches(['+', '-']);
    let mantissa = digits.split(['e', 'E']).next().unwrap_or("");
    match mantissa.split_once(',') {
        Some((a, b)) => {
            !a.is_empty()
                && !b.is_empty()
                && a.bytes().all(|c| c.is_ascii_digit())
                && b.bytes().all(|c| c.is_ascii_digit())
        }
        None => false,
    }
}

/// One field as a number, or why it is not one.
pub(super) fn number(field: &str, sep: Separator) -> Result<f64, String> {
    if field.is_empty() {
        return Err("a field is empty".to_owned());
    }
    let read: Cow<'_, str> = if sep.decimal_comma() && has_decimal_comma(field) {
        Cow::Owned(field.replacen(',', ".", 1))
    } else {
        Cow::Borrowed(field)
    };
    match read.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => {
            let word = field.trim_start_matches(['+', '-']).to_ascii_lowercase();
            if v.is_nan() || word.starts_with("inf") {
                Err(format!("{} is not a finite number", quote(field)))
            } else {
                Err(format!(
                    "{} is out of the range of f64 numbers (magnitude at most {:e})",
                    quote(field),
                    f64::MAX
                ))
            }
        }
        Err(_) if several_numbers(field) => Err(format!(
            "{} holds several numbers: the file's numbers are separated by {}",
            quote(field),
            sep.name()
        )),
        Err(_) if sep == Separator::Comma && has_decimal_comma(field) => Err(format!(
            "{} has a decimal comma in a file separated by commas: write decimal points, or \
             separate the numbers with semicolons",
            quote(field)
        )),
        Err(_) => Err(format!("{} is not a number", quote(field))),
    }
}

/// Whether a field is two or more numbers separated by spaces, tabs or semicolons (another
/// separator than the file's).
fn several_numbers(field: &str) -> bool {
    let mut words = field
        .split(|c: char| c.is_whitespace() || c == ';')
        .filter(|w| !w.is_empty());
    let mut count = 0;
    let numbers = words.all(|w| {
        count += 1;
        w.parse::<f64>().is_ok()
    });
    numbers && count > 1
}

/// Whether a first line is a header: no piece of it, split at any separator, is a number.
pub(super) fn is_header(content: &str) -> bool {
    number_word(content).is_none()
}

/// The first piece of `content`, split at any separator (`,`, `;`, spaces), that is a number:
/// what keeps a line from being a header.
pub(super) fn number_word(content: &str) -> Option<&str> {
    content
        .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
        .map(|w| w.trim_matches('"'))
        .find(|w| !w.is_empty() && w.parse::<f64>().is_ok())
}

/// Whether `field` is an integer as written: digits after an optional sign, no decimal point
/// or comma and no exponent.
pub(super) fn plain_integer(field: &str) -> bool {
    let digits = field.strip_prefix(['+', '-']).unwrap_or(field);
    !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())
}
