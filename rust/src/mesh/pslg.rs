//! The planar straight-line graph (PSLG) of a shape: what the constrained triangulation
//! receives.
//!
//! Input: the contours (closed rings, any orientation) and the stroke samples. Output:
//! distinct vertices (contour points first, then stroke samples, then crossing points),
//! the constraint segments, and the vertex of every stroke sample. Steps:
//!
//! 1. crossings between contour edges are inserted as shared vertices, with the exact
//!    predicates of [`crate::intersections::insert_intersections`];
//! 2. vertices closer than `tol` are merged (transitively; the earliest point of a
//!    cluster keeps its coordinates, so contour points win over stroke samples);
//! 3. every segment is split at the vertices within `tol` of its interior (a stroke
//!    sample on the boundary, a touching contour, a collinear overlap);
//! 4. steps 1-3 repeat while splitting created a new crossing (rare: a split moves a
//!    segment by less than `tol`);
//! 5. segments occurring an even number of times (an overlap traversed twice, a
//!    zero-width antenna) are removed: they do not change the even-odd region.
//!
//! Afterwards no two vertices are closer than `tol`, no vertex lies within `tol` of a
//! segment it is not an end of, no two segments cross, and every vertex has an even
//! number of segments (they form closed curves), which is what the even-odd labelling of
//! the triangulation needs.

use crate::geom::{cross, dist2, dot, sub, Point, Polyline};
use crate::intersections::insert_intersections;
use crate::parallel;
use crate::spatial::{point_key, point_map, PointIndex, PointMap};
use crate::{Error, Result};

use super::MeshInfo;

/// Rounds of crossing insertion and splitting before giving up.
const MAX_ROUNDS: usize = 6;

/// Items per thread below which a query loop runs on the calling thread alone.
const MIN_WORK_PER_THREAD: usize = 20_000;

/// `query(i, out)` for every `i` in `0..n`, pushing its results to `out`: on
/// [`parallel::max_threads`] threads in contiguous chunks when there is enough work, the
/// results concatenated in order of `i` (the output does not depend on the number of
/// threads; `ALPHACONTOURS_THREADS=1` runs it on the calling thread).
fn parallel_queries<T: Send>(n: usize, query: impl Fn(usize, &mut Vec<T>) + Sync) -> Vec<T> {
    let parts = parallel::map_even_chunks(n, MIN_WORK_PER_THREAD, |range| {
        let mut out = Vec::new();
        for i in range {
            query(i, &mut out);
        }
        out
    });
    if parts.len() == 1 {
        return parts.into_iter().next().unwrap_or_default();
    }
    parts.into_iter().flatten().collect()
}

/// The grid of `points` (their indices) the merge and the split query: cells of twice the
/// mean segment length.
fn vertex_index(points: &[Point], segments: &[[u32; 2]]) -> PointIndex {
    let cell = 2.0 * mean_length(points, segments);
    PointIndex::new(
        points
            .iter()
            .enumerate()
            .map(|(i, &p)| (p, i as u32))
            .collect(),
        cell,
    )
}

/// A PSLG ready for the constrained triangulation.
#[derive(Debug, Clone)]
pub struct Pslg {
    /// Distinct vertices.
    pub points: Vec<Point>,
    /// Constraint segments (vertex indices), each once, none of zero length.
    pub segments: Vec<[u32; 2]>,
    /// For every stroke sample (all strokes concatenated), its vertex.
    pub sample_vertex: Vec<u32>,
}

/// Union-find with path halving; the smaller index stays the root.
struct Dsu(Vec<u32>);

impl Dsu {
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = p;
            x = p;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        self.0[hi as usize] = lo;
        true
    }
}

/// Mean length of the segments of `rings` (1 when there is none): the cell size of the
/// point grids.
fn mean_length(points: &[Point], segments: &[[u32; 2]]) -> f64 {
    let mut sum = 0.0;
    for s in segments {
        sum += dist2(points[s[0] as usize], points[s[1] as usize]).sqrt();
    }
    if segments.is_empty() || sum.is_nan() || sum <= 0.0 || !sum.is_finite() {
        1.0
    } else {
        sum / segments.len() as f64
    }
}

