//! The planar arrangement of strokes and gap segments, and its faces.
//!
//! The arrangement is stored as a constrained Delaunay triangulation (spade) whose
//! constraint edges are the stroke segments and gap segments. Before spade sees them, the
//! segments are *noded* here: every crossing (found with a grid of segment boxes and the
//! exact predicates of [`crate::intersections`]) becomes a shared vertex, and the result is snapped
//! ([`crate::snap`]) so that no vertex is closer than the snapping tolerance to another
//! vertex or segment; this repeats until no unnoded crossing is left (one or two rounds).
//! spade then only receives non-crossing constraints (a constraint through a vertex is
//! split there by spade itself); its own splitting of crossing constraints, which can
//! fail on near-degenerate input, is a last resort whose failure is reported as an error,
//! never a crash. Since spade's predicates are exact, the constraint edges form a planar
//! straight-line graph.
//!
//! A *face* of the arrangement is a connected component of triangles, where two triangles
//! are connected if they share a non-constraint edge. Faces therefore come with their
//! holes (nested components) for free, and dangling strokes simply lie inside a face with
//! the same face on both sides. Four frame vertices far outside the sketch make the
//! triangulation two-dimensional even for collinear input; the face containing the frame
//! is the unbounded face ([`UNBOUNDED`]).

use spade::handles::{FixedDirectedEdgeHandle, FixedUndirectedEdgeHandle, FixedVertexHandle};
use spade::{DelaunayTriangulation, Point2, PositionInTriangulation, Triangulation};

use crate::geom::{Point, Polyline};
use crate::intersections::{
    insert_intersections, param_along, segment_intersection, SegmentIntersection,
};
use crate::snap::snap_curves_from;
use crate::spatial::{point_key, point_map, PointMap};
use crate::stage::Stage;
use crate::{Error, Result};
use rstar::primitives::Line;
use rstar::AABB;

/// Face id of the unbounded face.
pub const UNBOUNDED: u32 = 0;

/// Vertices (at least) for which [`Arrangement::build_noded_with`] runs its hook on
/// another thread while the segments are inserted (both take about a millisecond per
/// 2,500 vertices; below, a helper thread's start-up and, on a loaded machine, its wait
/// for a time slice would cost about what it saves).
pub const OVERLAP_MIN_VERTICES: usize = 3_000;

pub(crate) use crate::triangulation::Cdt;

/// The (unconstrained) Delaunay triangulation of all arrangement vertices, the four frame
/// vertices included, with the arrangement's vertex indices (the empty-ball test uses it;
/// it skips the triangles that touch the frame).
pub(crate) type SiteDt = DelaunayTriangulation<Point2<f64>>;

/// The Delaunay triangulation of `vertices`, with their indices (spade's stable bulk load;
/// `vertices` must be distinct).
pub(crate) fn site_triangulation(vertices: Vec<Point2<f64>>) -> Result<SiteDt> {
    let n = vertices.len();
    // (spade's bulk load, checked: it is not always Delaunay on nearly collinear points)
    let dt = crate::triangulation::delaunay_triangulation(vertices).map_err(|e| {
        Error::precision(Stage::Ball, format!("Delaunay triangulation failed: {e}"))
    })?;
    if dt.num_vertices() != n {
        return Err(Error::precision(
            Stage::Ball,
            "Delaunay triangulation merged vertices",
        ));
    }
    Ok(dt)
}

/// Per-face data.
#[derive(Debug, Clone, Default)]
pub struct FaceInfo {
    /// Area in sketch units squared (for the unbounded face: the area inside the frame).
    pub area: f64,
    /// Number of triangles.
    pub n_triangles: usize,
}

/// A planar arrangement of polylines and extra segments, with its faces.
pub struct Arrangement {
    pub(crate) cdt: Cdt,
    /// Face id of every spade face, indexed by `FixedFaceHandle::index()`; the outer face
    /// of the triangulation (index 0) belongs to [`UNBOUNDED`].
    pub(crate) face_of: Vec<u32>,
    /// Per face id.
    pub faces: Vec<FaceInfo>,
    /// Number of frame vertices (the first vertices of the triangulation).
    pub(crate) n_frame: usize,
    /// The Delaunay triangulation of the same vertices, from which the constrained one
    /// was made (by [`Arrangement::build_noded`]; `None` otherwise, or when the
    /// constrained triangulation added vertices).
    pub(crate) sites: Option<SiteDt>,
    /// Whether each undirected edge of [`Arrangement::cdt`] (by index) is a segment of
    /// the arrangement (a stroke or gap piece). The segments that were edges of the
    /// Delaunay triangulation already are marked here only, not as spade constraints
    /// ([`constrain`]); always read this, never `is_constraint_edge`.
    pub(crate) segment: Vec<bool>,
}

