//! The LAMMPS input-line machinery: `&` and triple-quote continuation, `#` comments, `$`
//! substitution (`$x`, `${name}`, `$(formula)`), words and quotes, and the `variable` store
//! (`index`, `string`, `equal`, `internal`, `delete`).
//!
//! As LAMMPS 22 Jul 2025 does (checked against the binary): a line whose last non-blank
//! character is `&` is joined to the next one with the `&` removed and nothing inserted
//! (`abc&` + `def` gives `abcdef`); a line with an odd number of `"""` continues on the next
//! line after a newline; `#` outside quotes starts a comment; `$` is not substituted inside
//! single, double or triple quotes, and the substituted text is not scanned again; a quoted
//! word must be followed by white space; `${name}` of an equal-style variable is printed with
//! `%.15g`, `$(formula)` with `%.20g` (or the `:%.Nf|e|g` format appended to it); a
//! string-style value is itself substituted when the variable is defined.

use std::collections::HashMap;

use super::expr::{self, Lookup};
use super::numbers::{format_e, format_f, format_g, parse_float};

/// One command line after continuation: its text and the physical lines it spans (1-based).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct LogicalLine {
    /// First physical line.
    pub line: usize,
    /// Last physical line.
    pub last_line: usize,
    /// The joined text.
    pub text: String,
}

/// Joins `&` continuations and multi-line triple quotes.
pub(crate) fn logical_lines(text: &str) -> Vec<LogicalLine> {
    let mut out = Vec::new();
    let mut acc = String::new();
    let mut start = 0;
    let mut open = false;
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        if !open {
            start = n;
            acc.clear();
        }
        acc.push_str(raw);
        let trimmed = acc.trim_end();
        if let Some(head) = trimmed.strip_suffix('&') {
            acc = head.to_string();
            open = true;
            continue;
        }
        if acc.matches("\"\"\"").count() % 2 == 1 {
            acc.push('\n');
            open = true;
            continue;
        }
        open = false;
        out.push(LogicalLine {
            line: start,
            last_line: n,
            text: std::mem::take(&mut acc),
        });
    }
    if open {
        let last = text.lines().count();
        out.push(LogicalLine {
            line: start,
            last_line: last,
            text: acc,
        });
    }
    out
}

/// Quote state while scanning a line.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Quote {
    None,
    Single,
    Double,
    Triple,
}

/// Advances the quote state over the character at byte `i` of `s`; returns how many bytes
/// the quote token took (3 for `"""`, else 1 for the current character).
fn step_quote(s: &str, i: usize, q: &mut Quote) -> usize {
    let rest = &s[i..];
    match *q {
        Quote::None => {
            if rest.starts_with("\"\"\"") {
                *q = Quote::Triple;
                return 3;
            }
            if rest.starts_with('"') {
                *q = Quote::Double;
            } else if rest.starts_with('\'') {
                *q = Quote::Single;
            }
        }
        Quote::Triple => {
            if rest.starts_with("\"\"\"") {
                *q = Quote::None;
                return 3;
            }
        }
        Quote::Double => {
            if rest.starts_with('"') {
                *q = Quote::None;
            }
        }
        Quote::Single => {
            if rest.starts_with('\'') {
                *q = Quote::None;
            }
        }
    }
    rest.chars().next().map_or(1, char::len_utf8)
}

/// The line up to its first `#` outside quotes.
pub(crate) fn strip_comment(s: &str) -> &str {
    let mut q = Quote::None;
    let mut i = 0;
    while i < s.len() {
        if q == Quote::None && s[i..].starts_with('#') {
            return &s[..i];
        }
        i += step_quote(s, i, &mut q);
    }
    s
}

