//! Step 5 of [`super::preprocess`]: arc-length resampling (`resample_polygon.m`), with the
//! corner rule and the deviation of each resampled edge from its span of input.

use crate::geom::{cross, dist, dot, norm, point_segment_dist2, sub, Point, Polyline};
use crate::stage::Stage;
use crate::{Error, Result};

use super::*;

/// Uniform arc-length resampling into `edges` equal edges (`resample_polygon.m`,
/// including its rounding: the position of sample `i` is `(i / edges) * L`).
pub fn resample_edges(c: &[Point], edges: usize) -> Polyline {
    let lens: Vec<f64> = c.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
    let total: f64 = lens.iter().sum();
    resample_edges_with(c, &lens, total, edges)
}

/// [`resample_edges`] given the edge lengths `lens` of `c` and their sum `total`.
pub(super) fn resample_edges_with(c: &[Point], lens: &[f64], total: f64, edges: usize) -> Polyline {
    resample_edges_dev(c, lens, total, edges, &mut Vec::new())
}

/// The span of input of one resampled edge: its deviation from it (the largest distance
/// from an input vertex between the edge's ends to the edge) and the input vertices
/// `lo..=hi` whose edges hold the span.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Span {
    pub(super) deviation: f64,
    pub(super) lo: usize,
    pub(super) hi: usize,
}

/// [`resample_edges_with`], appending to `dev` the span of each output edge (see
/// [`Preprocessed::input_deviation`]).
pub(super) fn resample_edges_dev(
    c: &[Point],
    lens: &[f64],
    total: f64,
    edges: usize,
    dev: &mut Vec<Span>,
) -> Polyline {
    let mut out = Vec::with_capacity(edges + 1);
    out.push(c[0]);
    let mut j = 0usize;
    let mut cum = lens.first().copied().unwrap_or(0.0);
    // the vertices of `c` after the previous sample's edge (`prev + 1..`) are not yet
    // measured
    let mut prev = 0usize;
    for i in 1..edges {
        let target = (i as f64 / edges as f64) * total;
        while cum < target && j + 1 < lens.len() {
            j += 1;
            cum += lens[j];
        }
        let how_far = lens[j] - (cum - target);
        let d = sub(c[j + 1], c[j]);
        let l = lens[j];
        let q = if l > 0.0 {
            let u = [d[0] / l, d[1] / l];
            [c[j][0] + u[0] * how_far, c[j][1] + u[1] * how_far]
        } else {
            c[j]
        };
        let a = *out.last().expect("non-empty");
        let d2 = c[prev + 1..=j]
            .iter()
            .map(|v| point_segment_dist2(*v, a, q))
            .fold(0.0f64, f64::max);
        // the edge's span: from the input edge holding `a` to the one holding `q`
        dev.push(Span {
            deviation: d2.sqrt(),
            lo: prev,
            hi: j + 1,
        });
        prev = prev.max(j);
        out.push(q);
    }
    let last = *c.last().expect("non-empty");
    let a = *out.last().expect("non-empty");
    let n = c.len();
    let from = (prev + 1).min(n.saturating_sub(1));
    let d2 = c[from..n.saturating_sub(1)]
        .iter()
        .map(|v| point_segment_dist2(*v, a, last))
        .fold(0.0f64, f64::max);
    dev.push(Span {
        deviation: d2.sqrt(),
        lo: prev.min(n.saturating_sub(1)),
        hi: n.saturating_sub(1),
    });
    out.push(last);
    out
}

/// Step 5: resample with `ceil(L / h)` equal edges. An open curve that ends up with at
/// most 2 points is resampled again, from that result, with half the step, until it has
/// more (the original script's rule). A closed loop gets at least 3 edges.
pub fn resample(c: &Polyline, h: f64) -> Result<Polyline> {
    resample_dev(c, h, &mut Vec::new())
}

