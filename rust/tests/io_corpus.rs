//! Every `.svg` and `.scap` file of the shared corpus (`../shared/sketches/*/`) must load,
//! with the stroke count, bounding box and (for `.scap`) cluster count given by the
//! tables of the folder's `SOURCE.md`. The tables are parsed here, not copied.
//!
//! Without `../shared/sketches` (a clean clone) the test prints a note and passes.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use alphacontours::io::read_path;

/// Bounding boxes in the tables have one decimal; flattening may differ slightly.
const BBOX_TOL: f64 = 0.5;

#[derive(Debug, Clone)]
struct Row {
    strokes: usize,
    bbox: [f64; 4],
    clusters: Option<usize>,
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/sketches")
}

fn cells(line: &str) -> Vec<String> {
    let t = line.trim();
    let t = t.strip_prefix('|').unwrap_or(t);
    let t = t.strip_suffix('|').unwrap_or(t);
    t.split('|').map(|c| c.trim().to_string()).collect()
}

/// Numbers in a cell such as `(154, 381.2) – (1947.3, 3000.2)` (the separator is an
/// en dash, so `-` only ever is a sign).
fn numbers(cell: &str) -> Vec<f64> {
    cell.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter(|t| !t.is_empty() && *t != "-")
        .map(|t| {
            t.parse::<f64>()
                .unwrap_or_else(|_| panic!("bad number '{t}' in '{cell}'"))
        })
        .collect()
}

/// The file tables of one `SOURCE.md`: rows whose first cell is a file name, in tables
/// whose header has a `strokes` and a `bbox...` column.
fn parse_source_md(text: &str) -> BTreeMap<String, Row> {
    let mut rows = BTreeMap::new();
    let mut cols: Option<(usize, usize, Option<usize>)> = None;
    for line in text.lines() {
        if !line.trim_start().starts_with('|') {
            cols = None;
            continue;
        }
        let c = cells(line);
        if c.iter().all(|x| x.chars().all(|ch| ch == '-' || ch == ':')) {
            continue; // |---|---|
        }
        match cols {
            None => {
                let find = |p: &str| c.iter().position(|x| x.to_lowercase().starts_with(p));
                if let (Some(s), Some(b)) = (find("strokes"), find("bbox")) {
                    cols = Some((s, b, find("clusters")));
                }
            }
            Some((s, b, k)) => {
                let bb = numbers(&c[b]);
                assert_eq!(bb.len(), 4, "bbox cell '{}' of {}", c[b], c[0]);
                let row = Row {
                    strokes: c[s]
                        .parse()
                        .unwrap_or_else(|_| panic!("strokes cell of {}", c[0])),
                    bbox: [bb[0], bb[1], bb[2], bb[3]],
                    clusters: k.and_then(|k| c.get(k)).and_then(|x| x.parse().ok()),
                };
                rows.insert(c[0].clone(), row);
            }
        }
    }
    rows
}

#[test]
fn every_corpus_svg_and_scap_matches_source_tables() {
    let root = corpus_dir();
    if !root.is_dir() {
        eprintln!("note: {} not found; corpus test skipped", root.display());
        return;
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("SOURCE.md").is_file())
        .collect();
    dirs.sort();
    assert!(!dirs.is_empty(), "no SOURCE.md under {}", root.display());

    let mut failures = Vec::new();
    let mut checked = 0;
    for dir in &dirs {
        let table = parse_source_md(&std::fs::read_to_string(dir.join("SOURCE.md")).unwrap());
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("svg" | "scap")))
            .collect();
        files.sort();
        for f in files {
            let name = f.file_name().unwrap().to_string_lossy().to_string();
            let Some(row) = table.get(&name) else {
                failures.push(format!("{name}: no row in {}/SOURCE.md", dir.display()));
                continue;
            };
            checked += 1;
            let strokes = match read_path(&f) {
                Ok(s) => s,
                Err(e) => {
                    failures.push(format!("{name}: failed to load: {e}"));
                    continue;
                }
            };
            if strokes.len() != row.strokes {
                failures.push(format!(
                    "{name}: {} strokes, table says {}",
                    strokes.len(),
                    row.strokes
                ));
            }
            let mut bb = [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ];
            let mut n_points = 0;
            for s in &strokes {
                assert!(!s.points.is_empty(), "{name}: empty stroke");
                assert!(
                    s.points.windows(2).all(|w| w[0] != w[1]),
                    "{name}: duplicate points"
                );
                if s.closed {
                    assert!(s.points.len() >= 3 && s.points.first() != s.points.last());
                }
                for p in &s.points {
                    assert!(
                        p[0].is_finite() && p[1].is_finite(),
                        "{name}: non-finite point"
                    );
                    bb = [
                        bb[0].min(p[0]),
                        bb[1].min(p[1]),
                        bb[2].max(p[0]),
                        bb[3].max(p[1]),
                    ];
                }
                n_points += s.points.len();
            }
            let dev = (0..4)
                .map(|i| (bb[i] - row.bbox[i]).abs())
                .fold(0.0, f64::max);
            if dev > BBOX_TOL {
                failures.push(format!(
                    "{name}: bbox ({:.2}, {:.2}) - ({:.2}, {:.2}), table ({}, {}) - ({}, {})",
                    bb[0], bb[1], bb[2], bb[3], row.bbox[0], row.bbox[1], row.bbox[2], row.bbox[3]
                ));
            }
            if name.ends_with(".scap") {
                if strokes.iter().any(|s| s.closed) {
                    failures.push(format!("{name}: .scap strokes must be open"));
                }
                if let Some(k) = row.clusters {
                    let ids: BTreeSet<i64> = strokes.iter().map(|s| s.cluster).collect();
                    if ids.len() != k {
                        failures.push(format!("{name}: {} clusters, table says {k}", ids.len()));
                    }
                }
            }
            println!(
                "{name}: {} strokes ({} closed), {n_points} points, bbox ({:.2}, {:.2}) - ({:.2}, {:.2})",
                strokes.len(),
                strokes.iter().filter(|s| s.closed).count(),
                bb[0],
                bb[1],
                bb[2],
                bb[3]
            );
        }
    }
    println!("checked {checked} corpus files");
    assert!(
        failures.is_empty(),
        "{} problem(s):\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(checked > 0);
}