/// Distinct points of `rings` then `samples` (exact duplicates share an index), the
/// segments of the rings, and the index of every sample.
fn index_points(rings: &[Polyline], samples: &[Point]) -> (Vec<Point>, Vec<[u32; 2]>, Vec<u32>) {
    let total = rings.iter().map(|r| r.len()).sum::<usize>() + samples.len();
    let mut map: PointMap<u32> = point_map(total);
    let mut points: Vec<Point> = Vec::with_capacity(total);
    let mut id = |p: Point, points: &mut Vec<Point>| -> u32 {
        *map.entry(point_key(p)).or_insert_with(|| {
            points.push(p);
            (points.len() - 1) as u32
        })
    };
    let mut segments = Vec::with_capacity(total);
    for ring in rings {
        let ids: Vec<u32> = ring.iter().map(|&p| id(p, &mut points)).collect();
        for w in ids.windows(2) {
            if w[0] != w[1] {
                segments.push([w[0], w[1]]);
            }
        }
    }
    let sample_vertex = samples.iter().map(|&p| id(p, &mut points)).collect();
    (points, segments, sample_vertex)
}

/// Step 2: merge vertices closer than `tol`. Returns the number of merged points and
/// relabels `segments` and `samples` (segments of zero length are dropped).
fn merge_close(
    points: &mut Vec<Point>,
    segments: &mut Vec<[u32; 2]>,
    samples: &mut [u32],
    tol: f64,
) -> usize {
    let tol2 = tol * tol;
    let index = vertex_index(points, segments);
    let pts: &[Point] = points;
    let pairs: Vec<(u32, u32)> = parallel_queries(pts.len(), |i, out| {
        let p = pts[i];
        let (lo, hi) = ([p[0] - tol, p[1] - tol], [p[0] + tol, p[1] + tol]);
        index.for_each_in_box(lo, hi, |j, q| {
            if j as usize > i && dist2(p, q) < tol2 {
                out.push((i as u32, j));
            }
        });
    });
    let mut dsu = Dsu((0..points.len() as u32).collect());
    let mut any = false;
    for (i, j) in pairs {
        any |= dsu.union(i, j);
    }
    if !any {
        return 0;
    }
    let n = points.len();
    let mut new_id = vec![u32::MAX; n];
    let mut kept = Vec::with_capacity(n);
    for i in 0..n {
        let r = dsu.find(i as u32) as usize;
        if r == i {
            new_id[i] = kept.len() as u32;
            kept.push(points[i]);
        }
    }
    let label: Vec<u32> = (0..n)
        .map(|i| new_id[dsu.find(i as u32) as usize])
        .collect();
    let merged = n - kept.len();
    *points = kept;
    for s in segments.iter_mut() {
        *s = [label[s[0] as usize], label[s[1] as usize]];
    }
    segments.retain(|s| s[0] != s[1]);
    for v in samples.iter_mut() {
        *v = label[*v as usize];
    }
    merged
}