/// [`resample`], appending to `dev` the span of input of each output edge.
pub(super) fn resample_dev(c: &Polyline, h: f64, dev: &mut Vec<Span>) -> Result<Polyline> {
    // Edge lengths computed once (the same sum as `resample_edges` makes).
    let lens: Vec<f64> = c.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
    resample_dev_with(c, &lens, h, dev)
}

/// [`resample_dev`] given the edge lengths `lens` of `c`.
pub(super) fn resample_dev_with(
    c: &Polyline,
    lens: &[f64],
    h: f64,
    dev: &mut Vec<Span>,
) -> Result<Polyline> {
    let total: f64 = lens.iter().sum();
    if is_closed(c) {
        let edges = ((total / h).ceil() as usize).max(3);
        return Ok(resample_edges_dev(c, lens, total, edges, dev));
    }
    let edges = ((total / h).ceil() as usize).max(1);
    let mut d = Vec::new();
    let mut out = resample_edges_dev(c, lens, total, edges, &mut d);
    let mut step = h / 2.0;
    let mut rounds = 0;
    while out.len() <= 2 {
        let l = dist(out[0], out[out.len() - 1]);
        if l <= 0.0 && total > 0.0 && total.is_finite() {
            // An open curve that comes back to its start (a back-and-forth stroke):
            // its chord is a point, so resample the curve itself with two edges.
            return Ok(resample_edges_dev(c, lens, total, edges.max(2), dev));
        }
        if l <= 0.0 || l.is_nan() || rounds > 4000 {
            return Err(Error::internal(
                Stage::Preprocess,
                "resampling a degenerate curve did not terminate",
            ));
        }
        let edges = ((l / step).ceil() as usize).max(1);
        out = resample_edges(&out, edges);
        step /= 2.0;
        rounds += 1;
    }
    if d.len() + 1 == out.len() {
        dev.append(&mut d);
    } else {
        // resampled on its own chord: every edge lies on it, within `d` of the input,
        // and its span is the whole curve
        let m = d.iter().map(|s| s.deviation).fold(0.0f64, f64::max);
        let whole = Span {
            deviation: m,
            lo: 0,
            hi: c.len() - 1,
        };
        dev.extend(std::iter::repeat_n(whole, out.len() - 1));
    }
    Ok(out)
}

/// Step 5 with the corner rule of [`PreprocessOptions::corner_angle_deg`]: the vertices
/// of `c` where it turns by more than `corner_deg` degrees are kept (sharpest first, each
/// at least [`CORNER_MIN_GAP`]` * h` along the curve from every point already kept, the
/// two ends included), and each piece between kept points gets `ceil(len / h)` equal
/// edges. Without any kept corner (or with `corner_deg == None`) this is [`resample`].
pub fn resample_with_corners(c: &Polyline, h: f64, corner_deg: Option<f64>) -> Result<Polyline> {
    resample_corners_dev(c, h, corner_deg, &mut Vec::new())
}

/// [`resample_with_corners`]; the edges' deviations appended to `dev` as by
/// [`resample_dev`].
pub(super) fn resample_corners_dev(
    c: &Polyline,
    h: f64,
    corner_deg: Option<f64>,
    dev: &mut Vec<Span>,
) -> Result<Polyline> {
    let Some(deg) = corner_deg else {
        return resample_dev(c, h, dev);
    };
    let lens: Vec<f64> = c.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
    let kept = kept_corners(c, &lens, h, deg);
    if kept.is_empty() {
        return resample_dev_with(c, &lens, h, dev);
    }
    // Piece boundaries (vertex indices) and each piece's edge count.
    let mut bounds = Vec::with_capacity(kept.len() + 2);
    bounds.push(0);
    bounds.extend_from_slice(&kept);
    bounds.push(c.len() - 1);
    let totals: Vec<f64> = bounds
        .windows(2)
        .map(|w| lens[w[0]..w[1]].iter().sum())
        .collect();
    let mut edges: Vec<usize> = totals
        .iter()
        .map(|&t| ((t / h).ceil() as usize).max(1))
        .collect();
    if is_closed(c) && edges.iter().sum::<usize>() < 3 {
        // a closed loop keeps at least 3 edges: one more on its longest piece
        let (i, _) = totals
            .iter()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |b, (i, &t)| if t > b.1 { (i, t) } else { b },
            );
        edges[i] += 1;
    }
    let mut out = Vec::with_capacity(edges.iter().sum::<usize>() + 1);
    for (k, w) in bounds.windows(2).enumerate() {
        let first = dev.len();
        let piece =
            resample_edges_dev(&c[w[0]..=w[1]], &lens[w[0]..w[1]], totals[k], edges[k], dev);
        for s in &mut dev[first..] {
            s.lo += w[0];
            s.hi += w[0];
        }
        let skip = usize::from(k > 0); // the shared corner is already there
        out.extend_from_slice(&piece[skip..]);
    }
    Ok(out)
}

