//! Readers for the original code's MATLAB-syntax files.
//!
//! * `X.m` (written by the authors' `svg_to_matlab`):
//!   `boundaryCurve{k} = [x, y; x, y; ...; ];` for `k = 1..N`, then
//!   `openCurve = [true false ...];` where `false` marks a closed path whose closing
//!   segment is not repeated. `%` starts a comment; other statements are ignored.
//! * `X_curves.m` (the preprocessed curves given to the C++ binary):
//!   `nCurves`, `N`, then for each curve `curve<i>`, `<n>` and one line `x y x y ...`.
//!
//! Errors are input errors naming the file and the line.

use std::path::Path;

use crate::geom::{Point, Stroke};
use crate::{Error, Result};

fn read_text(path: &Path) -> Result<(String, String)> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input_in(&file, format!("cannot read: {e}")))?;
    Ok((text, file))
}

/// Read an original `X.m` sketch file.
pub fn read_m(path: &Path) -> Result<Vec<Stroke>> {
    let (text, file) = read_text(path)?;
    read_m_str(&text, &file)
}

/// Read an original `X_curves.m` file (preprocessed curves, all open).
pub fn read_curves_m(path: &Path) -> Result<Vec<Stroke>> {
    let (text, file) = read_text(path)?;
    read_curves_m_str(&text, &file)
}

/// A cursor over the text that tracks line numbers and skips `%` comments.
struct Cursor<'a> {
    s: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Cursor<'a> {
    fn new(text: &'a str) -> Self {
        Cursor {
            s: text.as_bytes(),
            pos: 0,
            line: 1,
        }
    }

    fn peek(&self) -> Option<u8> {
        self.s.get(self.pos).copied()
    }

    fn bump(&mut self) -> Option<u8> {
        let c = self.peek()?;
        self.pos += 1;
        if c == b'\n' {
            self.line += 1;
        }
        Some(c)
    }

    /// Skip whitespace (newlines included when `newlines`), `...` continuations and
    /// comments.
    fn skip_ws(&mut self, newlines: bool) {
        while let Some(c) = self.peek() {
            match c {
                b' ' | b'\t' | b'\r' => {
                    self.bump();
                }
                b'\n' if newlines => {
                    self.bump();
                }
                b'%' => {
                    while let Some(c) = self.peek() {
                        if c == b'\n' {
                            break;
                        }
                        self.bump();
                    }
                }
                b'.' if self.s[self.pos..].starts_with(b"...") => {
                    while let Some(c) = self.bump() {
                        if c == b'\n' {
                            break;
                        }
                    }
                }
                _ => break,
            }
        }
    }

    fn ident(&mut self) -> &'a str {
        let start = self.pos;
        while let Some(c) = self.peek() {
            if c.is_ascii_alphanumeric() || c == b'_' {
                self.bump();
            } else {
                break;
            }
        }
        std::str::from_utf8(&self.s[start..self.pos]).unwrap_or("")
    }

    /// A token up to a delimiter (`,`, `;`, `]`, `}`, whitespace, `%`).
    fn token(&mut self) -> &'a str {
        let start = self.pos;
        while let Some(c) = self.peek() {
            if matches!(
                c,
                b',' | b';' | b']' | b'}' | b' ' | b'\t' | b'\r' | b'\n' | b'%'
            ) {
                break;
            }
            self.bump();
        }
        std::str::from_utf8(&self.s[start..self.pos]).unwrap_or("")
    }

    fn expect(&mut self, c: u8, file: &str, what: &str) -> Result<()> {
        self.skip_ws(true);
        if self.peek() == Some(c) {
            self.bump();
            Ok(())
        } else {
            Err(self.err(file, format!("expected '{}' {what}", c as char)))
        }
    }

    fn err(&self, file: &str, msg: impl std::fmt::Display) -> Error {
        Error::input_in(file, format!("line {}: {msg}", self.line))
    }

    /// Skip the rest of a statement (to `;` or the end of the line, outside brackets).
    fn skip_statement(&mut self) {
        let mut depth = 0i32;
        while let Some(c) = self.peek() {
            match c {
                b'[' | b'{' | b'(' => depth += 1,
                b']' | b'}' | b')' => depth -= 1,
                b';' | b'\n' if depth <= 0 => {
                    self.bump();
                    return;
                }
                b'%' => {
                    self.skip_ws(false);
                    continue;
                }
                _ => {}
            }
            self.bump();
        }
    }
}

