//! Steps 2 and 3 of [`super::preprocess`]: densification of long edges and the split at
//! sharp vertices (`splitSharpAngles.m`), with the rule that drops short pieces.

use std::borrow::Cow;

use crate::geom::{dist, dot, lerp, sub, Point, Polyline};

use super::*;

/// `c` with every edge longer than `max_edge` cut into `ceil(len / max_edge)` equal
/// parts (borrowed when no edge is that long).
pub fn densify(c: &[Point], max_edge: f64) -> Cow<'_, [Point]> {
    let mut map = Vec::new();
    densify_mapped(c, max_edge, &mut map)
}

/// [`densify`], with `map[i]` set to the index of `c[i]` in the result (left empty when
/// the result is `c` itself).
pub(super) fn densify_mapped<'a>(
    c: &'a [Point],
    max_edge: f64,
    map: &mut Vec<usize>,
) -> Cow<'a, [Point]> {
    map.clear();
    let max2 = max_edge * max_edge;
    if max_edge.is_nan()
        || max_edge <= 0.0
        || c.windows(2).all(|w| crate::geom::dist2(w[0], w[1]) <= max2)
    {
        return Cow::Borrowed(c);
    }
    let mut out = Vec::with_capacity(c.len() + c.len() / 2);
    for (i, &p) in c.iter().enumerate() {
        if i > 0 {
            let a = c[i - 1];
            if crate::geom::dist2(a, p) > max2 {
                let m = (dist(a, p) / max_edge).ceil().max(2.0);
                let parts = if m < 1e7 { m as usize } else { 10_000_000 };
                for k in 1..parts {
                    out.push(lerp(a, p, k as f64 / parts as f64));
                }
            }
        }
        map.push(out.len());
        out.push(p);
    }
    Cow::Owned(out)
}

/// Step 3 as the original (`splitSharpAngles.m`): split at interior vertices where
/// `dot(prev edge, next edge) < 0`, drop the pieces with at most 2 edges (whole curves
/// included), pull cut ends back by [`SPLIT_PULL_BACK`] of their edge. Returns the pieces
/// and the number dropped.
pub fn split_sharp_angles(curves: &[Polyline]) -> (Vec<Polyline>, usize) {
    split_sharp_angles_with(curves, &PreprocessOptions::original(1.0), 1.0)
}

/// `dot(prev edge, next edge) < 0` at a vertex between edges `p -> v` and `v -> q`.
#[inline]
pub(super) fn is_sharp(p: Point, v: Point, q: Point) -> bool {
    dot(sub(v, p), sub(q, v)) < 0.0
}

/// Step 3 with the rules of `opts` (`respect_closed`, `densify`, `min_piece`) and the
/// absolute step `step`. Returns the pieces and the number dropped.
pub fn split_sharp_angles_with(
    curves: &[Polyline],
    opts: &PreprocessOptions,
    step: f64,
) -> (Vec<Polyline>, usize) {
    let mut out = Vec::with_capacity(curves.len());
    let mut dropped = 0;
    let mut scratch = SharpScratch::default();
    for c in curves {
        dropped += split_sharp_curve(c, opts, step, &mut scratch, &mut out);
    }
    (out, dropped)
}

/// Buffers reused from curve to curve by [`split_sharp_curve`].
#[derive(Default)]
pub(super) struct SharpScratch {
    pub(super) sharp: Vec<usize>,
    pub(super) idx: Vec<usize>,
    pub(super) map: Vec<usize>,
}

