//! The constrained Delaunay triangulation (spade) of a [`Pslg`], its even-odd labelling,
//! the conforming feet on the boundary, optional quality refinement, and the output
//! arrays.

use std::collections::HashSet;
use std::panic::{catch_unwind, AssertUnwindSafe};

use spade::handles::{FixedDirectedEdgeHandle, FixedVertexHandle};
use spade::{AngleLimit, Point2, RefinementParameters, Triangulation};

use crate::geom::{dist2, dot, orient2d, sub, Point};
use crate::{Error, Result};

use super::pslg::Pslg;
use super::{MeshInfo, MeshOptions};

pub(crate) use crate::triangulation::Cdt;

const STAGE: crate::stage::Stage = crate::stage::Stage::Triangulate;

fn to_spade(p: Point) -> Point2<f64> {
    Point2::new(p[0], p[1])
}

fn pos(cdt: &Cdt, v: FixedVertexHandle) -> Point {
    let p = cdt.vertex(v).position();
    [p.x, p.y]
}

/// Bulk-load the CDT of `pslg`; vertex `i` of the triangulation is `pslg.points[i]`.
pub(crate) fn build_cdt(pslg: &Pslg) -> Result<Cdt> {
    let verts: Vec<Point2<f64>> = pslg.points.iter().map(|&p| to_spade(p)).collect();
    for v in &verts {
        spade::validate_vertex(v).map_err(|e| {
            Error::input(format!(
                "coordinate ({}, {}) rejected by the triangulation: {e:?}",
                v.x, v.y
            ))
        })?;
    }
    let edges: Vec<[usize; 2]> = pslg
        .segments
        .iter()
        .map(|s| [s[0] as usize, s[1] as usize])
        .collect();
    // (checked: spade's bulk loads are not always right on nearly collinear points)
    let (mut cdt, conflicts) = match crate::triangulation::constrained_bulk_load(&verts, &edges) {
        Some(built) => built,
        None => {
            // incremental fallback: every vertex, then every segment
            let mut cdt = Cdt::new();
            for v in &verts {
                cdt.insert(*v).map_err(|e| {
                    Error::internal(STAGE, format!("vertex insertion failed: {e:?}"))
                })?;
            }
            if cdt.num_vertices() != verts.len() {
                return Err(Error::internal(
                    STAGE,
                    "duplicate vertices reached the triangulation",
                ));
            }
            (cdt, edges)
        }
    };
    for [a, b] in conflicts {
        let (a, b) = (
            FixedVertexHandle::from_index(a),
            FixedVertexHandle::from_index(b),
        );
        if cdt.can_add_constraint(a, b) {
            cdt.add_constraint(a, b);
            continue;
        }
        catch_unwind(AssertUnwindSafe(|| {
            cdt.add_constraint_and_split(a, b, |p| p);
        }))
        .map_err(|_| {
            Error::internal(
                STAGE,
                "the triangulation could not split a crossing contour edge (near-degenerate contours)",
            )
        })?;
    }
    if cdt.num_inner_faces() == 0 {
        return Err(Error::input(
            "the contours enclose no area: all their points are collinear",
        ));
    }
    Ok(cdt)
}

/// Even-odd label of every face (indexed by `FixedFaceHandle::index()`, the outer face
/// 0 included): `true` inside the shape. Faces are grouped into components connected
/// across non-constraint edges; the parity flips across every constraint edge, starting
/// from 0 at the outer face. Combinatorial, no geometric test.
pub(crate) fn label_inside(cdt: &Cdt) -> Result<Vec<bool>> {
    let n = cdt.num_all_faces();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let p = parent[parent[x as usize] as usize];
            parent[x as usize] = p;
            x = p;
        }
        x
    }
    let mut crossings: Vec<(u32, u32)> = Vec::new();
    for e in cdt.undirected_edges() {
        let d = e.as_directed();
        let (f1, f2) = (
            d.face().fix().index() as u32,
            d.rev().face().fix().index() as u32,
        );
        if e.is_constraint_edge() {
            crossings.push((f1, f2));
            continue;
        }
        let (r1, r2) = (find(&mut parent, f1), find(&mut parent, f2));
        if r1 != r2 {
            let (a, b) = if r1 < r2 { (r1, r2) } else { (r2, r1) };
            parent[b as usize] = a;
        }
    }
    // component graph across constraint edges
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (f1, f2) in crossings {
        let (r1, r2) = (find(&mut parent, f1), find(&mut parent, f2));
        if r1 == r2 {
            return Err(Error::internal(
                STAGE,
                "inconsistent even-odd labelling: a contour edge has the same region on both sides",
            ));
        }
        adj[r1 as usize].push(r2);
        adj[r2 as usize].push(r1);
    }
    let mut parity = vec![u8::MAX; n];
    let root = find(&mut parent, 0);
    parity[root as usize] = 0;
    let mut stack = vec![root];
    while let Some(c) = stack.pop() {
        let pc = parity[c as usize];
        for &d in &adj[c as usize] {
            let pd = &mut parity[d as usize];
            if *pd == u8::MAX {
                *pd = 1 - pc;
                stack.push(d);
            } else if *pd == pc {
                return Err(Error::internal(
                    STAGE,
                    "inconsistent even-odd labelling: the contour edges do not form closed curves",
                ));
            }
        }
    }
    (0..n as u32)
        .map(|f| match parity[find(&mut parent, f) as usize] {
            u8::MAX => Err(Error::internal(
                STAGE,
                "unlabelled triangles in the even-odd pass",
            )),
            p => Ok(p == 1),
        })
        .collect()
}