fn parse_number(tok: &str) -> Option<f64> {
    tok.parse::<f64>().ok()
}

/// Parse a numeric matrix body after `[`, up to and including `]`: rows separated by `;`
/// or newlines, values by `,` or spaces.
fn parse_matrix(cur: &mut Cursor, file: &str, k: usize) -> Result<Vec<Point>> {
    let mut pts = Vec::new();
    let mut row: Vec<f64> = Vec::new();
    let row_line = |cur: &Cursor| cur.line;
    let mut line_of_row = row_line(cur);
    let finish_row = |row: &mut Vec<f64>, pts: &mut Vec<Point>, line: usize| -> Result<()> {
        match row.len() {
            0 => Ok(()),
            2 => {
                pts.push([row[0], row[1]]);
                row.clear();
                Ok(())
            }
            n => Err(Error::input_in(
                file,
                format!(
                    "line {line}: boundaryCurve{{{k}}}: a row has {n} values, expected 2 (x, y)"
                ),
            )),
        }
    };
    loop {
        cur.skip_ws(false);
        match cur.peek() {
            None => return Err(cur.err(file, format!("boundaryCurve{{{k}}}: missing ']'"))),
            Some(b']') => {
                cur.bump();
                finish_row(&mut row, &mut pts, line_of_row)?;
                return Ok(pts);
            }
            Some(b';') | Some(b'\n') => {
                cur.bump();
                finish_row(&mut row, &mut pts, line_of_row)?;
                line_of_row = cur.line;
            }
            Some(b',') => {
                cur.bump();
            }
            Some(_) => {
                if row.is_empty() {
                    line_of_row = cur.line;
                }
                let tok = cur.token();
                if tok.is_empty() {
                    let c = cur.peek().map(|c| c as char).unwrap_or(' ');
                    return Err(cur.err(file, format!("boundaryCurve{{{k}}}: unexpected '{c}'")));
                }
                let v = parse_number(tok).ok_or_else(|| {
                    cur.err(file, format!("boundaryCurve{{{k}}}: not a number: '{tok}'"))
                })?;
                row.push(v);
            }
        }
    }
}