/// The corners [`resample_with_corners`] keeps: interior vertex indices of `c`, increasing.
///
/// The turn at vertex `v` is measured at the scale [`CORNER_WINDOW`]` * h`: it is the
/// angle between the directions from the point of `c` at arc length `s(v) - w` to `v` and
/// from `v` to the point at `s(v) + w` (clamped to the ends). For a corner made of one
/// vertex between edges longer than `w` it is the angle between the two edges; a corner
/// that the input rounds over a few short edges (curves flattened to polylines often do)
/// has it too, largest at the middle vertex, while a wiggle smaller than `w` has not.
pub(super) fn kept_corners(c: &[Point], lens: &[f64], h: f64, deg: f64) -> Vec<usize> {
    let n = c.len();
    if n < 3 {
        return Vec::new();
    }
    // arc length at every vertex
    let mut s = Vec::with_capacity(n);
    s.push(0.0);
    for l in lens {
        let last = *s.last().expect("non-empty");
        s.push(last + l);
    }
    let total = s[n - 1];
    let gap = CORNER_MIN_GAP * h;
    if total < 2.0 * gap {
        return Vec::new();
    }
    let w = CORNER_WINDOW * h;
    let cos_max = deg.to_radians().cos();
    let cos2 = cos_max * cos_max;
    // The angle between `u` and `v` exceeds `deg` (no square root).
    let turns = |u: Point, v: Point| -> bool {
        let (d, uu, vv) = (dot(u, v), dot(u, u), dot(v, v));
        if uu == 0.0 || vv == 0.0 {
            return false;
        }
        if cos_max >= 0.0 {
            d < 0.0 || d * d < cos2 * uu * vv
        } else {
            d < 0.0 && d * d > cos2 * uu * vv
        }
    };
    // (turn, vertex) of the vertices turning by more than `deg` at scale `w`, away from
    // the ends by at least `gap` (closer ones could not be kept).
    let mut cand: Vec<(f64, usize)> = Vec::new();
    let (mut jb, mut jf) = (0usize, 0usize);
    for i in 1..n - 1 {
        let si = s[i];
        if si < gap || total - si < gap {
            continue;
        }
        // the last vertex at least `w` before `v` and the first at least `w` after it
        // (the ends when closer)
        while jb + 1 < i && s[jb + 1] <= si - w {
            jb += 1;
        }
        if jf <= i {
            jf = i + 1;
        }
        while jf + 1 < n && s[jf] < si + w {
            jf += 1;
        }
        let (u, v) = (sub(c[i], c[jb]), sub(c[jf], c[i]));
        if turns(u, v) {
            cand.push((cross(u, v).atan2(dot(u, v)).abs(), i));
        }
    }
    if cand.is_empty() {
        return Vec::new();
    }
    // sharpest first; equal turns in vertex order (deterministic)
    cand.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut kept: Vec<usize> = Vec::new(); // sorted by index (= by arc length)
    for (_, i) in cand {
        let si = s[i];
        let pos = kept.partition_point(|&k| k < i);
        if pos > 0 && si - s[kept[pos - 1]] < gap {
            continue;
        }
        if pos < kept.len() && s[kept[pos]] - si < gap {
            continue;
        }
        kept.insert(pos, i);
    }
    kept
}