/// Splits a substituted line into words, removing the quotes around quoted words.
pub(crate) fn split_words(s: &str) -> Result<Vec<String>, String> {
    let mut words = Vec::new();
    let mut rest = s;
    loop {
        rest = rest.trim_start();
        if rest.is_empty() {
            return Ok(words);
        }
        let (quote, len) = if rest.starts_with("\"\"\"") {
            ("\"\"\"", 3)
        } else if rest.starts_with('"') {
            ("\"", 1)
        } else if rest.starts_with('\'') {
            ("'", 1)
        } else {
            ("", 0)
        };
        if quote.is_empty() {
            let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
            words.push(rest[..end].to_string());
            rest = &rest[end..];
            continue;
        }
        let body = &rest[len..];
        let Some(close) = body.find(quote) else {
            return Err(format!("unbalanced quote {quote}"));
        };
        let after = &body[close + len..];
        if !after.is_empty() && !after.starts_with(char::is_whitespace) {
            return Err(format!(
                "the quote {quote} closing `{}` is not followed by white space",
                &body[..close]
            ));
        }
        words.push(body[..close].to_string());
        rest = after;
    }
}

/// A defined variable.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Var {
    /// `index`: the list of values; the current one is the first.
    Index(Vec<String>),
    /// `string`: the value.
    Str(String),
    /// `equal`: the formula, evaluated when used.
    Equal(String),
    /// `internal`: a number.
    Internal(f64),
    /// A style this reader cannot evaluate (`loop`, `atom`, `python`, ...).
    Unsupported(String),
}

impl Var {
    fn style(&self) -> &str {
        match self {
            Var::Index(_) => "index",
            Var::Str(_) => "string",
            Var::Equal(_) => "equal",
            Var::Internal(_) => "internal",
            Var::Unsupported(s) => s,
        }
    }
}

/// The variables defined so far.
#[derive(Debug, Default, Clone)]
pub(crate) struct Variables {
    map: HashMap<String, Var>,
}

impl Lookup for Variables {
    fn value(&self, name: &str, depth: usize) -> Result<f64, String> {
        let Some(var) = self.map.get(name) else {
            return Err(format!("v_{name}: no variable named `{name}`"));
        };
        let text = match var {
            Var::Equal(f) => {
                return expr::evaluate(f, self, depth + 1)
                    .map_err(|e| format!("variable {name}: {e}"))
            }
            Var::Internal(x) => return Ok(*x),
            Var::Index(v) => v.first().cloned().unwrap_or_default(),
            Var::Str(s) => s.clone(),
            Var::Unsupported(style) => {
                return Err(format!(
                    "v_{name}: variables of style {style} are not supported"
                ))
            }
        };
        parse_float(&text).ok_or_else(|| {
            format!(
                "v_{name}: the value `{text}` of this {} variable is not a number",
                var.style()
            )
        })
    }
}

impl Variables {
    /// The text `${name}` or `$x` stands for.
    pub(crate) fn retrieve(&self, name: &str) -> Result<String, String> {
        match self.map.get(name) {
            None => Err(format!(
                "no variable named `{name}` (substitution of ${{{name}}})"
            )),
            Some(Var::Index(v)) => Ok(v.first().cloned().unwrap_or_default()),
            Some(Var::Str(s)) => Ok(s.clone()),
            Some(Var::Equal(f)) => expr::evaluate(f, self, 0)
                .map(|x| format_g(x, 15, false))
                .map_err(|e| format!("variable {name} (equal `{f}`): {e}")),
            Some(Var::Internal(x)) => Ok(format_g(*x, 15, false)),
            Some(Var::Unsupported(style)) => Err(format!(
                "variable {name} has style {style}, which this reader cannot evaluate"
            )),
        }
    }

    /// Whether `name` is defined.
    pub(crate) fn contains(&self, name: &str) -> bool {
        self.map.contains_key(name)
    }

    /// Defines or redefines `name` (the caller applies LAMMPS's redefinition rules).
    pub(crate) fn set(&mut self, name: &str, var: Var) {
        self.map.insert(name.to_string(), var);
    }

    /// Deletes `name`; false if it did not exist.
    pub(crate) fn delete(&mut self, name: &str) -> bool {
        self.map.remove(name).is_some()
    }

