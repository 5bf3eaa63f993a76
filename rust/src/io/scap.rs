//! `.scap` reader (StrokeAggregator / StrokeStrip text format).
//!
//! # Format
//! ```text
//! #<width> <height>          canvas size (header, first non-blank line)
//! @<thickness>               global stroke width (optional)
//! {
//!     #<stroke_id> <cluster_id>
//!     @<thickness>           optional per-stroke width
//!     <x> <y> <pressure>     one sample per line
//!     ...
//! }
//! { ... }
//! #154 [0, 18) --> #280      annotations after (or between) the blocks: ignored
//! ```
//! Fields are separated by tabs or spaces (any run of whitespace); lines may end in
//! `\n` or `\r\n`, the last one may lack its newline; blank lines are ignored anywhere.
//! Lines starting with `#` or `@` outside a block, after the header, are ignored
//! (stroke-cut annotations, thickness). The pressure field may be missing; canvas size,
//! thicknesses, stroke ids and pressure are validated but not returned.
//!
//! # Output
//! One open [`Stroke`] per block, in file order, with `cluster` set to the block's
//! cluster id (`-1` if the id line has no cluster field). Coordinates are the file's
//! (sketch units, y down). Exact consecutive duplicate samples are removed. A block
//! without samples yields no stroke. A file without any stroke is an error.
//!
//! # Errors
//! [`Error::Input`] naming the file and the 1-based line: missing header, a sample or
//! id line outside `{}`, `{` inside a block, `}` without `{`, a block not closed at the
//! end of the file (truncated file), a block without its `#<stroke_id> <cluster_id>`
//! line, non-numeric or non-finite fields, wrong field counts.

use std::path::Path;

use crate::geom::{Point, Stroke};
use crate::{Error, Result};

/// Read the strokes of a `.scap` file.
pub fn read_scap(path: &Path) -> Result<Vec<Stroke>> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path)
        .map_err(|e| Error::input_in(&file, format!("cannot read .scap file: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::input_in(
            &file,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    read_scap_str(&text, &file)
}

/// A stroke block being read.
struct Block {
    /// Line of the opening `{`.
    open_line: usize,
    /// Cluster id, once the `#` line has been read.
    cluster: Option<i64>,
    points: Vec<Point>,
}

/// Read the strokes of `.scap` text. `file` is only used in error messages (may be empty).
pub fn read_scap_str(text: &str, file: &str) -> Result<Vec<Stroke>> {
    let err = |line: usize, msg: String| Error::input_in(file, format!("line {line}: {msg}"));
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);

    let mut strokes = Vec::new();
    let mut header = false;
    let mut block: Option<Block> = None;
    let mut last_line = 0;

    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        last_line = n;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if !header {
            let Some(rest) = line.strip_prefix('#') else {
                return Err(err(
                    n,
                    format!(
                        "expected the header '#<width> <height>', found '{}'",
                        short(line)
                    ),
                ));
            };
            let f = numbers(rest, n, &err)?;
            if f.len() != 2 {
                return Err(err(
                    n,
                    format!(
                        "header must be '#<width> <height>', found '{}'",
                        short(line)
                    ),
                ));
            }
            header = true;
            continue;
        }
        match block.as_mut() {
            None => {
                if line == "{" {
                    block = Some(Block {
                        open_line: n,
                        cluster: None,
                        points: Vec::new(),
                    });
                } else if line.starts_with('#') {
                    // stroke-cut annotation such as `#154 [0, 18) --> #280`
                } else if let Some(rest) = line.strip_prefix('@') {
                    thickness(rest, n, &err)?;
                } else if line == "}" {
                    return Err(err(n, "'}' without a matching '{'".into()));
                } else {
                    return Err(err(
                        n,
                        format!("unexpected '{}' outside a stroke block {{ }}", short(line)),
                    ));
                }
            }
            Some(b) => {
                if line == "}" {
                    let b = block.take().expect("inside a block");
                    if b.cluster.is_none() {
                        return Err(err(
                            n,
                            "stroke block without its '#<stroke_id> <cluster_id>' line".into(),
                        ));
                    }
                    let mut points = b.points;
                    points.dedup();
                    if !points.is_empty() {
                        strokes.push(Stroke {
                            points,
                            closed: false,
                            cluster: b.cluster.unwrap_or(-1),
                        });
                    }
                } else if line == "{" {
                    return Err(err(
                        n,
                        format!(
                            "'{{' inside the stroke block opened at line {} (missing '}}'?)",
                            b.open_line
                        ),
                    ));
                } else if let Some(rest) = line.strip_prefix('#') {
                    if b.cluster.is_some() || !b.points.is_empty() {
                        return Err(err(
                            n,
                            format!(
                                "unexpected '{}' inside a stroke block (missing '}}'?)",
                                short(line)
                            ),
                        ));
                    }
                    let mut f = rest.split_whitespace();
                    let id = f
                        .next()
                        .ok_or_else(|| err(n, "empty stroke id line '#'".into()))?;
                    integer(id, n, &err)?;
                    let cluster = match f.next() {
                        Some(c) => integer(c, n, &err)?,
                        None => -1,
                    };
                    if let Some(extra) = f.next() {
                        return Err(err(
                            n,
                            format!(
                                "unexpected field '{}' after '#<stroke_id> <cluster_id>'",
                                short(extra)
                            ),
                        ));
                    }
                    b.cluster = Some(cluster);
                } else if let Some(rest) = line.strip_prefix('@') {
                    thickness(rest, n, &err)?;
                } else {
                    if b.cluster.is_none() {
                        return Err(err(
                            n,
                            "sample before the block's '#<stroke_id> <cluster_id>' line".into(),
                        ));
                    }
                    let f = numbers(line, n, &err)?;
                    if !(2..=3).contains(&f.len()) {
                        return Err(err(
                            n,
                            format!(
                                "expected a sample '<x> <y> <pressure>', found {} field(s)",
                                f.len()
                            ),
                        ));
                    }
                    b.points.push([f[0], f[1]]);
                }
            }
        }
    }
    if let Some(b) = block {
        return Err(err(
            last_line,
            format!(
                "file ends inside the stroke block opened at line {} (missing '}}'; truncated file?)",
                b.open_line
            ),
        ));
    }
    if !header {
        return Err(Error::input_in(
            file,
            "empty .scap file (no '#<width> <height>' header)",
        ));
    }
    if strokes.is_empty() {
        return Err(Error::input_in(
            file,
            "no strokes found (no '{ ... }' block with samples)",
        ));
    }
    Ok(strokes)
}