fn to_spade(p: Point) -> Point2<f64> {
    Point2::new(p[0], p[1])
}

fn insert(cdt: &mut Cdt, p: Point, hint: FixedVertexHandle) -> Result<FixedVertexHandle> {
    cdt.insert_with_hint(to_spade(p), hint).map_err(|e| {
        Error::input(format!(
            "coordinate ({}, {}) rejected by the triangulation: {e:?}",
            p[0], p[1]
        ))
    })
}

impl Arrangement {
    /// Build the arrangement of `curves` (consecutive samples joined) and `segments`.
    ///
    /// Coordinates must be finite (the preprocessing stage guarantees it).
    pub fn build(curves: &[Polyline], segments: &[[Point; 2]]) -> Result<Arrangement> {
        let mut polys: Vec<Polyline> = curves.to_vec();
        polys.extend(segments.iter().map(|s| vec![s[0], s[1]]));
        let polys = insert_intersections(&polys);
        Self::from_noded(polys, false)
    }

    /// The arrangement of `curves` that are already noded among themselves (their
    /// crossings inserted as shared samples, as the pipeline does) and gap `segments`
    /// that meet the curves only at their end points: only the crossings among the
    /// segments are computed here, then everything is snapped at `snap_tol` (sketch
    /// units).
    pub fn build_noded(
        curves: &[Polyline],
        segments: &[[Point; 2]],
        snap_tol: f64,
    ) -> Result<Arrangement> {
        let none = None::<fn(&SiteDt, usize, bool)>;
        Ok(Self::build_noded_with(curves, segments, snap_tol, none)?.0)
    }

    /// [`Arrangement::build_noded`], and `on_sites(dt, n_frame, parallel)` on its
    /// Delaunay triangulation [`Arrangement::sites`] (the vertices, the first `n_frame`
    /// of them the frame), run while the segments are inserted into the copy that
    /// becomes the constrained triangulation: on another thread for sketches of
    /// [`OVERLAP_MIN_VERTICES`] vertices or more (`parallel` is then `false`: the
    /// function should not start threads of its own). Its result is `None` when the
    /// arrangement has no such triangulation (see [`Arrangement::sites`]).
    pub fn build_noded_with<T: Send>(
        curves: &[Polyline],
        segments: &[[Point; 2]],
        snap_tol: f64,
        on_sites: Option<impl FnOnce(&SiteDt, usize, bool) -> T + Send>,
    ) -> Result<(Arrangement, Option<T>)> {
        let prof = std::env::var_os("ALPHACONTOURS_PROFILE").is_some();
        let t = std::time::Instant::now();
        let mut polys: Vec<Polyline> = curves.to_vec();
        let samples: usize = curves.iter().map(|c| c.len()).sum();
        let budget = crate::preprocess::MAX_SAMPLES.saturating_sub(samples + 2 * segments.len());
        polys.extend(node_segments(segments, budget / 2).ok_or_else(|| {
            Error::input(format!(
                "the {} gap segments cross each other more than {} times (each crossing is \
                 a vertex of the arrangement, at most {} with the {samples} stroke samples): \
                 alpha is too large for a sketch of this many strokes; use a smaller alpha",
                segments.len(),
                budget / 2,
                crate::preprocess::MAX_SAMPLES
            ))
        })?);
        if prof {
            eprintln!(
                "  arrangement: node gaps {:.3} s",
                t.elapsed().as_secs_f64()
            );
        }
        let t = std::time::Instant::now();
        let st = snap_curves_from(&mut polys, curves.len(), snap_tol);
        if prof {
            eprintln!(
                "  arrangement: snap {:.3} s {st:?}",
                t.elapsed().as_secs_f64()
            );
        }
        let t = std::time::Instant::now();
        let r = Self::from_noded_with(polys, true, on_sites);
        if prof {
            eprintln!(
                "  arrangement: triangulation + faces {:.3} s",
                t.elapsed().as_secs_f64()
            );
        }
        r
    }

    /// `with_sites`: also build the Delaunay triangulation of the vertices for the
    /// empty-ball test ([`Arrangement::sites`]), concurrently.
    fn from_noded(polys: Vec<Polyline>, with_sites: bool) -> Result<Arrangement> {
        let none = None::<fn(&SiteDt, usize, bool)>;
        Ok(Self::from_noded_with(polys, with_sites, none)?.0)
    }

