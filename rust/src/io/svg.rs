//! SVG reader: every stroked subpath of a drawing becomes one [`Stroke`].
//!
//! # Parsing
//! The file is parsed by [`usvg`] (XML via `roxmltree`, CSS `<style>` sheets and `class`
//! selectors, `style="..."` attributes, presentation attributes and inheritance,
//! `<use>`, nested `<svg>`, every path command of the SVG grammar including arcs and
//! packed numbers, and the conversion of `<line>`, `<polyline>`, `<polygon>`, `<rect>`,
//! `<circle>` and `<ellipse>` to paths). This module only reads the root element's
//! attributes itself (and declares the SVG namespace when a root `<svg>` lacks it).
//!
//! # What is a stroke
//! A shape element is a stroke when, after CSS and inheritance are resolved, it has a
//! stroke paint (`stroke` other than `none`, positive `stroke-width`) and it is rendered:
//! elements with `display:none` (and everything inside one), `visibility:hidden`,
//! invisible ones (`opacity="0"` on the element or a group around it, `stroke-opacity="0"`,
//! `stroke="transparent"` or any stroke colour with alpha 0),
//! elements in `<defs>` that are never `<use>`d, clip paths and masks are not strokes.
//! A filled shape without a stroke is NOT a stroke (e.g. the white `<rect
//! class="background">` of svgwrite exports, or a `background-color` on the root);
//! `fill` is otherwise ignored (Illustrator's `fill:#FFFFFF; stroke:#000` paths are
//! strokes). Every stroked shape of the corpus files in `shared/sketches` has an explicit
//! stroke paint, so the default SVG style (black fill, no stroke) never has to be
//! reinterpreted. `<text>` and `<image>` are ignored; an image reference (`href`,
//! `xlink:href`: a path, a URL or a data URL) is never opened or decoded, so reading an
//! SVG reads that one file and nothing else. Marker contents are expanded by
//! usvg and read like any other stroked shape.
//!
//! Each subpath of a stroked element (each `M`/`m`, and the implicit new subpath that a
//! drawing command after `Z` starts) is one stroke. A subpath ending in `Z`/`z`, and every
//! `<polygon>`, `<rect>`, `<circle>` and `<ellipse>`, is a closed stroke
//! (`closed = true`; the first point is not repeated at the end). A subpath made of a
//! lone `M` (no drawing command) is not a stroke. Strokes keep document (drawing) order.
//!
//! # Coordinates
//! Points are in the sketch's own user units: the coordinates written in the file with
//! every element and group `transform` applied (including those of nested `<svg>` and
//! `<use>`), but WITHOUT the root element's viewBox → viewport mapping (and without a
//! `transform` on the root `<svg>` itself, which SVG 2 applies in viewport space), so a
//! drawing with `viewBox="0 0 800 800" width="400"` still has coordinates in
//! `[0, 800]`. The y axis points down, as in the file. usvg stores geometry and
//! transforms as `f32`: input coordinates carry a relative rounding error of about
//! `6e-8` (≤ 1.2e-4 units for |x| < 2048). Relative commands are accumulated in `f64`
//! before that rounding, so endpoints that coincide in the file (e.g. `M10,10` and the
//! end of `M0,0 l3.3,3.3 l6.7,6.7`) come out equal except in the rare case where the
//! `f64` values straddle an `f32` rounding boundary.
//!
//! # Flattening
//! Straight segments (`L`, `H`, `V`, polyline/polygon edges, the closing edge of `Z`)
//! are kept as their vertices, never subdivided. Quadratic and cubic Béziers are
//! flattened after the transform is applied, by adaptive de Casteljau subdivision until
//! every piece deviates from its chord by at most [`MAX_DEVIATION`] and is at most
//! [`MAX_SEGMENT`] long (both bounds are guaranteed: the curve lies in the convex hull of
//! its control points, and a chord is never longer than the control polygon). Elliptic
//! arcs (`A`, circles, ellipses, rounded rects) are first converted to cubics by usvg
//! (kurbo, tolerance 0.1 in the element's own units; in practice ≈ `2.7e-4 × radius`,
//! e.g. 0.027 for a radius of 100), then flattened as above.
//!
//! Exact consecutive duplicate points are removed. A stroke whose points all coincide
//! (zero-length subpath such as `M5 5 L5 5` or `M5 5 Z`) is kept with a single point;
//! the preprocessing stage reports and drops such strokes. A closed stroke with fewer
//! than three distinct points is returned as open (same point set). usvg drops elements
//! whose transform is not invertible (`scale(0)`, `matrix(0 0 0 0 0 0)`) or not finite,
//! and ignores an unparsable `transform` attribute (`scale(NaN)`) as SVG prescribes;
//! non-finite coordinates after the transforms are an input error.
//!
//! # Encoding
//! UTF-8 (a byte-order mark is allowed), UTF-16 (with a byte-order mark, or starting
//! with `<?xml`), and ISO-8859-1, windows-1252 or US-ASCII declared in the XML
//! declaration (`<?xml version="1.0" encoding="ISO-8859-1"?>`); see [`decode_svg`].
//!
//! # Errors
//! All errors are [`Error::Input`] naming the file: unreadable file or undeclared
//! non-UTF-8 text, malformed XML (with the parser's message and position), a root element that is not
//! `<svg>`, a drawing without any stroke, non-finite coordinates, or a drawing that would
//! flatten to more than [`MAX_POINTS`] points.