/// Step 3: split every segment at the vertices within `tol` of its interior. Returns the
/// number of split points inserted.
fn split_at_vertices(points: &[Point], segments: &mut Vec<[u32; 2]>, tol: f64) -> usize {
    let tol2 = tol * tol;
    let index = vertex_index(points, segments);
    // (segment, parameter, vertex)
    let segs: &[[u32; 2]] = segments;
    let mut splits: Vec<(u32, f64, u32)> = parallel_queries(segs.len(), |si, splits| {
        let s = segs[si];
        let (a, b) = (points[s[0] as usize], points[s[1] as usize]);
        let ab = sub(b, a);
        let ab2 = dot(ab, ab);
        let len = ab2.sqrt();
        let lo = [a[0].min(b[0]) - tol, a[1].min(b[1]) - tol];
        let hi = [a[0].max(b[0]) + tol, a[1].max(b[1]) + tol];
        index.for_each_in_box(lo, hi, |j, p| {
            if j == s[0] || j == s[1] {
                return;
            }
            let ap = sub(p, a);
            let c = cross(ab, ap);
            if c * c >= tol2 * ab2 {
                return; // farther than tol from the line
            }
            let t = dot(ap, ab) / ab2;
            if t * len > tol && (1.0 - t) * len > tol {
                splits.push((si as u32, t, j));
            }
        });
    });
    if splits.is_empty() {
        return 0;
    }
    splits.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)));
    splits.dedup_by(|x, y| x.0 == y.0 && x.2 == y.2);
    let n_split = splits.len();
    let mut out = Vec::with_capacity(segments.len() + n_split);
    let mut k = 0;
    for (si, s) in segments.iter().enumerate() {
        let mut prev = s[0];
        while k < splits.len() && splits[k].0 as usize == si {
            let v = splits[k].2;
            if v != prev {
                out.push([prev, v]);
                prev = v;
            }
            k += 1;
        }
        if prev != s[1] {
            out.push([prev, s[1]]);
        }
    }
    *segments = out;
    n_split
}

/// Step 1 (and 4): insert the crossings of `segments` as vertices. Returns the number of
/// new vertices.
fn insert_crossings(points: &mut Vec<Point>, segments: &mut Vec<[u32; 2]>) -> usize {
    let polys: Vec<Polyline> = segments
        .iter()
        .map(|s| vec![points[s[0] as usize], points[s[1] as usize]])
        .collect();
    let noded = insert_intersections(&polys);
    if noded.iter().all(|p| p.len() == 2) {
        return 0;
    }
    let mut map: PointMap<u32> = point_map(points.len());
    for (i, &p) in points.iter().enumerate() {
        map.entry(point_key(p)).or_insert(i as u32);
    }
    let n0 = points.len();
    let mut out = Vec::with_capacity(segments.len() * 2);
    for poly in &noded {
        let mut prev: Option<u32> = None;
        for &p in poly {
            let v = *map.entry(point_key(p)).or_insert_with(|| {
                points.push(p);
                (points.len() - 1) as u32
            });
            if let Some(u) = prev {
                if u != v {
                    out.push([u, v]);
                }
            }
            prev = Some(v);
        }
    }
    *segments = out;
    points.len() - n0
}

/// Step 5: keep the segments of odd multiplicity (once each, in first-occurrence order).
/// Returns the number removed.
fn keep_odd(segments: &mut Vec<[u32; 2]>) -> usize {
    let n = segments.len();
    let mut keyed: Vec<(u64, u32)> = segments
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (a, b) = (s[0].min(s[1]) as u64, s[0].max(s[1]) as u64);
            ((a << 32) | b, i as u32)
        })
        .collect();
    keyed.sort_unstable();
    let mut keep = vec![false; n];
    let mut i = 0;
    while i < keyed.len() {
        let mut j = i;
        while j < keyed.len() && keyed[j].0 == keyed[i].0 {
            j += 1;
        }
        if (j - i) % 2 == 1 {
            keep[keyed[i].1 as usize] = true;
        }
        i = j;
    }
    let mut k = 0;
    segments.retain(|_| {
        k += 1;
        keep[k - 1]
    });
    n - segments.len()
}

/// Drop the vertices that are neither segment ends nor stroke samples (the ends of
/// removed segments), keeping the order of the others.
fn drop_unused(pslg: &mut Pslg) {
    let n = pslg.points.len();
    let mut used = vec![false; n];
    for s in &pslg.segments {
        used[s[0] as usize] = true;
        used[s[1] as usize] = true;
    }
    for &v in &pslg.sample_vertex {
        used[v as usize] = true;
    }
    if used.iter().all(|&u| u) {
        return;
    }
    let mut new_id = vec![u32::MAX; n];
    let mut kept = Vec::with_capacity(n);
    for i in 0..n {
        if used[i] {
            new_id[i] = kept.len() as u32;
            kept.push(pslg.points[i]);
        }
    }
    pslg.points = kept;
    for s in pslg.segments.iter_mut() {
        *s = [new_id[s[0] as usize], new_id[s[1] as usize]];
    }
    for v in pslg.sample_vertex.iter_mut() {
        *v = new_id[*v as usize];
    }
}