/// [`split_sharp_angles_with`] on one curve: its pieces appended to `out`, the number
/// dropped returned.
pub(super) fn split_sharp_curve(
    c: &[Point],
    opts: &PreprocessOptions,
    step: f64,
    scratch: &mut SharpScratch,
    out: &mut Vec<Polyline>,
) -> usize {
    let n = c.len();
    if n < 2 {
        return 0;
    }
    let max_edge = if opts.densify {
        DENSIFY_FRACTION * step
    } else {
        0.0
    };
    let SharpScratch { sharp, idx, map } = scratch;
    // Sharp vertices, on the curve as given (densification only adds straight vertices).
    sharp.clear();
    let cyclic = opts.respect_closed && is_closed(c);
    let rotated: Option<Polyline>;
    let (base, cut_ends): (&[Point], bool) = if cyclic {
        // Loop vertices 0..m (vertex m == vertex 0).
        let m = n - 1;
        for i in 0..m {
            let prev = if i == 0 { c[m - 1] } else { c[i - 1] };
            if is_sharp(prev, c[i], c[i + 1]) {
                sharp.push(i);
            }
        }
        if sharp.is_empty() {
            (c, false)
        } else {
            // Start the loop at its first sharp vertex: an open polyline from that vertex
            // around back to it, both ends cut.
            let s0 = sharp[0];
            let mut r = Vec::with_capacity(n);
            r.extend_from_slice(&c[s0..m]);
            r.extend_from_slice(&c[..=s0]);
            for v in sharp.iter_mut() {
                *v -= s0;
            }
            sharp.remove(0);
            rotated = Some(r);
            (rotated.as_deref().expect("just set"), true)
        }
    } else {
        for i in 1..n - 1 {
            if is_sharp(c[i - 1], c[i], c[i + 1]) {
                sharp.push(i);
            }
        }
        (c, false)
    };
    // Only curves that are cut are densified: the others are resampled as given.
    let poly = if sharp.is_empty() && !cut_ends {
        map.clear();
        Cow::Borrowed(base)
    } else {
        densify_mapped(base, max_edge, map)
    };
    idx.clear();
    idx.push(0);
    if map.is_empty() {
        idx.extend_from_slice(sharp);
    } else {
        idx.extend(sharp.iter().map(|&v| map[v]));
    }
    idx.push(poly.len() - 1);
    emit_pieces(&poly, idx, cut_ends, opts.min_piece, step, out)
}

/// Arc length of `c` is at least `min` (stops summing as soon as it is).
pub(super) fn at_least_as_long(c: &[Point], min: f64) -> bool {
    if min <= 0.0 {
        return true;
    }
    if dist(c[0], c[c.len() - 1]) >= min {
        return true;
    }
    let mut l = 0.0;
    for w in c.windows(2) {
        l += dist(w[0], w[1]);
        if l >= min {
            return true;
        }
    }
    false
}

/// The pieces `c[idx[j]..=idx[j + 1]]` of one curve into `out`, cut ends pulled back (the
/// ends at interior cuts, and both ends of the curve when `cut_ends`), short pieces
/// dropped by `rule`. Returns the number dropped.
pub(super) fn emit_pieces(
    c: &[Point],
    idx: &[usize],
    cut_ends: bool,
    rule: MinPiece,
    step: f64,
    out: &mut Vec<Polyline>,
) -> usize {
    let npieces = idx.len() - 1;
    let split = npieces > 1 || cut_ends;
    let keep = |j: usize| -> bool {
        let (s, e) = (idx[j], idx[j + 1]);
        match rule {
            MinPiece::Edges(k) => e - s > k,
            MinPiece::Length(f) => !split || at_least_as_long(&c[s..=e], f * step),
        }
    };
    // Length rule: a curve never vanishes entirely, and no run of consecutive dropped
    // pieces is as long as the minimum (the piece that would make it so is kept), so
    // every dropped sample lies within that length of a kept piece.
    let keep_all = matches!(rule, MinPiece::Length(_)) && split && !(0..npieces).any(keep);
    let mut kept: Vec<bool> = (0..npieces).map(|j| keep_all || keep(j)).collect();
    if let MinPiece::Length(f) = rule {
        let mut run = 0.0;
        for j in 0..npieces {
            if kept[j] {
                run = 0.0;
                continue;
            }
            run += c[idx[j]..=idx[j + 1]]
                .windows(2)
                .map(|w| dist(w[0], w[1]))
                .sum::<f64>();
            if run >= f * step {
                kept[j] = true;
                run = 0.0;
            }
        }
    }
    let mut dropped = 0;
    for j in 0..npieces {
        let (s, e) = (idx[j], idx[j + 1]);
        if !kept[j] {
            dropped += 1;
            continue;
        }
        let mut piece = c[s..=e].to_vec();
        let m = piece.len();
        // (From the vertices as given: a one-edge piece has both ends pulled along it.)
        if j + 1 != npieces || cut_ends {
            // end pulled back toward the previous vertex
            let (p, q) = (c[e - 1], c[e]);
            piece[m - 1] = [
                p[0] + (q[0] - p[0]) * (1.0 - SPLIT_PULL_BACK),
                p[1] + (q[1] - p[1]) * (1.0 - SPLIT_PULL_BACK),
            ];
        }
        if j != 0 || cut_ends {
            // start pulled back toward the next vertex
            let (p, q) = (c[s], c[s + 1]);
            piece[0] = [
                q[0] - (q[0] - p[0]) * (1.0 - SPLIT_PULL_BACK),
                q[1] - (q[1] - p[1]) * (1.0 - SPLIT_PULL_BACK),
            ];
        }
        out.push(piece);
    }
    dropped
}