/// The directed boundary edges `(from, to)`, inside on their left.
fn boundary_edges(cdt: &Cdt, inside: &[bool]) -> HashSet<(u32, u32)> {
    let mut out = HashSet::new();
    for e in cdt.undirected_edges() {
        if !e.is_constraint_edge() {
            continue;
        }
        let d = e.as_directed();
        let d = if inside[d.face().fix().index()] {
            d
        } else {
            d.rev()
        };
        if inside[d.face().fix().index()] {
            out.insert((d.from().fix().index() as u32, d.to().fix().index() as u32));
        }
    }
    out
}

/// Whether the angle opposite the boundary edge `u -> v` (in its inside triangle, on the
/// left) is obtuse, and then the foot of the apex on the edge when it can be inserted
/// (`None` when it would fall within `tol` of an end or of the apex: a needle tip).
fn obtuse_foot(cdt: &Cdt, u: u32, v: u32, tol: f64) -> Option<Option<Point>> {
    let (hu, hv) = (
        FixedVertexHandle::from_index(u as usize),
        FixedVertexHandle::from_index(v as usize),
    );
    let d = cdt.get_edge_from_neighbors(hu, hv)?;
    let w = d.opposite_vertex()?;
    let (pu, pv, pw) = (pos(cdt, hu), pos(cdt, hv), pos(cdt, w.fix()));
    let (a, b) = (sub(pu, pw), sub(pv, pw));
    let cosang = dot(a, b) / (dot(a, a) * dot(b, b)).sqrt();
    if cosang.is_nan() || cosang >= -1e-10 {
        return None;
    }
    let dvec = sub(pv, pu);
    let len2 = dot(dvec, dvec);
    let t = (dot(sub(pw, pu), dvec) / len2).clamp(0.0, 1.0);
    let len = len2.sqrt();
    let foot = [pu[0] + t * dvec[0], pu[1] + t * dvec[1]];
    if t * len <= tol || (1.0 - t) * len <= tol || dist2(foot, pw) <= tol * tol {
        return Some(None);
    }
    Some(Some(foot))
}

/// What [`split_constraint`] did.
enum Split {
    /// The constraint is now `u -> f -> v`.
    Added(FixedVertexHandle),
    /// Nothing changed.
    Skipped,
    /// The foot could not be joined to both ends; the region is kept intact by
    /// re-adding `u -> v` with spade's splitting, and the boundary must be recomputed.
    Fallback,
}

/// Split the boundary edge `u -> v` at `foot`: the constraint is replaced by
/// `u -> foot -> v`.
fn split_constraint(
    cdt: &mut Cdt,
    u: FixedVertexHandle,
    v: FixedVertexHandle,
    foot: Point,
) -> Split {
    let Some(e) = cdt
        .get_edge_from_neighbors(u, v)
        .map(|e| e.as_undirected().fix())
    else {
        return Split::Skipped;
    };
    if !cdt.is_constraint_edge(e) {
        return Split::Skipped;
    }
    let n0 = cdt.num_vertices();
    cdt.remove_constraint_edge(e);
    let f = match cdt.insert_with_hint(to_spade(foot), u) {
        Ok(f) if f.index() >= n0 => f,
        _ => {
            cdt.add_constraint(u, v);
            return Split::Skipped;
        }
    };
    if cdt.can_add_constraint(u, f) && cdt.can_add_constraint(f, v) {
        cdt.add_constraint(u, f);
        cdt.add_constraint(f, v);
        Split::Added(f)
    } else {
        // cannot happen for a foot within rounding of the edge; keep the region intact
        let _ = catch_unwind(AssertUnwindSafe(|| {
            cdt.add_constraint_and_split(u, v, |p| p);
        }));
        Split::Fallback
    }
}