    /// [`Arrangement::from_noded`] with the hook of [`Arrangement::build_noded_with`].
    fn from_noded_with<T: Send>(
        polys: Vec<Polyline>,
        with_sites: bool,
        on_sites: Option<impl FnOnce(&SiteDt, usize, bool) -> T + Send>,
    ) -> Result<(Arrangement, Option<T>)> {
        let all = polys.iter().flatten();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in all {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(Error::input(
                    "non-finite coordinate reached the arrangement",
                ));
            }
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if lo[0] > hi[0] {
            return Err(Error::input("no samples"));
        }
        let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt();
        let pad = if diag > 0.0 {
            diag
        } else {
            1.0_f64.max(lo[0].abs().max(lo[1].abs()) * 1e-6)
        };
        let frame = [
            [lo[0] - pad, lo[1] - pad],
            [hi[0] + pad, lo[1] - pad],
            [hi[0] + pad, hi[1] + pad],
            [lo[0] - pad, hi[1] + pad],
        ];

        // Distinct vertices (frame first) and deduplicated edges, bulk loaded: after noding
        // no two edges cross, so spade's bulk CDT loader applies. Any conflict it reports
        // (rounding) is added afterwards through the splitting path.
        let total = polys.iter().map(|c| c.len()).sum::<usize>() + 4;
        let mut index: PointMap<usize> = point_map(total);
        let mut verts: Vec<Point2<f64>> = Vec::with_capacity(total);
        let mut id = |p: Point, verts: &mut Vec<Point2<f64>>| -> usize {
            *index.entry(point_key(p)).or_insert_with(|| {
                verts.push(to_spade(p));
                verts.len() - 1
            })
        };
        for p in frame {
            id(p, &mut verts);
        }
        let mut edges: Vec<[usize; 2]> = Vec::new();
        for c in &polys {
            let mut prev = None;
            for &p in c {
                let v = id(p, &mut verts);
                if let Some(u) = prev {
                    if u != v {
                        edges.push(if u < v { [u, v] } else { [v, u] });
                    }
                }
                prev = Some(v);
            }
        }
        edges.sort_unstable();
        edges.dedup();
        for v in &verts {
            spade::validate_vertex(v).map_err(|e| {
                Error::input(format!(
                    "coordinate ({}, {}) rejected by the triangulation: {e:?}",
                    v.x, v.y
                ))
            })?;
        }
        drop(index);
        let n_frame = frame.len();
        let prof = std::env::var_os("ALPHACONTOURS_PROFILE").is_some();
        let t_cdt = std::time::Instant::now();
        // One Delaunay triangulation serves both: the empty-ball test reads it as it is,
        // and a copy becomes the constrained one when the edges are inserted (most of
        // them, the stroke segments, are Delaunay edges already). That is cheaper than
        // spade's bulk constrained load next to a second triangulation.
        // (spade's panics on degenerate input are caught: the bulk constrained load below
        // is the fallback)
        let via_dt = with_sites
            .then(|| {
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    let dt = site_triangulation(verts.clone()).ok()?;
                    let t_dt = t_cdt.elapsed().as_secs_f64();
                    let overlap = on_sites.is_some()
                        && dt.num_vertices() >= OVERLAP_MIN_VERTICES
                        && crate::parallel::max_threads() >= 2;
                    let (extra, (cdt, segment, conflicts)) = crate::parallel::join(
                        overlap,
                        || on_sites.map(|f| f(&dt, n_frame, !overlap)),
                        || constrain(&dt, &edges),
                    );
                    if prof {
                        eprintln!(
                            "  arrangement: Delaunay {t_dt:.4} s, constraints {:.4} s ({})",
                            t_cdt.elapsed().as_secs_f64() - t_dt,
                            if segment.is_some() {
                                "Delaunay edges marked"
                            } else {
                                "all through spade"
                            }
                        );
                    }
                    Some((cdt, segment, Some(dt), conflicts, extra))
                }))
                .ok()
                .flatten()
            })
            .flatten();
        let (mut cdt, segment, sites, conflicts, extra) = if let Some(built) = via_dt {
            built
        } else {
            // (checked: spade's bulk loads are not always right on nearly collinear points)
            let (cdt, conflicts) = match crate::triangulation::constrained_bulk_load(&verts, &edges)
            {
                Some(built) => built,
                None => {
                    // Fallback: incremental insertion.
                    let mut cdt = Cdt::new();
                    let mut hint = FixedVertexHandle::from_index(0);
                    for v in &verts {
                        hint = insert(&mut cdt, [v.x, v.y], hint)?;
                    }
                    (cdt, edges.clone())
                }
            };
            if prof {
                eprintln!("  arrangement: CDT {:.4} s", t_cdt.elapsed().as_secs_f64());
            }
            (cdt, None, None, conflicts, None)
        };
        if prof {
            eprintln!(
                "  arrangement: {} conflicts, {} vertices, {} edges",
                conflicts.len(),
                verts.len(),
                edges.len()
            );
        }
        for [a, b] in conflicts {
            add_constraint(
                &mut cdt,
                FixedVertexHandle::from_index(a),
                FixedVertexHandle::from_index(b),
            )?;
        }

        // the sites are exactly the vertices unless splitting added some
        let sites = sites.filter(|_| cdt.num_vertices() == verts.len());
        let extra = extra.filter(|_| sites.is_some());
        // (`constrain` reports no conflicts when it marked segments itself)
        let segment = match segment {
            Some(s) => s,
            None => cdt
                .undirected_edges()
                .map(|e| e.is_constraint_edge())
                .collect(),
        };
        let mut arr = Arrangement {
            cdt,
            face_of: Vec::new(),
            faces: Vec::new(),
            n_frame,
            sites,
            segment,
        };
        let t_faces = std::time::Instant::now();
        arr.label_faces();
        if prof {
            eprintln!(
                "  arrangement: faces {:.4} s",
                t_faces.elapsed().as_secs_f64()
            );
        }
        Ok((arr, extra))
    }

    /// Union-find over spade faces across non-constraint edges.
    fn label_faces(&mut self) {
        let n = self.cdt.num_all_faces();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn find(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                let p = parent[x as usize];
                parent[x as usize] = parent[p as usize];
                x = p;
            }
            x
        }
        for e in self.cdt.undirected_edges() {
            if self.segment[e.fix().index()] {
                continue;
            }
            let d = e.as_directed();
            let (f1, f2) = (
                d.face().fix().index() as u32,
                d.rev().face().fix().index() as u32,
            );
            let (r1, r2) = (find(&mut parent, f1), find(&mut parent, f2));
            if r1 != r2 {
                // Keep the smaller root so that the outer face (0) stays the root of its set.
                let (a, b) = if r1 < r2 { (r1, r2) } else { (r2, r1) };
                parent[b as usize] = a;
            }
        }
        let mut id_of_root = vec![u32::MAX; n];
        id_of_root[find(&mut parent, 0) as usize] = UNBOUNDED;
        let mut face_of = vec![0u32; n];
        let mut next = 1u32;
        for f in 0..n as u32 {
            let r = find(&mut parent, f) as usize;
            if id_of_root[r] == u32::MAX {
                id_of_root[r] = next;
                next += 1;
            }
            face_of[f as usize] = id_of_root[r];
        }
        let mut faces = vec![FaceInfo::default(); next as usize];
        for f in self.cdt.inner_faces() {
            let id = face_of[f.fix().index()] as usize;
            faces[id].area += f.area();
            faces[id].n_triangles += 1;
        }
        self.face_of = face_of;
        self.faces = faces;
    }

    /// Number of faces (the unbounded one included).
    pub fn num_faces(&self) -> usize {
        self.faces.len()
    }

    /// Whether an edge of the triangulation is a segment of the arrangement.
    pub(crate) fn is_segment(&self, e: FixedUndirectedEdgeHandle) -> bool {
        self.segment[e.index()]
    }

    /// Face id to the left of a directed edge.
    pub(crate) fn left_face(&self, e: FixedDirectedEdgeHandle) -> u32 {
        self.face_of[self.cdt.directed_edge(e).face().fix().index()]
    }

    /// The face containing `p`; `None` when `p` lies on a constraint edge or a vertex.
    pub fn locate(&self, p: Point, hint: &mut FixedVertexHandle) -> Option<u32> {
        let pos = self.cdt.locate_with_hint(to_spade(p), *hint);
        match pos {
            PositionInTriangulation::OnFace(f) => {
                let face = self.cdt.face(f);
                *hint = face.vertices()[0].fix();
                Some(self.face_of[f.index()])
            }
            PositionInTriangulation::OnEdge(e) => {
                let edge = self.cdt.directed_edge(e);
                *hint = edge.from().fix();
                if self.is_segment(edge.fix().as_undirected()) {
                    None
                } else {
                    Some(self.face_of[edge.face().fix().index()])
                }
            }
            PositionInTriangulation::OnVertex(_) => None,
            PositionInTriangulation::OutsideOfConvexHull(_) => Some(UNBOUNDED),
            PositionInTriangulation::NoTriangulation => Some(UNBOUNDED),
        }
    }

    /// The constraint edges (the noded stroke and gap segments), once each, each from its
    /// vertex of lower index (so that distances computed from them do not depend on how
    /// the triangulation orients its edges).
    pub fn constraint_segments(&self) -> Vec<[Point; 2]> {
        self.cdt
            .undirected_edges()
            .filter(|e| self.segment[e.fix().index()])
            .map(|e| {
                let [a, b] = e.vertices();
                let (a, b) = if a.fix().index() <= b.fix().index() {
                    (a.position(), b.position())
                } else {
                    (b.position(), a.position())
                };
                [[a.x, a.y], [b.x, b.y]]
            })
            .collect()
    }

    /// Positions of all non-frame vertices (samples, gap endpoints, split points).
    pub fn vertex_positions(&self) -> Vec<Point> {
        self.cdt
            .vertices()
            .skip(self.n_frame)
            .map(|v| {
                let p = v.position();
                [p.x, p.y]
            })
            .collect()
    }
}