use std::path::Path;

use usvg::roxmltree;
use usvg::tiny_skia_path::{self, PathSegment};

use crate::geom::{Point, Stroke};
use crate::{Error, Result};

mod affine;
mod encoding;

use affine::Affine;

pub use encoding::decode_svg;

/// Maximum distance (sketch units) between a flattened Bézier and its polyline.
pub const MAX_DEVIATION: f64 = 0.01;
/// Maximum length (sketch units) of a polyline edge produced by flattening a Bézier.
/// Straight segments of the file are not subdivided.
pub const MAX_SEGMENT: f64 = 0.25;
/// Upper bound on the total number of points of one drawing (guards against absurd
/// transforms that would make flattening at [`MAX_SEGMENT`] run out of memory).
pub const MAX_POINTS: usize = 10_000_000;

/// Deepest de Casteljau subdivision of one Bézier (2^30 pieces; never reached unless
/// the curve is absurdly large, in which case [`MAX_POINTS`] stops the reader).
const MAX_DEPTH: u32 = 30;

const SVG_NS: &str = "http://www.w3.org/2000/svg";

/// Read the strokes of an SVG file (see the module documentation for the conventions).
pub fn read_svg(path: &Path) -> Result<Vec<Stroke>> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path)
        .map_err(|e| Error::input_in(&file, format!("cannot read SVG file: {e}")))?;
    if bytes.starts_with(&[0x1f, 0x8b]) {
        return Err(Error::input_in(
            &file,
            "gzip-compressed SVG (.svgz) is not supported; decompress it first",
        ));
    }
    let text = decode_svg(bytes, &file)?;
    read_svg_str(&text, &file)
}

/// Read the strokes of SVG text. `file` is only used in error messages (may be empty).
pub fn read_svg_str(text: &str, file: &str) -> Result<Vec<Stroke>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let parse = |t| {
        let xml_opt = roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        };
        roxmltree::Document::parse_with_options(t, xml_opt)
            .map_err(|e| Error::input_in(file, format!("malformed SVG (XML error: {e})")))
    };
    let fixed: String;
    let mut doc = parse(text)?;
    // A root `<svg>` without the SVG namespace would be ignored element by element by
    // usvg (and by browsers); accept it by declaring the namespace.
    if let Some(at) = missing_namespace(&doc, text) {
        fixed = format!("{} xmlns=\"{SVG_NS}\"{}", &text[..at], &text[at..]);
        doc = parse(&fixed)?;
    }
    let root = doc.root_element();
    if root.tag_name().name() != "svg" || root.tag_name().namespace() != Some(SVG_NS) {
        return Err(Error::input_in(
            file,
            format!(
                "not an SVG document (root element is <{}>, expected <svg>)",
                root.tag_name().name()
            ),
        ));
    }

    if let Some((attr, number, bound)) = f32_overflow(&doc) {
        let why = if bound < f32::MAX as f64 {
            format!("|x| <= {bound:e} in attributes with elliptic arcs, which the SVG parser converts at a fixed tolerance")
        } else {
            "the SVG parser works in f32: |x| <= 3.4e38".to_string()
        };
        return Err(Error::input_in(
            file,
            format!("number {number} in attribute '{attr}' is out of range ({why})"),
        ));
    }

    let opt = options();
    let tree = usvg::Tree::from_xmltree(&doc, &opt)
        .map_err(|e| Error::input_in(file, format!("cannot interpret SVG: {e}")))?;

    // usvg bakes the root viewBox -> viewport mapping into the transforms; undo it.
    let to_user = root_transform(root, &opt)
        .invert()
        .unwrap_or(Affine::IDENTITY);

    let mut reader = Reader {
        file,
        strokes: Vec::new(),
        n_points: 0,
    };
    reader.group(tree.root(), &to_user)?;
    if reader.strokes.is_empty() {
        return Err(Error::input_in(file, no_strokes_message(&doc)));
    }
    Ok(reader.strokes)
}

/// usvg options for reading strokes: `<image>` (and `feImage`) references resolve to
/// nothing, whether a data URL, a path or a URL, so that reading an SVG never opens
/// another file (a FIFO would block, `/dev/zero` would fill the memory, a local file
/// would be read on behalf of whoever wrote the SVG). Images are not strokes.
fn options() -> usvg::Options<'static> {
    usvg::Options {
        image_href_resolver: usvg::ImageHrefResolver {
            resolve_data: Box::new(|_, _, _| None),
            resolve_string: Box::new(|_, _| None),
        },
        ..usvg::Options::default()
    }
}