/// Conforming rounds: split every boundary edge with an obtuse opposite angle at the
/// apex's foot, until none is left or `max_rounds` rounds ran. The first round checks
/// every boundary edge; the next ones only the edges whose inside triangle changed
/// (those of the triangles around the new feet: an insertion only changes the
/// triangles of the new vertex's star). Returns the final labels.
pub(crate) fn conform(
    cdt: &mut Cdt,
    inside: Vec<bool>,
    tol: f64,
    max_rounds: usize,
    info: &mut MeshInfo,
) -> Result<Vec<bool>> {
    let mut boundary = boundary_edges(cdt, &inside);
    let mut candidates: Vec<(u32, u32)> = boundary.iter().copied().collect();
    let mut changed = false;
    for round in 0..max_rounds {
        candidates.sort_unstable();
        candidates.dedup();
        let feet: Vec<(u32, u32, Point)> = candidates
            .iter()
            .filter_map(|&(u, v)| match obtuse_foot(cdt, u, v, tol) {
                Some(Some(f)) => Some((u, v, f)),
                _ => None,
            })
            .collect();
        if feet.is_empty() {
            break;
        }
        candidates.clear();
        let mut added = 0;
        let mut fallback = false;
        for (u, v, foot) in feet {
            let (hu, hv) = (
                FixedVertexHandle::from_index(u as usize),
                FixedVertexHandle::from_index(v as usize),
            );
            match split_constraint(cdt, hu, hv, foot) {
                Split::Added(f) => {
                    added += 1;
                    let fi = f.index() as u32;
                    boundary.remove(&(u, v));
                    boundary.insert((u, fi));
                    boundary.insert((fi, v));
                    candidates.extend([(u, fi), (fi, v)]);
                    for e in cdt.vertex(f).out_edges() {
                        let opp = e.next();
                        let key = (
                            opp.from().fix().index() as u32,
                            opp.to().fix().index() as u32,
                        );
                        if boundary.contains(&key) {
                            candidates.push(key);
                        }
                    }
                }
                Split::Skipped => {}
                Split::Fallback => fallback = true,
            }
        }
        info.conforming_points += added;
        info.conforming_rounds = round + 1;
        changed |= added > 0;
        if fallback {
            let labels = label_inside(cdt)?;
            boundary = boundary_edges(cdt, &labels);
            candidates = boundary.iter().copied().collect();
        }
        if added == 0 {
            break;
        }
    }
    info.obtuse_boundary_edges = boundary
        .iter()
        .filter(|&&(u, v)| obtuse_foot(cdt, u, v, tol).is_some())
        .count();
    if changed {
        label_inside(cdt)
    } else {
        Ok(inside)
    }
}

/// Delaunay refinement (Ruppert/Chew, spade's implementation) of the inside faces.
pub(crate) fn refine(cdt: &mut Cdt, opts: &MeshOptions, info: &mut MeshInfo) -> Result<()> {
    let mut params = RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .with_angle_limit(AngleLimit::from_deg(opts.min_angle.unwrap_or(0.0)));
    if let Some(a) = opts.max_area {
        params = params.with_max_allowed_area(a);
    }
    if let Some(a) = opts.min_area {
        params = params.with_min_required_area(a);
    }
    let budget = opts.max_vertices.saturating_sub(cdt.num_vertices());
    params = params.with_max_additional_vertices(budget);
    let n0 = cdt.num_vertices();
    let result = catch_unwind(AssertUnwindSafe(|| cdt.refine(params))).map_err(|_| {
        Error::internal(
            STAGE,
            "quality refinement failed (precision exhausted near a tiny feature)",
        )
    })?;
    info.steiner_points += cdt.num_vertices() - n0;
    info.refinement_complete = result.refinement_complete;
    Ok(())
}

/// Insert the centroid of every inside triangle larger than `max_area` (spade's
/// refinement skips a triangle whose circumcenter lies outside the shape). Returns the
/// number of vertices added.
pub(crate) fn split_large(cdt: &mut Cdt, inside: &[bool], max_area: f64, budget: usize) -> usize {
    let mut centroids = Vec::new();
    for f in cdt.inner_faces() {
        if inside[f.fix().index()] && f.area() > max_area {
            let [a, b, c] = f.positions();
            centroids.push((
                Point2::new((a.x + b.x + c.x) / 3.0, (a.y + b.y + c.y) / 3.0),
                f.vertices()[0].fix(),
            ));
        }
    }
    let mut added = 0;
    for (p, hint) in centroids {
        if cdt.num_vertices() >= budget {
            break;
        }
        let n0 = cdt.num_vertices();
        if matches!(cdt.insert_with_hint(p, hint), Ok(v) if v.index() >= n0) {
            added += 1;
        }
    }
    added
}