/// The constrained triangulation of the Delaunay triangulation `dt` with the segments
/// `edges` (vertex indices), with which of its undirected edges are segments, and the
/// segments left for [`add_constraint`] (crossings from rounding).
///
/// Most segments (the stroke segments, 78 % on the densest sketch) are Delaunay edges
/// already: they are only marked, in the returned vector, which costs a walk around one
/// vertex instead of spade's line walk and conflict bookkeeping. The others are inserted
/// through spade in the same order as before. Leaving the marked ones unknown to spade
/// changes nothing, because after noding no segment crosses another: spade flips only the
/// edges a new constraint crosses and re-triangulates inside that region, so a marked edge
/// is never touched. That is checked: if a segment conflicts, or a marked edge moved
/// (rounding), the triangulation is rebuilt with every segment a spade constraint, as
/// before (`None`: the caller reads spade's flags).
fn constrain(dt: &SiteDt, edges: &[[usize; 2]]) -> (Cdt, Option<Vec<bool>>, Vec<[usize; 2]>) {
    constrain_with(dt, edges, true)
}

/// [`constrain`]; `mark: false` takes the slow path directly (tests compare the two).
fn constrain_with(
    dt: &SiteDt,
    edges: &[[usize; 2]],
    mark: bool,
) -> (Cdt, Option<Vec<bool>>, Vec<[usize; 2]>) {
    if !mark {
        return constrain_through_spade(dt, edges);
    }
    let mut cdt = Cdt::from(dt.clone());
    let n_edges = cdt.num_undirected_edges();
    let mut segment = vec![false; n_edges];
    let mut marked: Vec<(FixedUndirectedEdgeHandle, [usize; 2])> = Vec::with_capacity(edges.len());
    let mut rest: Vec<[usize; 2]> = Vec::new();
    for &[a, b] in edges {
        let (ha, hb) = (
            FixedVertexHandle::from_index(a),
            FixedVertexHandle::from_index(b),
        );
        match cdt.get_edge_from_neighbors(ha, hb) {
            Some(e) => {
                let u = e.fix().as_undirected();
                segment[u.index()] = true;
                marked.push((u, [a, b]));
            }
            None => rest.push([a, b]),
        }
    }
    let mut clean = true;
    for &[a, b] in &rest {
        let (a, b) = (
            FixedVertexHandle::from_index(a),
            FixedVertexHandle::from_index(b),
        );
        if cdt.try_add_constraint(a, b).is_empty() && !cdt.exists_constraint(a, b) {
            clean = false;
            break;
        }
    }
    clean = clean
        && cdt.num_undirected_edges() == n_edges
        && marked.iter().all(|&(u, [a, b])| {
            let [p, q] = cdt.undirected_edge(u).vertices().map(|v| v.fix().index());
            (p, q) == (a, b) || (p, q) == (b, a)
        });
    if clean {
        for e in cdt.undirected_edges() {
            if e.is_constraint_edge() {
                segment[e.fix().index()] = true;
            }
        }
        return (cdt, Some(segment), Vec::new());
    }
    constrain_through_spade(dt, edges)
}