/// Why an SVG gave no stroke, from what its XML holds: no drawing element at all, only
/// unstroked (filled) shapes, or stroked elements that the rendering rules drop.
fn no_strokes_message(doc: &roxmltree::Document) -> String {
    const SHAPES: &[&str] = &[
        "path", "line", "polyline", "polygon", "rect", "circle", "ellipse",
    ];
    let mut shapes = 0usize;
    let mut stroked = 0usize;
    for node in doc.descendants().filter(|n| n.is_element()) {
        if !SHAPES.contains(&node.tag_name().name()) {
            continue;
        }
        shapes += 1;
        let attr = node.attribute("stroke").map(str::trim);
        let style = node.attribute("style").and_then(|st| {
            st.split(';').find_map(|decl| {
                let (k, v) = decl.split_once(':')?;
                (k.trim() == "stroke").then(|| v.trim())
            })
        });
        if style.or(attr).is_some_and(|v| !v.is_empty() && v != "none") {
            stroked += 1;
        }
    }
    if shapes == 0 {
        "no strokes found: the drawing has no path, line, polyline, polygon, rect, circle \
         or ellipse element"
            .to_string()
    } else if stroked == 0 {
        format!(
            "no strokes found: none of its {shapes} shape element(s) has a stroke paint \
             (filled, unstroked shapes are not strokes; a stroke set by a CSS class counts)"
        )
    } else {
        format!(
            "no strokes found: {stroked} stroked element(s) were all dropped when rendering \
             the SVG (a degenerate transform such as scale(0), zero size or empty geometry, \
             display:none, opacity 0, a transparent stroke, or a stroke width of 0)"
        )
    }
}

/// Attributes with geometry (or styles that may hold it) that usvg parses as `f32`.
const GEOMETRY_ATTRIBUTES: &[&str] = &[
    "d",
    "points",
    "x",
    "y",
    "x1",
    "y1",
    "x2",
    "y2",
    "cx",
    "cy",
    "r",
    "rx",
    "ry",
    "width",
    "height",
    "viewBox",
    "transform",
    "style",
];

/// Largest magnitude of a number in an attribute with elliptic arcs (path data with `A`
/// commands, the radii of circles, ellipses and rounded rectangles): usvg converts arcs
/// to cubics at a fixed tolerance in the element's units, with a count of cubics that
/// grows as the sixth root of the radius (a radius of 1e30 takes 3.6 s, 1e38 minutes).
pub const MAX_ARC_NUMBER: f64 = 1e20;

/// The first number in a geometry attribute that overflows `f32` (usvg would make it
/// infinite, and an elliptic arc to an infinite end point makes it loop forever), or
/// exceeds [`MAX_ARC_NUMBER`] in an attribute with arcs, as `(attribute, number, bound)`.
fn f32_overflow(doc: &roxmltree::Document) -> Option<(String, String, f64)> {
    for node in doc.descendants().filter(|n| n.is_element()) {
        for a in node.attributes() {
            if a.namespace().is_some() || !GEOMETRY_ATTRIBUTES.contains(&a.name()) {
                continue;
            }
            let arcs = match a.name() {
                "d" => a.value().contains(['A', 'a']),
                "r" | "rx" | "ry" => true,
                _ => false,
            };
            let bound = if arcs {
                MAX_ARC_NUMBER
            } else {
                f32::MAX as f64
            };
            let v = a.value().as_bytes();
            let mut i = 0;
            while i < v.len() {
                if !(v[i].is_ascii_digit()
                    || (v[i] == b'.' && v.get(i + 1).is_some_and(u8::is_ascii_digit)))
                {
                    i += 1;
                    continue;
                }
                // mantissa [digits][.digits], then an optional exponent e[+-]digits
                let start = i;
                while i < v.len() && v[i].is_ascii_digit() {
                    i += 1;
                }
                if i < v.len() && v[i] == b'.' {
                    i += 1;
                    while i < v.len() && v[i].is_ascii_digit() {
                        i += 1;
                    }
                }
                if i < v.len() && (v[i] == b'e' || v[i] == b'E') {
                    let mut j = i + 1;
                    if j < v.len() && (v[j] == b'+' || v[j] == b'-') {
                        j += 1;
                    }
                    if j < v.len() && v[j].is_ascii_digit() {
                        while j < v.len() && v[j].is_ascii_digit() {
                            j += 1;
                        }
                        i = j;
                    }
                }
                let text = &a.value()[start..i];
                if text.parse::<f64>().is_ok_and(|x| x > bound) {
                    return Some((a.name().to_string(), text.to_string(), bound));
                }
            }
        }
    }
    None
}

/// Byte offset just after `<svg` when the root element is an `svg` element without any
/// namespace.
fn missing_namespace(doc: &roxmltree::Document, text: &str) -> Option<usize> {
    let root = doc.root_element();
    if root.tag_name().name() != "svg" || root.tag_name().namespace().is_some() {
        return None;
    }
    let start = root.range().start;
    text.get(start..)?
        .starts_with("<svg")
        .then_some(start + "<svg".len())
}