    /// The style of `name`, if defined.
    pub(crate) fn style_of(&self, name: &str) -> Option<String> {
        self.map.get(name).map(|v| v.style().to_string())
    }

    /// Evaluates an immediate formula `$(...)` to text (`%.20g` or the appended format).
    fn immediate(&self, inner: &str) -> Result<String, String> {
        let (formula, fmt) = match inner.rfind(':') {
            Some(k) if inner[k + 1..].starts_with('%') => (&inner[..k], Some(&inner[k + 1..])),
            _ => (inner, None),
        };
        let x = expr::evaluate(formula, self, 0).map_err(|e| format!("$({inner}): {e}"))?;
        match fmt {
            None => Ok(format_g(x, 20, false)),
            Some(f) => format_with(f, x).ok_or_else(|| {
                format!("$({inner}): the format `{f}` is not of the form %[width].<digits>[efgEFG]")
            }),
        }
    }

    /// Substitutes `$` references outside quotes, as LAMMPS does before splitting words.
    pub(crate) fn substitute(&self, s: &str) -> Result<String, String> {
        let mut out = String::with_capacity(s.len());
        let mut q = Quote::None;
        let mut i = 0;
        while i < s.len() {
            let rest = &s[i..];
            if q == Quote::None && rest.starts_with('$') {
                let after = &rest[1..];
                if let Some(body) = after.strip_prefix('{') {
                    let Some(close) = body.find('}') else {
                        return Err("`${` without a closing `}`".into());
                    };
                    out.push_str(&self.retrieve(&body[..close])?);
                    i += 2 + close + 1;
                } else if let Some(body) = after.strip_prefix('(') {
                    let mut level = 0usize;
                    let mut close = None;
                    for (k, c) in body.char_indices() {
                        match c {
                            '(' => level += 1,
                            ')' if level == 0 => {
                                close = Some(k);
                                break;
                            }
                            ')' => level -= 1,
                            _ => {}
                        }
                    }
                    let Some(close) = close else {
                        return Err("`$(` without a closing `)`".into());
                    };
                    out.push_str(&self.immediate(&body[..close])?);
                    i += 2 + close + 1;
                } else {
                    let Some(c) = after.chars().next() else {
                        return Err("`$` at the end of the line (no variable name)".into());
                    };
                    out.push_str(&self.retrieve(&c.to_string())?);
                    i += 1 + c.len_utf8();
                }
                continue;
            }
            let n = step_quote(s, i, &mut q);
            out.push_str(&s[i..i + n]);
            i += n;
        }
        Ok(out)
    }
}

/// `printf` of one value with a format LAMMPS accepts after `:` in `$()`:
/// `%[flags/width].<precision>(e|f|g|E|F|G)`.
fn format_with(fmt: &str, x: f64) -> Option<String> {
    let body = fmt.strip_prefix('%')?;
    let conv = body.chars().last()?;
    let spec = &body[..body.len() - conv.len_utf8()];
    let (width, prec) = spec.split_once('.')?;
    if !width.chars().all(|c| c.is_ascii_digit() || c == ' ') || prec.is_empty() {
        return None;
    }
    let prec: usize = prec.parse().ok().filter(|&p| p <= 1000)?;
    let upper = conv.is_ascii_uppercase();
    let text = match conv.to_ascii_lowercase() {
        'e' => format_e(x, prec, upper),
        'f' => format_f(x, prec, upper),
        'g' => format_g(x, prec, upper),
        _ => return None,
    };
    let width: usize = width.trim().parse().unwrap_or(0).min(1000);
    let space_flag = width_has_space(fmt) && x >= 0.0;
    let text = if space_flag { format!(" {text}") } else { text };
    Some(format!("{text:>width$}"))
}