/// Parse the text of an original `X.m` file; `file` names it in errors.
pub fn read_m_str(text: &str, file: &str) -> Result<Vec<Stroke>> {
    let mut cur = Cursor::new(text);
    let mut curves: Vec<Option<Vec<Point>>> = Vec::new();
    let mut open: Option<Vec<bool>> = None;
    let mut open_line = 0;
    loop {
        cur.skip_ws(true);
        let Some(c) = cur.peek() else { break };
        if c == b';' || c == b',' {
            cur.bump();
            continue;
        }
        if !(c.is_ascii_alphabetic() || c == b'_') {
            return Err(cur.err(file, format!("unexpected '{}'", c as char)));
        }
        let stmt_line = cur.line;
        let name = cur.ident();
        match name {
            "boundaryCurve" => {
                cur.expect(b'{', file, "after boundaryCurve")?;
                cur.skip_ws(true);
                let tok = cur.token();
                // Every index 1..=k must be assigned (each assignment takes more than 16
                // bytes), so a larger index is an error, not a huge allocation.
                let k: usize = tok
                    .parse()
                    .ok()
                    .filter(|&k| k >= 1 && k <= text.len() / 16 + 1)
                    .ok_or_else(|| cur.err(file, format!("bad curve index '{tok}'")))?;
                cur.expect(b'}', file, "after the curve index")?;
                cur.expect(b'=', file, "in the boundaryCurve assignment")?;
                cur.expect(b'[', file, "to open the boundaryCurve matrix")?;
                let pts = parse_matrix(&mut cur, file, k)?;
                if curves.len() < k {
                    curves.resize(k, None);
                }
                if curves[k - 1].is_some() {
                    return Err(Error::input_in(
                        file,
                        format!("line {stmt_line}: boundaryCurve{{{k}}} assigned twice"),
                    ));
                }
                curves[k - 1] = Some(pts);
                cur.skip_ws(false);
                if cur.peek() == Some(b';') {
                    cur.bump();
                }
            }
            "openCurve" => {
                open_line = stmt_line;
                cur.expect(b'=', file, "in the openCurve assignment")?;
                cur.expect(b'[', file, "to open the openCurve list")?;
                let mut flags = Vec::new();
                loop {
                    cur.skip_ws(true);
                    match cur.peek() {
                        None => return Err(cur.err(file, "openCurve: missing ']'")),
                        Some(b']') => {
                            cur.bump();
                            break;
                        }
                        Some(b',') | Some(b';') => {
                            cur.bump();
                        }
                        Some(_) => {
                            let tok = cur.token();
                            let v = match tok {
                                "true" | "1" => true,
                                "false" | "0" => false,
                                _ => {
                                    return Err(cur.err(
                                        file,
                                        format!("openCurve: expected true or false, got '{tok}'"),
                                    ))
                                }
                            };
                            flags.push(v);
                        }
                    }
                }
                open = Some(flags);
                cur.skip_ws(false);
                if cur.peek() == Some(b';') {
                    cur.bump();
                }
            }
            _ => cur.skip_statement(),
        }
    }
    if let Some(k) = curves.iter().position(|c| c.is_none()) {
        return Err(Error::input_in(
            file,
            format!("boundaryCurve{{{}}} is missing", k + 1),
        ));
    }
    if curves.is_empty() {
        return Err(Error::input_in(
            file,
            "no boundaryCurve{k} assignment found",
        ));
    }
    if let Some(flags) = &open {
        if flags.len() != curves.len() {
            return Err(Error::input_in(
                file,
                format!(
                    "line {open_line}: openCurve has {} entries for {} curves",
                    flags.len(),
                    curves.len()
                ),
            ));
        }
    }
    Ok(curves
        .into_iter()
        .enumerate()
        .map(|(i, pts)| Stroke {
            points: pts.unwrap_or_default(),
            closed: open.as_ref().is_some_and(|f| !f[i]),
            cluster: -1,
        })
        .collect())
}