/// The transform usvg puts at the root of the tree: the root element's `transform`
/// composed with its viewBox -> viewport mapping. It is obtained from usvg itself, by
/// converting a one-path document whose root element has the same attributes, so that
/// units, `preserveAspectRatio` and missing `width`/`height` are handled exactly as for
/// the real document.
fn root_transform(root: roxmltree::Node, opt: &usvg::Options) -> Affine {
    let mut probe = format!("<svg xmlns=\"{SVG_NS}\"");
    for a in root.attributes() {
        if a.namespace().is_some() {
            continue;
        }
        probe.push(' ');
        probe.push_str(a.name());
        probe.push_str("=\"");
        for c in a.value().chars() {
            match c {
                '&' => probe.push_str("&amp;"),
                '<' => probe.push_str("&lt;"),
                '"' => probe.push_str("&quot;"),
                _ => probe.push(c),
            }
        }
        probe.push('"');
    }
    probe.push_str("><path d=\"M0 0L1 0L0 1\" fill=\"none\" stroke=\"black\"/></svg>");
    fn first_path(g: &usvg::Group) -> Option<usvg::Transform> {
        g.children().iter().find_map(|n| match n {
            usvg::Node::Path(p) => Some(p.abs_transform()),
            usvg::Node::Group(g) => first_path(g),
            _ => None,
        })
    }
    usvg::Tree::from_str(&probe, opt)
        .ok()
        .and_then(|t| first_path(t.root()))
        .map(Affine::from_usvg)
        .unwrap_or(Affine::IDENTITY)
}

struct Reader<'a> {
    file: &'a str,
    strokes: Vec<Stroke>,
    n_points: usize,
}