/// Every segment a spade constraint (the slow path of [`constrain`]).
fn constrain_through_spade(
    dt: &SiteDt,
    edges: &[[usize; 2]],
) -> (Cdt, Option<Vec<bool>>, Vec<[usize; 2]>) {
    let mut cdt = Cdt::from(dt.clone());
    let mut conflicts = Vec::new();
    for &[a, b] in edges {
        let (a, b) = (
            FixedVertexHandle::from_index(a),
            FixedVertexHandle::from_index(b),
        );
        if cdt.try_add_constraint(a, b).is_empty() && !cdt.exists_constraint(a, b) {
            // crosses a constraint (rounding): split by the caller
            conflicts.push([a.index(), b.index()]);
        }
    }
    (cdt, None, conflicts)
}

/// Add a constraint. After noding it crosses no other constraint; if rounding left a
/// crossing anyway, spade splits it, and a failure there becomes an error.
fn add_constraint(cdt: &mut Cdt, a: FixedVertexHandle, b: FixedVertexHandle) -> Result<()> {
    if cdt.can_add_constraint(a, b) {
        cdt.add_constraint(a, b);
        return Ok(());
    }
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        cdt.add_constraint_and_split(a, b, |p| p);
    }));
    r.map_err(|_| {
        Error::precision(
            Stage::Arrangement,
            "the triangulation could not split a crossing constraint (near-degenerate input)",
        )
    })
}