/// The PSLG of `contours` (rings, the first point not repeated) and the stroke `samples`,
/// cleaned at tolerance `tol` (sketch units). Counters go to `info`.
pub fn build_pslg(
    contours: &[Polyline],
    samples: &[Point],
    tol: f64,
    info: &mut MeshInfo,
) -> Result<Pslg> {
    let rings: Vec<Polyline> = contours
        .iter()
        .filter(|c| !c.is_empty())
        .map(|c| {
            let mut r = c.clone();
            if r.len() >= 2 && r.first() == r.last() {
                r.pop();
            }
            r.push(r[0]);
            r
        })
        .collect();
    let (mut points, mut segments, mut sample_vertex) = index_points(&rings, samples);
    // exact duplicates count as merged points (the closing points of the rings aside)
    let n_input = rings.iter().map(|r| r.len() - 1).sum::<usize>() + samples.len();
    info.merged_points += n_input.saturating_sub(points.len());
    let mut converged = false;
    for _ in 0..MAX_ROUNDS {
        let crossings = insert_crossings(&mut points, &mut segments);
        info.crossings += crossings;
        if crossings == 0 && info.rounds > 0 {
            converged = true;
            break;
        }
        info.merged_points += merge_close(&mut points, &mut segments, &mut sample_vertex, tol);
        info.split_segments += split_at_vertices(&points, &mut segments, tol);
        info.rounds += 1;
    }
    if !converged {
        return Err(Error::internal(
            crate::stage::Stage::Triangulate,
            format!(
                "contour edges still cross after {MAX_ROUNDS} rounds of splitting; the \
                 contours are too degenerate to triangulate"
            ),
        ));
    }
    info.dropped_segments += keep_odd(&mut segments);
    if segments.len() < 3 {
        return Err(Error::input(
            "the contours enclose no area (fewer than 3 boundary edges left)",
        ));
    }
    let mut pslg = Pslg {
        points,
        segments,
        sample_vertex,
    };
    drop_unused(&mut pslg);
    Ok(pslg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, s: f64) -> Polyline {
        vec![[x0, y0], [x0 + s, y0], [x0 + s, y0 + s], [x0, y0 + s]]
    }

    #[test]
    fn sample_on_an_edge_splits_it_and_near_duplicates_merge() {
        let mut info = MeshInfo::default();
        let samples = [[5.0, 1e-15], [10.0 + 1e-15, 10.0], [5.0, 5.0]];
        let p = build_pslg(&[square(0., 0., 10.)], &samples, 1e-11, &mut info).unwrap();
        assert_eq!(p.points.len(), 6); // 4 corners, the split point, the free sample
        assert_eq!(p.segments.len(), 5);
        assert_eq!(p.sample_vertex[1], 2, "merged onto the corner");
        assert_eq!(info.merged_points, 1);
        assert_eq!(info.split_segments, 1);
    }

    #[test]
    fn crossing_squares_are_noded_and_antennas_dropped() {
        let mut info = MeshInfo::default();
        // two overlapping squares; and an antenna (a ring going out and back)
        let antenna = vec![[20., 0.], [30., 0.]];
        let p = build_pslg(
            &[square(0., 0., 10.), square(5., 5., 10.), antenna],
            &[],
            1e-11,
            &mut info,
        )
        .unwrap();
        assert_eq!(info.crossings, 2);
        assert_eq!(info.dropped_segments, 2);
        assert_eq!(p.segments.len(), 12);
        assert_eq!(p.points.len(), 10);
    }
}