impl Reader<'_> {
    fn group(&mut self, g: &usvg::Group, to_user: &Affine) -> Result<()> {
        for node in g.children() {
            match node {
                // `opacity="0"` on a group (or on a shape, which usvg turns into a group)
                // hides everything inside: not strokes, as `display:none`.
                usvg::Node::Group(child) if child.opacity().get() > 0.0 => {
                    self.group(child, to_user)?
                }
                // Invisible paint: `stroke-opacity="0"`, `stroke="transparent"`,
                // `rgba(..., 0)` are not strokes either.
                usvg::Node::Path(p)
                    if p.is_visible() && p.stroke().is_some_and(|s| s.opacity().get() > 0.0) =>
                {
                    let ts = to_user.compose(&Affine::from_usvg(p.abs_transform()));
                    self.path(p.data(), &ts)?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Split one path into subpaths and flatten them.
    fn path(&mut self, data: &tiny_skia_path::Path, ts: &Affine) -> Result<()> {
        let mut pts: Vec<Point> = Vec::new();
        let mut drawn = false; // the current subpath has a drawing command
        for seg in data.segments() {
            match seg {
                PathSegment::MoveTo(p) => {
                    self.finish(&mut pts, drawn, false)?;
                    drawn = false;
                    pts.push(ts.apply(p));
                }
                PathSegment::LineTo(p) => {
                    drawn = true;
                    pts.push(ts.apply(p));
                }
                PathSegment::QuadTo(p1, p2) => {
                    drawn = true;
                    let p0 = *pts.last().unwrap_or(&[0.0, 0.0]);
                    let (q1, q2) = (ts.apply(p1), ts.apply(p2));
                    // Exact degree elevation.
                    let c1 = [
                        p0[0] + 2.0 / 3.0 * (q1[0] - p0[0]),
                        p0[1] + 2.0 / 3.0 * (q1[1] - p0[1]),
                    ];
                    let c2 = [
                        q2[0] + 2.0 / 3.0 * (q1[0] - q2[0]),
                        q2[1] + 2.0 / 3.0 * (q1[1] - q2[1]),
                    ];
                    self.cubic([p0, c1, c2, q2], &mut pts)?;
                }
                PathSegment::CubicTo(p1, p2, p3) => {
                    drawn = true;
                    let p0 = *pts.last().unwrap_or(&[0.0, 0.0]);
                    self.cubic([p0, ts.apply(p1), ts.apply(p2), ts.apply(p3)], &mut pts)?;
                }
                PathSegment::Close => {
                    self.finish(&mut pts, true, true)?;
                    drawn = false;
                }
            }
        }
        self.finish(&mut pts, drawn, false)
    }

    fn cubic(&mut self, c: [Point; 4], out: &mut Vec<Point>) -> Result<()> {
        if c.iter().flatten().any(|v| !v.is_finite()) {
            return Err(self.non_finite());
        }
        // `out` may hold up to `budget` points (the strokes already read count too).
        let budget = MAX_POINTS.saturating_sub(self.n_points);
        // Every piece is at most MAX_SEGMENT long, so the chord gives a lower bound on the
        // number of points: reject absurd sizes before allocating anything.
        let at_least = crate::geom::dist(c[0], c[3]) / MAX_SEGMENT;
        let too_large = at_least >= budget.saturating_sub(out.len()) as f64 || {
            flatten_cubic(c, MAX_DEVIATION, MAX_SEGMENT, 0, out, budget);
            out.len() >= budget
        };
        if too_large {
            return Err(Error::input_in(
                self.file,
                format!(
                    "drawing too large: flattening its curves at {MAX_SEGMENT} units would \
                     exceed {MAX_POINTS} points (absurd transform or coordinates?)"
                ),
            ));
        }
        Ok(())
    }

    fn non_finite(&self) -> Error {
        Error::input_in(
            self.file,
            format!(
                "stroke {}: coordinates are not finite after applying the transforms",
                self.strokes.len() + 1
            ),
        )
    }

    /// Close the current subpath `pts` (emptied) and store it as a stroke if it is one.
    fn finish(&mut self, pts: &mut Vec<Point>, drawn: bool, closed: bool) -> Result<()> {
        let mut p = std::mem::take(pts);
        if !drawn || p.is_empty() {
            return Ok(());
        }
        if p.iter().flatten().any(|v| !v.is_finite()) {
            return Err(self.non_finite());
        }
        p.dedup();
        if closed && p.len() > 1 && p.first() == p.last() {
            p.pop();
        }
        let closed = closed && p.len() >= 3;
        self.n_points += p.len();
        self.strokes.push(Stroke {
            points: p,
            closed,
            cluster: -1,
        });
        Ok(())
    }
}

/// Distance from `p` to the segment `ab`.
#[inline]
fn dist_to_segment(p: Point, a: Point, b: Point) -> f64 {
    crate::geom::point_segment_dist2(p, a, b).sqrt()
}

/// Append the flattening of the cubic `c` (without its first point) to `out`: de
/// Casteljau halving until the control points are within `tol` of the chord (so is the
/// curve, by the convex hull property) and the control polygon is at most `max_len`
/// long. Stops early once `out` holds `budget` points.
fn flatten_cubic(
    c: [Point; 4],
    tol: f64,
    max_len: f64,
    depth: u32,
    out: &mut Vec<Point>,
    budget: usize,
) {
    let poly_len = crate::geom::dist(c[0], c[1])
        + crate::geom::dist(c[1], c[2])
        + crate::geom::dist(c[2], c[3]);
    let flat = dist_to_segment(c[1], c[0], c[3]) <= tol && dist_to_segment(c[2], c[0], c[3]) <= tol;
    if depth >= MAX_DEPTH || out.len() >= budget || (flat && poly_len <= max_len) {
        out.push(c[3]);
        return;
    }
    let mid = |a: Point, b: Point| [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
    let p01 = mid(c[0], c[1]);
    let p12 = mid(c[1], c[2]);
    let p23 = mid(c[2], c[3]);
    let p012 = mid(p01, p12);
    let p123 = mid(p12, p23);
    let m = mid(p012, p123);
    flatten_cubic([c[0], p01, p012, m], tol, max_len, depth + 1, out, budget);
    flatten_cubic([m, p123, p23, c[3]], tol, max_len, depth + 1, out, budget);
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">"#;

    fn doc(body: &str) -> String {
        format!("{HEAD}{body}</svg>")
    }

    fn read(body: &str) -> Vec<Stroke> {
        read_svg_str(&doc(body), "test.svg").unwrap_or_else(|e| panic!("{e}"))
    }

    /// One stroked path.
    fn path(d: &str) -> Vec<Stroke> {
        read(&format!(r#"<path d="{d}" fill="none" stroke="black"/>"#))
    }

    fn close(a: Point, b: Point, tol: f64) -> bool {
        crate::geom::dist(a, b) <= tol
    }

    fn assert_points(s: &Stroke, want: &[Point]) {
        assert_eq!(s.points.len(), want.len(), "{:?}", s.points);
        for (p, q) in s.points.iter().zip(want) {
            assert!(close(*p, *q, 1e-4), "{:?} vs {:?}", s.points, want);
        }
    }

    fn cubic_at(c: [Point; 4], t: f64) -> Point {
        let u = 1.0 - t;
        let w = [u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t];
        [
            (0..4).map(|i| w[i] * c[i][0]).sum(),
            (0..4).map(|i| w[i] * c[i][1]).sum(),
        ]
    }

    /// Every vertex lies on the curve, every edge is short and close to the curve.
    fn check_flattening(points: &[Point], curve: impl Fn(f64) -> Point, tol: f64) {
        let dense: Vec<Point> = (0..=20000).map(|i| curve(i as f64 / 20000.0)).collect();
        // The points follow the curve: search near the previous match only.
        let mut j: usize = 0;
        let mut dist_to_curve = |p: Point| {
            let (lo, hi) = (j.saturating_sub(100), (j + 2000).min(dense.len() - 1));
            let (k, d2) = (lo..hi)
                .map(|k| {
                    (
                        k,
                        crate::geom::point_segment_dist2(p, dense[k], dense[k + 1]),
                    )
                })
                .fold((lo, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            j = k;
            d2.sqrt()
        };
        for w in points.windows(2) {
            assert!(crate::geom::dist(w[0], w[1]) <= MAX_SEGMENT + 1e-9);
            assert!(dist_to_curve(w[0]) <= 1e-4);
            assert!(dist_to_curve(crate::geom::lerp(w[0], w[1], 0.5)) <= tol);
        }
        assert!(close(points[0], curve(0.0), 1e-4));
        assert!(close(*points.last().unwrap(), curve(1.0), 1e-4));
    }

    #[test]
    fn straight_commands_keep_their_vertices() {
        let s = path("M10 20 H30 V40 h-10 v-10 L15 15 l5 5");
        assert_eq!(s.len(), 1);
        assert!(!s[0].closed);
        assert_points(
            &s[0],
            &[
                [10., 20.],
                [30., 20.],
                [30., 40.],
                [20., 40.],
                [20., 30.],
                [15., 15.],
                [20., 20.],
            ],
        );
        // implicit repeats: pairs after M are line-tos, relative after m
        let s = path("M0 0 10 0 10 10 m5 5 1 0 0 1");
        assert_eq!(s.len(), 2);
        assert_points(&s[0], &[[0., 0.], [10., 0.], [10., 10.]]);
        assert_points(&s[1], &[[15., 15.], [16., 15.], [16., 16.]]);
        // packed numbers
        let s = path("M1.5.5l.5.5-1-1e0 .25-.25");
        assert_points(&s[0], &[[1.5, 0.5], [2.0, 1.0], [1.0, 0.0], [1.25, -0.25]]);
    }

    #[test]
    fn cubic_and_smooth_cubic() {
        let s = path("M0 0 C0 10 10 10 10 0 S20 -10 20 0");
        assert_eq!(s.len(), 1);
        let p = &s[0].points;
        let k = p.iter().position(|q| close(*q, [10., 0.], 1e-6)).unwrap();
        check_flattening(
            &p[..=k],
            |t| cubic_at([[0., 0.], [0., 10.], [10., 10.], [10., 0.]], t),
            0.0101,
        );
        // S reflects the previous second control point: (20, -10) -> (10, -10)
        check_flattening(
            &p[k..],
            |t| cubic_at([[10., 0.], [10., -10.], [20., -10.], [20., 0.]], t),
            0.0101,
        );
        // relative c / s, packed
        let s2 = path("M0 0c0 10 10 10 10 0s10-10 10 0");
        assert_eq!(s2[0].points, s[0].points);
    }

    #[test]
    fn quadratic_and_smooth_quadratic() {
        let s = path("M0 0 Q10 10 20 0 T40 0");
        let p = &s[0].points;
        let q = |a: Point, c: Point, b: Point, t: f64| -> Point {
            let u = 1.0 - t;
            [
                u * u * a[0] + 2.0 * u * t * c[0] + t * t * b[0],
                u * u * a[1] + 2.0 * u * t * c[1] + t * t * b[1],
            ]
        };
        let k = p.iter().position(|v| close(*v, [20., 0.], 1e-6)).unwrap();
        check_flattening(&p[..=k], |t| q([0., 0.], [10., 10.], [20., 0.], t), 0.0101);
        check_flattening(&p[k..], |t| q([20., 0.], [30., -10.], [40., 0.], t), 0.0101);
        let s2 = path("m0 0q10 10 20 0t20 0");
        assert_eq!(s2[0].points, s[0].points);
    }

    #[test]
    fn arcs_absolute_relative_and_packed_flags() {
        let on_circle = |p: &[Point], c: Point, r: f64| {
            p.iter()
                .all(|q| (crate::geom::dist(*q, c) - r).abs() <= 0.02)
        };
        let s = path("M0 0 A10 10 0 0 1 20 0");
        let p = &s[0].points;
        assert!(close(p[0], [0., 0.], 1e-6) && close(*p.last().unwrap(), [20., 0.], 1e-4));
        assert!(on_circle(p, [10., 0.], 10.0));
        // sweep 1 with y down goes through negative y (clockwise on screen)
        assert!(p.iter().any(|q| q[1] < -9.9));
        assert!(p
            .windows(2)
            .all(|w| crate::geom::dist(w[0], w[1]) <= MAX_SEGMENT + 1e-9));
        // relative, sweep 0: the other half
        let s = path("M30 30 a5 5 0 0 0 10 0");
        let p = &s[0].points;
        assert!(close(*p.last().unwrap(), [40., 30.], 1e-4));
        assert!(on_circle(p, [35., 30.], 5.0) && p.iter().any(|q| q[1] > 34.9));
        // packed flags and numbers: large-arc 1, sweep 0, to (+10, 0)
        let s = path("M0 0a5 5 0 1010 0");
        let p = &s[0].points;
        assert!(close(*p.last().unwrap(), [10., 0.], 1e-4) && on_circle(p, [5., 0.], 5.0));
        // zero radius: a straight line
        let s = path("M0 0 A0 0 0 0 1 20 0");
        assert_points(&s[0], &[[0., 0.], [20., 0.]]);
    }

    #[test]
    fn subpaths_and_closing() {
        let s = path("M0 0 L10 0 L10 10 Z M20 20 L30 20 m5 5 l1 1");
        assert_eq!(s.len(), 3);
        assert!(s[0].closed && !s[1].closed && !s[2].closed);
        assert_points(&s[0], &[[0., 0.], [10., 0.], [10., 10.]]);
        assert_points(&s[2], &[[35., 25.], [36., 26.]]);
        // the first point is not repeated even if the file repeats it before Z
        let s = path("M0 0 L10 0 L10 10 L0 0 z");
        assert!(s[0].closed);
        assert_points(&s[0], &[[0., 0.], [10., 0.], [10., 10.]]);
        // a drawing command after Z starts a new subpath at the closed one's start
        let s = path("M0 0 L10 0 L10 10 Z L5 5");
        assert_eq!(s.len(), 2);
        assert_points(&s[1], &[[0., 0.], [5., 5.]]);
        // lone moveto: not a stroke
        let s = path("M0 0 L1 1 M5 5");
        assert_eq!(s.len(), 1);
        // consecutive duplicates removed; zero-length subpath kept as one point
        let s = path("M0 0 L0 0 L1 0 L1 0 M3 3 L3 3");
        assert_points(&s[0], &[[0., 0.], [1., 0.]]);
        assert_points(&s[1], &[[3., 3.]]);
        // `M Z`: zero-length closed subpath, one point
        let s = path("M7 7 Z M0 0 L1 0");
        assert_eq!(s.len(), 2);
        assert_points(&s[0], &[[7., 7.]]);
        assert!(!s[0].closed);
        // coincident endpoints through relative commands stay equal
        let s = path("M0,0 l3.3,3.3 l6.7,6.7 M10,10 l1 0");
        assert_eq!(s[0].points.last(), s[1].points.first());
        // closed with two distinct points: returned open
        let s = path("M0 0 L5 0 Z");
        assert!(!s[0].closed);
        assert_points(&s[0], &[[0., 0.], [5., 0.]]);
    }

    #[test]
    fn shapes() {
        let s = read(concat!(
            r##"<g fill="none" stroke="#000">"##,
            r#"<line x1="1" y1="2" x2="3" y2="4"/>"#,
            r#"<polyline points="0,0 1,0 1,1"/>"#,
            r#"<polygon points="0 0 2 0 2 2"/>"#,
            r#"<rect x="10" y="10" width="5" height="6"/>"#,
            r#"<circle cx="50" cy="50" r="20"/>"#,
            r#"<ellipse cx="50" cy="50" rx="20" ry="10"/>"#,
            "</g>"
        ));
        assert_eq!(s.len(), 6);
        assert!(!s[0].closed && !s[1].closed);
        assert_points(&s[0], &[[1., 2.], [3., 4.]]);
        assert_points(&s[1], &[[0., 0.], [1., 0.], [1., 1.]]);
        assert!(s[2].closed && s[3].closed && s[4].closed && s[5].closed);
        assert_points(&s[2], &[[0., 0.], [2., 0.], [2., 2.]]);
        assert_points(&s[3], &[[10., 10.], [15., 10.], [15., 16.], [10., 16.]]);
        assert!(s[4].points.len() > 400);
        assert!(s[4]
            .points
            .iter()
            .all(|p| (crate::geom::dist(*p, [50., 50.]) - 20.0).abs() < 0.02));
        assert!(s[4].points.first() != s[4].points.last());
        assert!(s[5].points.iter().all(|p| {
            let (x, y) = ((p[0] - 50.) / 20., (p[1] - 50.) / 10.);
            ((x * x + y * y).sqrt() - 1.0).abs() < 1e-3
        }));
    }

    #[test]
    fn transforms_are_applied_but_not_the_viewbox_scaling() {
        let text = concat!(
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="10 10 100 50" width="400" height="400">"#,
            r#"<g fill="none" stroke="black" transform="translate(10,20)">"#,
            r#"<g transform="scale(2) translate(0,-5)">"#,
            r#"<path d="M1 5 L2 5" transform="rotate(90)"/>"#,
            r#"<path d="M1 5 L2 5"/>"#,
            "</g></g>",
            r#"<path d="M0 0 L1 1" stroke="red" transform="matrix(1 0 0 1 5 6)"/>"#,
            "</svg>"
        );
        let s = read_svg_str(text, "t.svg").unwrap();
        assert_eq!(s.len(), 3);
        // rotate(90): (x, y) -> (-y, x); then translate(0,-5), scale 2, translate(10, 20)
        assert_points(
            &s[0],
            &[
                [10.0 - 10.0, 20.0 + 2.0 * (1.0 - 5.0)],
                [0.0, 20.0 + 2.0 * (2.0 - 5.0)],
            ],
        );
        assert_points(&s[1], &[[12., 20.], [14., 20.]]);
        assert_points(&s[2], &[[5., 6.], [6., 7.]]);
        // same drawing with no viewBox/size, other aspect handling, a root transform
        for root in [
            r#"<svg xmlns="http://www.w3.org/2000/svg">"#,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="10cm" height="5in" viewBox="-3 -4 7 5" preserveAspectRatio="xMaxYMid slice">"#,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="50%" viewBox="0 0 7 5" transform="rotate(30) scale(3)">"#,
        ] {
            let t = text.replacen(text.split('>').next().unwrap(), &root[..root.len() - 1], 1);
            let s2 = read_svg_str(&t, "t.svg").unwrap();
            for (a, b) in s.iter().zip(&s2) {
                assert_points(b, &a.points);
            }
        }
    }

    #[test]
    fn css_classes_and_what_is_a_stroke() {
        let text = r##"<?xml version="1.0" encoding="utf-8"?>
<!-- Generator: Adobe Illustrator 27.5.0, SVG Export Plug-In . SVG Version: 6.00 Build 0)  -->
<svg version="1.1" id="Layer_1" xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" x="0px" y="0px"
	 viewBox="0 0 800 800" style="enable-background:new 0 0 800 800;" xml:space="preserve">
<style type="text/css"><![CDATA[
	.st0{fill:none;stroke:#000000;stroke-miterlimit:10;}
	.st1{fill:#FFFFFF;stroke:#000000;stroke-miterlimit:10;}
	.fillonly{fill:red;}
	.hidden{display:none;stroke:#000;}
	.background { fill: white; }
]]></style>
<rect class="background" height="100%" width="100%" x="0" y="0" />
<defs><path id="p" d="M0 0 L1 0" stroke="black"/></defs>
<g id="Layer_2">
	<path class="st0" d="M1,1l1,0"/>
	<path class="st1" d="M2,2l1,0"/>
	<path class="fillonly" d="M3,3l1,0l0,1z"/>
	<path class="hidden" d="M4,4l1,0"/>
	<path d="M5,5l1,1"/>
	<path d="M6,6l1,1" stroke="none" class="st0"/>
	<path d="M7,7l1,1" style="stroke:blue"/>
	<path d="M8,8l1,1" stroke="black" visibility="hidden"/>
	<use href="#p" x="10" y="20"/>
</g>
</svg>"##;
        let s = read_svg_str(text, "ai.svg").unwrap();
        let starts: Vec<Point> = s.iter().map(|s| s.points[0]).collect();
        assert_eq!(
            starts,
            vec![[1., 1.], [2., 2.], [6., 6.], [7., 7.], [10., 20.]]
        );
    }

    #[test]
    fn missing_namespace_and_dtd_are_accepted() {
        let s = read_svg_str(r#"<svg><path d="M0 0 L1 1" stroke="black"/></svg>"#, "").unwrap();
        assert_eq!(s.len(), 1);
        // byte-order mark
        let s = read_svg_str(
            &format!("\u{feff}{}", doc(r#"<path d="M0 0 L1 1" stroke="black"/>"#)),
            "",
        )
        .unwrap();
        assert_eq!(s.len(), 1);
        let s = read_svg_str(
            &format!(
                r#"<?xml version="1.0"?><!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" "http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">{}"#,
                doc(r#"<path d="M0 0 L1 1" stroke="black"/>"#)
            ),
            "",
        )
        .unwrap();
        assert_eq!(s.len(), 1);
    }

    #[test]
    fn flattening_bounds_on_a_large_curve() {
        let s = path("M0 0 C300 -200 -100 200 100 50");
        let c = [[0., 0.], [300., -200.], [-100., 200.], [100., 50.]];
        check_flattening(&s[0].points, |t| cubic_at(c, t), MAX_DEVIATION + 1e-4);
    }

    #[test]
    fn errors() {
        let err = |text: &str| {
            let e = read_svg_str(text, "bad.svg").unwrap_err();
            assert!(e.is_input(), "{e}");
            assert!(e.to_string().starts_with("bad.svg: "), "{e}");
            e.to_string()
        };
        assert!(
            err("<svg xmlns='http://www.w3.org/2000/svg'><path d='M0 0 L1 1' stroke='black'>")
                .contains("XML")
        );
        assert!(err("").contains("XML"));
        assert!(err("not xml at all").contains("XML"));
        assert!(err("<html><body/></html>").contains("<html>"));
        let e = err(&doc(
            r#"<rect width="10" height="10"/><path d="M0 0 L5 5"/>"#,
        ));
        assert!(
            e.contains("no strokes found: none of its 2 shape element(s) has a stroke paint"),
            "{e}"
        );
        let e = err(&doc(""));
        assert!(
            e.contains("no strokes found: the drawing has no path"),
            "{e}"
        );
        let e = err(&doc(
            r#"<path d="M0 0 L5 5" style="fill:none; stroke: black" transform="scale(0)"/>"#,
        ));
        assert!(
            e.contains("no strokes found: 1 stroked element(s) were all dropped"),
            "{e}"
        );
        // an overflowing transform: input error, no panic
        // (usvg drops elements with an invalid transform)
        let e = err(&doc(
            r#"<path d="M0 0 C1 1 2 2 3 0" stroke="black" transform="scale(1e38) scale(1e38)"/>"#,
        ));
        assert!(e.contains("finite") || e.contains("no strokes"), "{e}");
        // absurd but finite: stopped by the point budget, no hang
        let e = err(&doc(
            r#"<path d="M0 0 C1 1 2 2 3 0" stroke="black" transform="scale(1e30)"/>"#,
        ));
        assert!(e.contains("too large"), "{e}");
    }

    #[test]
    fn degenerate_transforms_do_not_panic() {
        for tr in [
            "scale(0)",
            "scale(NaN)",
            "matrix(0 0 0 0 0 0)",
            "translate(nan)",
            "scale(1e-30)",
        ] {
            let text = doc(&format!(
                r#"<path d="M0 0 C1 1 2 2 3 0" stroke="black" transform="{tr}"/><path d="M0 0 L1 1" stroke="black"/>"#
            ));
            match read_svg_str(&text, "t.svg") {
                Ok(s) => assert!(s
                    .iter()
                    .flat_map(|s| &s.points)
                    .all(|p| p[0].is_finite() && p[1].is_finite())),
                Err(e) => assert!(e.is_input()),
            }
        }
    }

    #[test]
    fn read_svg_file_errors() {
        let dir =
            std::env::temp_dir().join(format!("alphacontours-svg-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.svg");
        let e = read_svg(&missing).unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains("missing.svg: cannot read SVG file"),
            "{e}"
        );
        let latin1 = dir.join("latin1.svg");
        std::fs::write(
            &latin1,
            b"<svg xmlns='http://www.w3.org/2000/svg'><!-- caf\xe9 --></svg>",
        )
        .unwrap();
        let e = read_svg(&latin1).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("UTF-8"), "{e}");
        let ok = dir.join("ok.svg");
        std::fs::write(&ok, doc(r#"<path d="M0 0 L1 1" stroke="black"/>"#)).unwrap();
        assert_eq!(read_svg(&ok).unwrap().len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