/// Gap segments per thread of [`node_segments`] (at least).
const PARALLEL_MIN_SEGMENTS: usize = 4096;

/// Split segments at their mutual intersections (pairs sharing an end point only touch
/// there and are skipped); each segment becomes a polyline through its split points.
/// `None` when they cross more than `max_crossings` times (counted, on every thread,
/// before the memory for more is taken).
///
/// The pairs `i < j` whose boxes meet ([`crate::nearest::SegmentBoxes`]) are intersected
/// once each, in increasing `j` for each `i`, in chunks of `i` on several threads on
/// large inputs; the points are then handed to both segments in the order of `i` (as a
/// single loop would), and every segment's points sorted along it, again in chunks. The
/// result does not depend on the number of threads.
fn node_segments(segments: &[[Point; 2]], max_crossings: usize) -> Option<Vec<Polyline>> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

    let boxes = crate::nearest::SegmentBoxes::new(
        segments
            .iter()
            .enumerate()
            .map(|(i, s)| (Line::new(s[0], s[1]), i))
            .collect(),
    );
    let counted = AtomicUsize::new(0);
    let exceeded = AtomicBool::new(false);
    // (i, j, point) for every crossing of segments i < j, in the order of i
    let crossings: Vec<(u32, u32, Point)> =
        crate::parallel::map_even_chunks(segments.len(), PARALLEL_MIN_SEGMENTS, |range| {
            let mut out = Vec::new();
            let mut others: Vec<usize> = Vec::new();
            for i in range {
                if exceeded.load(Ordering::Relaxed) {
                    break;
                }
                let s = segments[i];
                let env = AABB::from_corners(s[0], s[1]);
                // the later segments whose boxes meet this one's, once each, in index order
                others.clear();
                boxes.for_each_meeting(env.lower(), env.upper(), |_, j| {
                    if j > i {
                        others.push(j);
                    }
                });
                others.sort_unstable();
                others.dedup();
                for &j in &others {
                    let t = segments[j];
                    if s[0] == t[0] || s[0] == t[1] || s[1] == t[0] || s[1] == t[1] {
                        continue;
                    }
                    let hit = segment_intersection(s[0], s[1], t[0], t[1]);
                    if hit.is_some() && counted.fetch_add(1, Ordering::Relaxed) >= max_crossings {
                        exceeded.store(true, Ordering::Relaxed);
                        return out;
                    }
                    match hit {
                        Some(SegmentIntersection::Point(p)) => out.push((i as u32, j as u32, p)),
                        Some(SegmentIntersection::Overlap(p, q)) => {
                            out.push((i as u32, j as u32, p));
                            out.push((i as u32, j as u32, q));
                        }
                        None => {}
                    }
                }
            }
            out
        })
        .concat();
    if exceeded.load(Ordering::Relaxed) {
        return None;
    }
    let mut splits: Vec<Vec<Point>> = vec![Vec::new(); segments.len()];
    for &(i, j, p) in &crossings {
        splits[i as usize].push(p);
        splits[j as usize].push(p);
    }
    drop(crossings);
    let splits = &splits;
    Some(
        crate::parallel::map_even_chunks(segments.len(), PARALLEL_MIN_SEGMENTS, |range| {
            range
                .map(|i| {
                    let s = segments[i];
                    let mut pts: Vec<Point> = splits[i]
                        .iter()
                        .copied()
                        .filter(|p| *p != s[0] && *p != s[1])
                        .collect();
                    pts.sort_by(|p, q| {
                        param_along(s[0], s[1], *p).total_cmp(&param_along(s[0], s[1], *q))
                    });
                    let mut out = Vec::with_capacity(pts.len() + 2);
                    out.push(s[0]);
                    out.extend(pts);
                    out.push(s[1]);
                    out.dedup();
                    out
                })
                .collect::<Vec<Polyline>>()
        })
        .concat(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, s: f64, n: usize) -> Polyline {
        let mut p = Vec::new();
        let c = [[x0, y0], [x0 + s, y0], [x0 + s, y0 + s], [x0, y0 + s]];
        for k in 0..4 {
            let (a, b) = (c[k], c[(k + 1) % 4]);
            for i in 0..n {
                let t = i as f64 / n as f64;
                p.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
        p.push(p[0]);
        p
    }

    #[test]
    fn closed_square_has_one_bounded_face() {
        let arr = Arrangement::build(&[square(0., 0., 10., 5)], &[]).unwrap();
        assert_eq!(arr.num_faces(), 2);
        assert!((arr.faces[1].area - 100.0).abs() < 1e-9);
        let mut h = FixedVertexHandle::from_index(0);
        assert_eq!(arr.locate([5., 5.], &mut h), Some(1));
        assert_eq!(arr.locate([50., 5.], &mut h), Some(UNBOUNDED));
    }

    #[test]
    fn nested_squares_give_annulus_and_hole() {
        let arr =
            Arrangement::build(&[square(0., 0., 10., 5), square(3., 3., 4., 3)], &[]).unwrap();
        assert_eq!(arr.num_faces(), 3);
        let mut h = FixedVertexHandle::from_index(0);
        let ring = arr.locate([1., 1.], &mut h).unwrap();
        let hole = arr.locate([5., 5.], &mut h).unwrap();
        assert_ne!(ring, hole);
        assert!((arr.faces[ring as usize].area - 84.0).abs() < 1e-9);
        assert!((arr.faces[hole as usize].area - 16.0).abs() < 1e-9);
    }

    #[test]
    fn crossing_segments_are_split_and_dangling_strokes_stay_in_their_face() {
        // A square cut by a diagonal segment that is given as an extra segment, plus a
        // dangling stroke inside the lower-right half.
        let curves = vec![square(0., 0., 10., 1), vec![[6., 2.], [8., 3.]]];
        let seg = [[[-1., -1.], [11., 11.]]];
        let arr = Arrangement::build(&curves, &seg).unwrap();
        // faces: unbounded, two triangles of the square
        assert_eq!(arr.num_faces(), 3);
        let mut h = FixedVertexHandle::from_index(0);
        let a = arr.locate([2., 8.], &mut h).unwrap();
        let b = arr.locate([8., 2.], &mut h).unwrap();
        assert!(a != b && a != UNBOUNDED && b != UNBOUNDED);
        assert!((arr.faces[a as usize].area - 50.0).abs() < 1e-9);
        assert!((arr.faces[b as usize].area - 50.0).abs() < 1e-9);
    }

    #[test]
    fn collinear_input_is_fine() {
        let arr = Arrangement::build(&[vec![[0., 0.], [1., 0.], [2., 0.]]], &[]).unwrap();
        assert_eq!(arr.num_faces(), 1);
        assert_eq!(arr.constraint_segments().len(), 2);
    }

    #[test]
    fn overlapping_collinear_strokes_merge() {
        let curves = vec![
            vec![[0., 0.], [2., 0.]],
            vec![[1., 0.], [3., 0.]],
            vec![[0., 0.], [2., 0.]],
        ];
        let arr = Arrangement::build(&curves, &[]).unwrap();
        assert_eq!(arr.constraint_segments().len(), 3);
    }

    /// The arrangement made from one Delaunay triangulation (what the pipeline builds) and
    /// spade's bulk constrained load give the same faces and the same constraint segments,
    /// on random strokes and gap segments and on a lattice (many cocircular vertices, where
    /// the two triangulations differ).
    #[test]
    fn marking_delaunay_edges_gives_the_same_triangulation_as_spade_constraints() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..6 {
            // random strokes (noded) and a lattice with diagonals (cocircular ties)
            let mut polys: Vec<Polyline> = (0..40)
                .map(|_| {
                    let (x, y) = (100.0 * rnd(), 100.0 * rnd());
                    (0..10)
                        .map(|k| [x + 2.0 * k as f64 * rnd(), y + 2.0 * k as f64 * rnd()])
                        .collect()
                })
                .collect();
            if case % 2 == 1 {
                for i in 0..=5 {
                    let f = i as f64 * 10.0;
                    polys.push(crate::test_support::line([f, 0.], [f, 50.], 5));
                    polys.push(crate::test_support::line([0., f], [50., f], 5));
                    polys.push(vec![[f, 0.], [50.0, 50.0 - f]]);
                }
            }
            let polys = insert_intersections(&polys);
            let mut index: PointMap<usize> = point_map(0);
            let mut verts: Vec<Point2<f64>> = Vec::new();
            let mut edges: Vec<[usize; 2]> = Vec::new();
            for c in &polys {
                let mut prev: Option<usize> = None;
                for &p in c {
                    let v = *index.entry(point_key(p)).or_insert_with(|| {
                        verts.push(to_spade(p));
                        verts.len() - 1
                    });
                    if let Some(u) = prev.filter(|&u| u != v) {
                        edges.push([u.min(v), u.max(v)]);
                    }
                    prev = Some(v);
                }
            }
            edges.sort_unstable();
            edges.dedup();
            let dt = site_triangulation(verts).unwrap();
            let (fast, marked, c1) = constrain_with(&dt, &edges, true);
            let (slow, flags, c2) = constrain_with(&dt, &edges, false);
            assert!(c1.is_empty() && c2.is_empty() && flags.is_none());
            let marked = marked.expect("no conflicts: the fast path");
            let by_vertices = |cdt: &Cdt, seg: &dyn Fn(usize) -> bool| {
                let mut all: Vec<([usize; 2], bool)> = cdt
                    .undirected_edges()
                    .map(|e| {
                        let [a, b] = e.vertices().map(|v| v.fix().index());
                        ([a.min(b), a.max(b)], seg(e.fix().index()))
                    })
                    .collect();
                all.sort_unstable();
                all
            };
            let a = by_vertices(&fast, &|i| marked[i]);
            let spade_flags: Vec<bool> = slow
                .undirected_edges()
                .map(|e| e.is_constraint_edge())
                .collect();
            let b = by_vertices(&slow, &|i| spade_flags[i]);
            assert_eq!(a, b, "case {case}");
            assert_eq!(a.iter().filter(|x| x.1).count(), edges.len());
            // and some segments were not Delaunay edges, so both parts ran
            assert!(fast.num_constraints() > 0 && fast.num_constraints() < edges.len());
        }
    }

    #[test]
    fn delaunay_then_constraints_matches_the_bulk_constrained_load() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut cases: Vec<(Vec<Polyline>, Vec<[Point; 2]>)> = Vec::new();
        for _ in 0..4 {
            let curves: Vec<Polyline> = (0..30)
                .map(|_| {
                    let (x, y) = (100.0 * rnd(), 100.0 * rnd());
                    (0..8)
                        .map(|k| [x + 3.0 * k as f64 * rnd(), y + 3.0 * k as f64 * rnd()])
                        .collect()
                })
                .collect();
            let segs: Vec<[Point; 2]> = (0..20)
                .map(|_| {
                    let a = [100.0 * rnd(), 100.0 * rnd()];
                    [a, [a[0] + 20.0 * rnd() - 10.0, a[1] + 20.0 * rnd() - 10.0]]
                })
                .collect();
            cases.push((curves, segs));
        }
        // a lattice of unit squares, as strokes, and the diagonals of some of them
        let mut lattice: Vec<Polyline> = (0..=6)
            .map(|i| crate::test_support::line([i as f64, 0.], [i as f64, 6.], 6))
            .collect();
        lattice
            .extend((0..=6).map(|j| crate::test_support::line([0., j as f64], [6., j as f64], 6)));
        let diagonals = (0..6)
            .map(|i| [[i as f64, 0.], [6.0, 6.0 - i as f64]])
            .collect();
        cases.push((lattice, diagonals));
        for (curves, segs) in cases {
            let mut polys = curves.clone();
            polys.extend(segs.iter().map(|s| vec![s[0], s[1]]));
            let polys = insert_intersections(&polys);
            let via_dt = Arrangement::from_noded(polys.clone(), true).unwrap();
            let bulk = Arrangement::from_noded(polys, false).unwrap();
            assert!(via_dt.sites.is_some() && bulk.sites.is_none());
            assert_eq!(via_dt.num_faces(), bulk.num_faces());
            let sorted = |a: &Arrangement| {
                let mut s = a.constraint_segments();
                s.sort_by(|x, y| x.partial_cmp(y).unwrap());
                s
            };
            assert_eq!(sorted(&via_dt), sorted(&bulk));
            // the same face (by area) at random points
            let (mut h1, mut h2) = (
                FixedVertexHandle::from_index(0),
                FixedVertexHandle::from_index(0),
            );
            for _ in 0..500 {
                let p = [110.0 * rnd() - 5.0, 110.0 * rnd() - 5.0];
                match (via_dt.locate(p, &mut h1), bulk.locate(p, &mut h2)) {
                    (Some(a), Some(b)) => {
                        let (fa, fb) = (&via_dt.faces[a as usize], &bulk.faces[b as usize]);
                        assert_eq!(a == UNBOUNDED, b == UNBOUNDED);
                        assert!((fa.area - fb.area).abs() <= 1e-9 * fb.area.max(1.0));
                    }
                    (a, b) => assert_eq!(a.is_none(), b.is_none()),
                }
            }
            // and the same empty-ball decisions, by face area
            for alpha in [0.5, 2.0, 6.0] {
                let decided = |a: &Arrangement| {
                    let t = crate::ball::empty_ball_test(
                        a,
                        alpha,
                        crate::options::BallDistance::Segments,
                    )
                    .unwrap();
                    let mut v: Vec<(bool, f64)> = a
                        .faces
                        .iter()
                        .zip(&t.exterior)
                        .map(|(f, &e)| (e, f.area))
                        .collect();
                    v.sort_by(|x, y| x.partial_cmp(y).unwrap());
                    v
                };
                let (x, y) = (decided(&via_dt), decided(&bulk));
                for ((e1, a1), (e2, a2)) in x.iter().zip(&y) {
                    assert_eq!(e1, e2, "alpha {alpha}");
                    assert!((a1 - a2).abs() <= 1e-9 * a2.max(1.0));
                }
            }
        }
    }
}