/// The output arrays: vertices used by inside triangles (in triangulation order),
/// triangles (counter-clockwise), boundary loops (inside on the left), and the compacted
/// index of every triangulation vertex (`u32::MAX`: not in the mesh).
pub(crate) struct Extracted {
    pub vertices: Vec<Point>,
    pub triangles: Vec<[u32; 3]>,
    pub loops: Vec<Vec<u32>>,
    pub new_index: Vec<u32>,
}

pub(crate) fn extract(cdt: &Cdt, inside: &[bool]) -> Result<Extracted> {
    let nv = cdt.num_vertices();
    let mut new_index = vec![u32::MAX; nv];
    let mut tris_raw: Vec<[usize; 3]> = Vec::new();
    for f in cdt.inner_faces() {
        if !inside[f.fix().index()] {
            continue;
        }
        let vs = f.vertices();
        let t = [
            vs[0].fix().index(),
            vs[1].fix().index(),
            vs[2].fix().index(),
        ];
        tris_raw.push(t);
        for &i in &t {
            new_index[i] = 0;
        }
    }
    if tris_raw.is_empty() {
        return Err(Error::input(
            "the contours enclose no area: no triangle is inside the shape",
        ));
    }
    let mut vertices = Vec::new();
    for (i, slot) in new_index.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = vertices.len() as u32;
            vertices.push(pos(cdt, FixedVertexHandle::from_index(i)));
        }
    }
    let mut triangles = Vec::with_capacity(tris_raw.len());
    let mut degenerate = 0usize;
    for t in tris_raw {
        let [a, b, c] = t.map(|i| new_index[i]);
        let o = orient2d(
            vertices[a as usize],
            vertices[b as usize],
            vertices[c as usize],
        );
        if o > 0.0 {
            triangles.push([a, b, c]);
        } else if o < 0.0 {
            triangles.push([a, c, b]);
        } else {
            degenerate += 1;
        }
    }
    if degenerate > 0 {
        return Err(Error::internal(
            STAGE,
            format!("{degenerate} degenerate (zero-area) triangles in the mesh"),
        ));
    }
    let loops = boundary_loops(cdt, inside, &new_index)?;
    Ok(Extracted {
        vertices,
        triangles,
        loops,
        new_index,
    })
}

/// Chain the boundary edges (inside on the left) into closed loops. At a pinch vertex
/// the next edge is found by walking the fan of inside triangles from the incoming
/// edge, so loops never cross.
fn boundary_loops(cdt: &Cdt, inside: &[bool], new_index: &[u32]) -> Result<Vec<Vec<u32>>> {
    let is_in = |e: FixedDirectedEdgeHandle| inside[cdt.directed_edge(e).face().fix().index()];
    let mut starts: Vec<FixedDirectedEdgeHandle> = Vec::new();
    for e in cdt.directed_edges() {
        if inside[e.face().fix().index()] && !inside[e.rev().face().fix().index()] {
            starts.push(e.fix());
        }
    }
    let mut visited = vec![false; cdt.num_directed_edges()];
    let mut loops = Vec::new();
    for &s in &starts {
        if visited[s.index()] {
            continue;
        }
        let mut lp = Vec::new();
        let mut e = s;
        let limit = starts.len() + 1;
        while !visited[e.index()] {
            visited[e.index()] = true;
            let d = cdt.directed_edge(e);
            lp.push(new_index[d.from().fix().index()]);
            // rotate around d.to() through inside faces to the next boundary edge
            let mut c = d.next().fix();
            let mut steps = 0;
            while is_in(cdt.directed_edge(c).rev().fix()) {
                c = cdt.directed_edge(c).rev().next().fix();
                steps += 1;
                if steps > cdt.num_directed_edges() {
                    return Err(Error::internal(
                        STAGE,
                        "boundary fan walk did not terminate",
                    ));
                }
            }
            e = c;
            if lp.len() > limit {
                return Err(Error::internal(
                    STAGE,
                    "boundary edges do not form closed loops",
                ));
            }
        }
        if e != s {
            return Err(Error::internal(
                STAGE,
                "boundary edges do not form closed loops",
            ));
        }
        loops.push(lp);
    }
    Ok(loops)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dangling_contour_edge_is_a_typed_error() {
        // a square plus one segment that does not close: the same region on both sides
        let pslg = Pslg {
            points: vec![[0., 0.], [4., 0.], [4., 4.], [0., 4.], [1., 1.], [2., 2.]],
            segments: vec![[0, 1], [1, 2], [2, 3], [3, 0], [4, 5]],
            sample_vertex: vec![],
        };
        let cdt = build_cdt(&pslg).unwrap();
        match label_inside(&cdt) {
            Err(Error::Stage { stage, message, .. }) => {
                assert_eq!(stage.as_str(), "triangulate");
                assert!(message.contains("same region on both sides"), "{message}");
            }
            other => panic!("expected a stage error, got {other:?}"),
        }
    }
}