fn width_has_space(fmt: &str) -> bool {
    fmt.strip_prefix('%').is_some_and(|b| b.starts_with(' '))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(s: &str) -> Vec<(usize, usize, String)> {
        logical_lines(s)
            .into_iter()
            .map(|l| (l.line, l.last_line, l.text))
            .collect()
    }

    #[test]
    fn continuation_joins_without_a_space() {
        assert_eq!(
            lines("variable a string abc&\ndef\nx"),
            vec![
                (1, 2, "variable a string abcdef".into()),
                (3, 3, "x".into())
            ]
        );
        assert_eq!(
            lines("fix 1 all npt/body temp 1 1 1.0 &   \n   y 0.001\n"),
            vec![(1, 2, "fix 1 all npt/body temp 1 1 1.0    y 0.001".into())]
        );
        // a comment line ending in & swallows the next line, as in LAMMPS
        assert_eq!(
            lines("# note &\nrun 5\nrun 6"),
            vec![(1, 2, "# note run 5".into()), (3, 3, "run 6".into())]
        );
        assert_eq!(
            lines("print \"\"\"a\nb\"\"\"\nrun 1"),
            vec![
                (1, 2, "print \"\"\"a\nb\"\"\"".into()),
                (3, 3, "run 1".into())
            ]
        );
        assert_eq!(lines("run 1 &"), vec![(1, 1, "run 1 ".into())]);
        assert_eq!(
            lines("a\r\nb\r\n"),
            vec![(1, 1, "a".into()), (2, 2, "b".into())]
        );
    }

    #[test]
    fn comments_and_words() {
        assert_eq!(strip_comment("run 5 # x"), "run 5 ");
        assert_eq!(strip_comment("print 'a # b' # c"), "print 'a # b' ");
        assert_eq!(
            strip_comment("print \"\"\"a ' # b\"\"\" #c"),
            "print \"\"\"a ' # b\"\"\" "
        );
        assert_eq!(strip_comment("abc#def"), "abc");
        assert_eq!(
            split_words("a  'b c' \"d 'e'\" \"\"\"f \"g\" \"\"\" h'i'").unwrap(),
            vec!["a", "b c", "d 'e'", "f \"g\" ", "h'i'"]
        );
        assert!(split_words("a 'b").is_err());
        assert!(split_words("a 'b'c").unwrap_err().contains("white space"));
        assert_eq!(split_words("  ").unwrap(), Vec::<String>::new());
    }

    #[test]
    fn substitution_as_lammps() {
        let mut v = Variables::default();
        v.set("a", Var::Equal("2".into()));
        v.set("b", Var::Index(vec!["3".into(), "4".into()]));
        v.set("s", Var::Str("hello".into()));
        v.set("d", Var::Equal("1/3".into()));
        v.set("c", Var::Equal("v_a*3+1".into()));
        let sub = |s: &str| v.substitute(s);
        assert_eq!(sub("${a} $a ${b} $b ${s}").unwrap(), "2 2 3 3 hello");
        assert_eq!(
            sub("${d} $(1/3) $(1/3:%.3f) $(v_c/7)").unwrap(),
            "0.333333333333333 0.33333333333333331483 0.333 1"
        );
        assert_eq!(
            sub("'$a' \"$a\" \"\"\"$a\"\"\" $a'$a'").unwrap(),
            "'$a' \"$a\" \"\"\"$a\"\"\" 2'$a'"
        );
        assert_eq!(sub("${s}X$aY").unwrap(), "helloX2Y");
        assert_eq!(sub("$(2*(3+4))").unwrap(), "14");
        assert_eq!(sub("$(1e20)").unwrap(), "1e+20");
        assert!(sub("${nope}").is_err());
        assert!(sub("${a").is_err());
        assert!(sub("$(1+").is_err());
        assert!(sub("x $").is_err());
        assert!(sub("$z").is_err());
        assert!(sub("$(1:%d)").is_err());
        assert_eq!(sub("$(PI:%10.4f)").unwrap(), "    3.1416");
        assert_eq!(sub("$(1/8:%.2e)").unwrap(), "1.25e-01");
    }
}