/// Parse the text of an original `X_curves.m` file; `file` names it in errors.
pub fn read_curves_m_str(text: &str, file: &str) -> Result<Vec<Stroke>> {
    // Non-empty lines with their 1-based numbers.
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let last_line = text.lines().count().max(1);
    let mut next = |what: &str| -> Result<(usize, &str)> {
        lines.next().ok_or_else(|| {
            Error::input_in(
                file,
                format!("line {last_line}: unexpected end of file, expected {what}"),
            )
        })
    };
    let (ln, head) = next("'nCurves'")?;
    if head != "nCurves" {
        return Err(Error::input_in(
            file,
            format!("line {ln}: expected 'nCurves', got '{head}'"),
        ));
    }
    let (ln, n) = next("the number of curves")?;
    let n: usize = n.parse().map_err(|_| {
        Error::input_in(
            file,
            format!("line {ln}: expected the number of curves, got '{n}'"),
        )
    })?;
    if n == 0 {
        return Err(Error::input_in(
            file,
            format!("line {ln}: no curves (nCurves = 0)"),
        ));
    }
    let mut out = Vec::with_capacity(n.min(1 << 20));
    for i in 1..=n {
        let (ln, name) = next(&format!("'curve{i}'"))?;
        if name != format!("curve{i}") {
            return Err(Error::input_in(
                file,
                format!("line {ln}: expected 'curve{i}', got '{name}'"),
            ));
        }
        let (ln, m) = next("the number of points")?;
        let m: usize = m.parse().map_err(|_| {
            Error::input_in(
                file,
                format!("line {ln}: curve{i}: expected the number of points, got '{m}'"),
            )
        })?;
        let mut pts = Vec::with_capacity(m.min(1 << 16));
        if m > 0 {
            let (ln, data) = next("the coordinates")?;
            let mut vals = Vec::with_capacity(2 * m.min(1 << 16));
            for tok in data.split_ascii_whitespace() {
                let v = parse_number(tok).ok_or_else(|| {
                    Error::input_in(file, format!("line {ln}: curve{i}: not a number: '{tok}'"))
                })?;
                vals.push(v);
            }
            if vals.len() % 2 != 0 || vals.len() / 2 != m {
                return Err(Error::input_in(
                    file,
                    format!(
                        "line {ln}: curve{i}: {} values, expected {} (2 x {m})",
                        vals.len(),
                        m.saturating_mul(2)
                    ),
                ));
            }
            pts.extend(vals.chunks_exact(2).map(|c| [c[0], c[1]]));
        }
        out.push(Stroke::open(pts));
    }
    if let Some((ln, extra)) = lines.next() {
        return Err(Error::input_in(
            file,
            format!(
                "line {ln}: unexpected content after {n} curves: '{}'",
                extra.chars().take(40).collect::<String>()
            ),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_m() {
        let text = "% a comment\nboundaryCurve{1} = [1, 2; 3, 4.5; ];\nboundaryCurve{2} = [0, 0; 1e1, -2;\n 5, 5];\nopenCurve = [true false];\n";
        let s = read_m_str(text, "x.m").unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].points, vec![[1., 2.], [3., 4.5]]);
        assert!(!s[0].closed);
        assert_eq!(s[1].points, vec![[0., 0.], [10., -2.], [5., 5.]]);
        assert!(s[1].closed);
        // no openCurve: all open
        let s = read_m_str("boundaryCurve{1} = [1, 2; 3, 4];", "x.m").unwrap();
        assert!(!s[0].closed);
    }

    #[test]
    fn m_errors_name_file_and_line() {
        let e = read_m_str("boundaryCurve{1} = [1, 2;\n 3, abc; ];", "x.m").unwrap_err();
        assert!(e.is_input());
        assert_eq!(
            e.to_string(),
            "x.m: line 2: boundaryCurve{1}: not a number: 'abc'"
        );
        let e = read_m_str("boundaryCurve{1} = [1, 2, 3];", "x.m").unwrap_err();
        assert!(e.to_string().contains("line 1"), "{e}");
        let e = read_m_str("boundaryCurve{2} = [1, 2];", "x.m").unwrap_err();
        assert!(e.to_string().contains("boundaryCurve{1} is missing"), "{e}");
        let e = read_m_str(
            "boundaryCurve{1} = [1, 2];\nopenCurve = [true false];",
            "x.m",
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("line 2: openCurve has 2 entries for 1 curves"),
            "{e}"
        );
        let e = read_m_str("boundaryCurve{1} = [1, 2", "x.m").unwrap_err();
        assert!(e.to_string().contains("missing ']'"), "{e}");
        assert!(read_m_str("", "x.m").is_err());
        assert!(read_m(Path::new("/nonexistent/file.m"))
            .unwrap_err()
            .is_input());
    }

    #[test]
    fn reads_curves_m() {
        let text = "nCurves\n2\ncurve1\n2\n1.5 2 3 4\ncurve2\n3\n0 0 1 1 2 0\n";
        let s = read_curves_m_str(text, "c.m").unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].points, vec![[1.5, 2.], [3., 4.]]);
        assert_eq!(s[1].points.len(), 3);
        let e = read_curves_m_str("nCurves\n1\ncurve1\n2\n1 2 3\n", "c.m").unwrap_err();
        assert_eq!(
            e.to_string(),
            "c.m: line 5: curve1: 3 values, expected 4 (2 x 2)"
        );
        let e = read_curves_m_str("nCurves\n2\ncurve1\n1\n1 2\n", "c.m").unwrap_err();
        assert!(e.to_string().contains("unexpected end of file"), "{e}");
        let e = read_curves_m_str("nCurves\n1\ncurveX\n1\n1 2\n", "c.m").unwrap_err();
        assert!(e.to_string().contains("line 3: expected 'curve1'"), "{e}");
        let e = read_curves_m_str("nCurves\nx\n", "c.m").unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
    }
}