/// At most 40 characters of `s`, for error messages.
fn short(s: &str) -> String {
    if s.chars().count() <= 40 {
        s.to_string()
    } else {
        format!("{}...", s.chars().take(40).collect::<String>())
    }
}

/// Whitespace-separated finite numbers.
fn numbers(s: &str, line: usize, err: &impl Fn(usize, String) -> Error) -> Result<Vec<f64>> {
    s.split_whitespace()
        .map(|t| match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(err(line, format!("non-finite number '{}'", short(t)))),
            Err(_) => Err(err(line, format!("bad number '{}'", short(t)))),
        })
        .collect()
}

fn integer(t: &str, line: usize, err: &impl Fn(usize, String) -> Error) -> Result<i64> {
    t.parse::<i64>()
        .map_err(|_| err(line, format!("bad integer id '{}'", short(t))))
}

fn thickness(s: &str, line: usize, err: &impl Fn(usize, String) -> Error) -> Result<()> {
    let f = numbers(s, line, err)?;
    if f.len() != 1 {
        return Err(err(
            line,
            format!("expected '@<thickness>', found '@{}'", short(s.trim())),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = "#593\t394\n@1\n{\n\t#1\t0\n\t@1\n\t340\t72.5\t0\n\t341.149\t73.8188\t0\n}\n{\n\t#7\t5\n\t1\t2\t0\n\t1\t2\t0\n\t3\t4\t0.5\n\t1\t2\t0\n}\n";

    #[test]
    fn reads_blocks_with_clusters() {
        let s = read_scap_str(SAMPLE, "a.scap").unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].points, vec![[340.0, 72.5], [341.149, 73.8188]]);
        assert_eq!(s[0].cluster, 0);
        assert!(!s[0].closed && !s[1].closed);
        // exact consecutive duplicates removed, non-consecutive repeats kept
        assert_eq!(s[1].points, vec![[1.0, 2.0], [3.0, 4.0], [1.0, 2.0]]);
        assert_eq!(s[1].cluster, 5);
    }

    #[test]
    fn tolerates_annotations_crlf_spaces_and_missing_final_newline() {
        let with_ann = format!("{SAMPLE}\n#154 [0, 18) --> #280\n#155 [3, 9) --> #281");
        assert_eq!(
            read_scap_str(&with_ann, "").unwrap(),
            read_scap_str(SAMPLE, "").unwrap()
        );
        let crlf = SAMPLE.replace('\n', "\r\n");
        assert_eq!(
            read_scap_str(&crlf, "").unwrap(),
            read_scap_str(SAMPLE, "").unwrap()
        );
        let spaces = SAMPLE.replace('\t', "  ");
        assert_eq!(
            read_scap_str(&spaces, "").unwrap(),
            read_scap_str(SAMPLE, "").unwrap()
        );
        let no_nl = SAMPLE.trim_end();
        assert_eq!(
            read_scap_str(no_nl, "").unwrap(),
            read_scap_str(SAMPLE, "").unwrap()
        );
        // no global thickness, float canvas size, pressure missing, blank lines, empty block
        let s = read_scap_str("\n#100.5 80\n\n{\n#3 -1\n1 1\n\n2 2\n}\n{\n#4 2\n}\n", "").unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].cluster, -1);
        // id line without cluster field
        let s = read_scap_str("#1 1\n{\n#3\n1 1 0\n}\n", "").unwrap();
        assert_eq!(s[0].cluster, -1);
    }

    fn err(text: &str) -> String {
        let e = read_scap_str(text, "bad.scap").unwrap_err();
        assert!(e.is_input());
        let m = e.to_string();
        assert!(m.starts_with("bad.scap: "), "{m}");
        m
    }

    #[test]
    fn errors_name_the_line() {
        // truncated: last block not closed
        let m = err("#10 10\n@1\n{\n#0 0\n1 1 0\n2 2 0\n");
        assert!(
            m.contains("line 6:") && m.contains("opened at line 3") && m.contains("missing '}'"),
            "{m}"
        );
        // missing '}' between blocks
        let m = err("#10 10\n{\n#0 0\n1 1 0\n{\n#1 0\n1 1 0\n}\n");
        assert!(m.contains("line 5:") && m.contains("'{' inside"), "{m}");
        let m = err("#10 10\n{\n#0 0\n1 1 0\n#1 0\n1 1 0\n}\n");
        assert!(m.contains("line 5:") && m.contains("missing '}'"), "{m}");
        // missing '{'
        let m = err("#10 10\n#0 0\n1 1 0\n}\n");
        assert!(
            m.contains("line 3:") && m.contains("outside a stroke block"),
            "{m}"
        );
        let m = err("#10 10\n}\n");
        assert!(
            m.contains("line 2:") && m.contains("without a matching '{'"),
            "{m}"
        );
        // bad numbers
        let m = err("#10 10\n{\n#0 0\n1 1x 0\n}\n");
        assert!(m.contains("line 4: bad number '1x'"), "{m}");
        let m = err("#10 10\n{\n#0 0\n1 nan 0\n}\n");
        assert!(m.contains("line 4: non-finite number 'nan'"), "{m}");
        let m = err("#10 10\n{\n#0 c\n1 1 0\n}\n");
        assert!(m.contains("line 3: bad integer id 'c'"), "{m}");
        let m = err("#10 10\n{\n#0 0\n1 1 0 4\n}\n");
        assert!(m.contains("line 4:") && m.contains("4 field(s)"), "{m}");
        let m = err("#10 10\n{\n#0 0\n1\n}\n");
        assert!(m.contains("line 4:"), "{m}");
        let m = err("#10 10\n@x\n");
        assert!(m.contains("line 2: bad number 'x'"), "{m}");
        // block without id line
        let m = err("#10 10\n{\n1 1 0\n}\n");
        assert!(
            m.contains("line 3:") && m.contains("#<stroke_id> <cluster_id>"),
            "{m}"
        );
        // header
        let m = err("{\n#0 0\n1 1 0\n}\n");
        assert!(m.contains("line 1:") && m.contains("header"), "{m}");
        let m = err("#10\n");
        assert!(m.contains("line 1:") && m.contains("header"), "{m}");
        assert!(err("").contains("empty"));
        assert!(err("#10 10\n@1\n").contains("no strokes"));
    }

    #[test]
    fn read_scap_file_errors() {
        let e = read_scap(Path::new("/nonexistent/x.scap")).unwrap_err();
        assert!(
            e.is_input()
                && e.to_string()
                    .starts_with("/nonexistent/x.scap: cannot read"),
            "{e}"
        );
        let dir =
            std::env::temp_dir().join(format!("alphacontours-scap-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("bin.scap");
        std::fs::write(&f, b"#10 10\n{\n#0 0\n\xff\xfe 1 0\n}\n").unwrap();
        let e = read_scap(&f).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("UTF-8"), "{e}");
        std::fs::write(&f, SAMPLE).unwrap();
        assert_eq!(read_scap(&f).unwrap().len(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
