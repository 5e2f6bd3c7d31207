//! Reading GFX input files as a sequence of data lines.
//!
//! The rule (both files): a leading `!` is dropped (the thesis's appendix writes every
//! data line as `!   2500. 100000. ...`); the rest of the line up to the next `!` is the
//! data part. A line is a **data line** when its data part is non-empty and every
//! whitespace- or comma-separated token is a value: a Fortran number (`2500.`, `5.e-4`,
//! `1.0d3`), a logical (`T`, `F`, `.true.`, `.false.`) or a bracketed name (`[particle]`).
//! Every other line (blank, `! 3.2 Particles .....`, `! imat name`) is a comment.

use super::GfxError;

/// One value of a data line.
#[derive(Clone, Debug, PartialEq)]
pub enum Token {
    /// A number.
    Num(f64),
    /// A Fortran logical.
    Logical(bool),
    /// A bracketed name, without the brackets.
    Name(String),
}

/// A data line: its 1-based line number, its values and its data text.
#[derive(Clone, Debug, PartialEq)]
pub struct DataLine {
    /// 1-based line number in the file.
    pub line: usize,
    /// The values.
    pub tokens: Vec<Token>,
    /// The data part as written (for error messages).
    pub text: String,
}

/// Parses one token, or `None` when it is not a value.
fn token(s: &str) -> Option<Token> {
    if s.len() >= 2 && s.starts_with('[') && s.ends_with(']') {
        return Some(Token::Name(s[1..s.len() - 1].trim().to_string()));
    }
    match s.to_ascii_lowercase().as_str() {
        "t" | ".t." | ".true." | "true" => return Some(Token::Logical(true)),
        "f" | ".f." | ".false." | "false" => return Some(Token::Logical(false)),
        _ => {}
    }
    let fortran = s.replace(['d', 'D'], "e");
    fortran
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .map(Token::Num)
}

/// Classifies one line: its data tokens, or `None` for a comment.
pub fn classify(raw: &str) -> Option<(Vec<Token>, String)> {
    let s = raw.trim_start();
    let s = s.strip_prefix('!').unwrap_or(s);
    let data = s.split('!').next().unwrap_or("").trim();
    if data.is_empty() {
        return None;
    }
    let tokens: Option<Vec<Token>> = data
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .map(token)
        .collect();
    tokens.map(|t| (t, data.to_string()))
}

/// A cursor over the data lines of one file.
pub struct Reader {
    file: String,
    lines: Vec<DataLine>,
    pos: usize,
    last_line: usize,
}

impl Reader {
    /// Splits `text` (the contents of `file`) into data lines.
    pub fn new(text: &str, file: &str) -> Self {
        let lines: Vec<DataLine> = text
            .lines()
            .enumerate()
            .filter_map(|(i, raw)| {
                classify(raw).map(|(tokens, text)| DataLine {
                    line: i + 1,
                    tokens,
                    text,
                })
            })
            .collect();
        Reader {
            file: file.to_string(),
            lines,
            pos: 0,
            last_line: text.lines().count(),
        }
    }

    /// The file name used in messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The data lines not read yet.
    pub fn rest(&self) -> &[DataLine] {
        &self.lines[self.pos.min(self.lines.len())..]
    }

    /// An error at `line`.
    pub fn error(&self, line: usize, message: String) -> GfxError {
        GfxError {
            file: self.file.clone(),
            line,
            message,
        }
    }

    /// The next data line, which must hold at least `min` values described by `what`.
    pub fn next(&mut self, what: &str, min: usize) -> Result<DataLine, GfxError> {
        let Some(l) = self.lines.get(self.pos).cloned() else {
            return Err(self.error(
                self.last_line,
                format!(
                    "the file ends where {what} was expected (is it truncated? add the missing line)"
                ),
            ));
        };
        self.pos += 1;
        if l.tokens.len() < min {
            return Err(self.error(
                l.line,
                format!(
                    "expected {min} value(s) for {what}, found {} in `{}` (add the missing value(s))",
                    l.tokens.len(),
                    l.text
                ),
            ));
        }
        Ok(l)
    }

    /// The next line's first `n` values as numbers (extra values are ignored, as Fortran does).
    pub fn nums(&mut self, what: &str, n: usize) -> Result<(usize, Vec<f64>), GfxError> {
        let l = self.next(what, n)?;
        let mut out = Vec::with_capacity(n);
        for t in l.tokens.iter().take(n) {
            match t {
                Token::Num(v) => out.push(*v),
                _ => {
                    return Err(self.error(
                        l.line,
                        format!("expected numbers for {what}, found `{}`", l.text),
                    ))
                }
            }
        }
        Ok((l.line, out))
    }

    /// The next line's first number.
    pub fn num(&mut self, what: &str) -> Result<(usize, f64), GfxError> {
        self.nums(what, 1).map(|(l, v)| (l, v[0]))
    }

    /// The next line as `n` integers.
    pub fn ints(&mut self, what: &str, n: usize) -> Result<(usize, Vec<i64>), GfxError> {
        let (line, v) = self.nums(what, n)?;
        let mut out = Vec::with_capacity(n);
        for x in v {
            if x.fract() != 0.0 || x.abs() > 1e15 {
                return Err(self.error(
                    line,
                    format!("expected a whole number for {what}, found {x}"),
                ));
            }
            out.push(x as i64);
        }
        Ok((line, out))
    }

    /// The next line's first integer.
    pub fn int(&mut self, what: &str) -> Result<(usize, i64), GfxError> {
        self.ints(what, 1).map(|(l, v)| (l, v[0]))
    }

    /// The next line's logical (`T` or `F`).
    pub fn flag(&mut self, what: &str) -> Result<(usize, bool), GfxError> {
        let l = self.next(what, 1)?;
        match l.tokens[0] {
            Token::Logical(b) => Ok((l.line, b)),
            _ => Err(self.error(
                l.line,
                format!("expected T or F for {what}, found `{}`", l.text),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leading_bang_data_and_text_comments() {
        assert_eq!(
            classify("!      2500.      100000.   ! x").unwrap().0,
            vec![Token::Num(2500.0), Token::Num(1e5)]
        );
        assert!(classify("! 3.2 Particles .....").is_none());
        assert!(classify("!                   !  2 = defined below").is_none());
        assert!(classify("").is_none());
        assert_eq!(
            classify("!  1  [particle]").unwrap().0,
            vec![Token::Num(1.0), Token::Name("particle".into())]
        );
        assert_eq!(
            classify("T   ! spin").unwrap().0,
            vec![Token::Logical(true)]
        );
        assert_eq!(classify("1.5d-3").unwrap().0, vec![Token::Num(1.5e-3)]);
    }
}
