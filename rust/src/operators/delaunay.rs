//! Intrinsic Delaunay flips on the tufted cover ([`super::cover`]), from edge lengths
//! only.
//!
//! An edge is flipped when its cotangent weight (half the sum of the cotangents of the
//! two opposite angles) is below `-DELAUNAY_EPS`; the new diagonal's length comes from
//! laying the two triangles out in the plane with the law of cosines. The edges wait in a
//! FIFO queue, every edge once at the start in index order; the four edges around a
//! flipped one are queued again (those not already waiting), as geometry-central's
//! `flipToDelaunay` does (Euclidean flips, tolerance 1e-6), so that the same edges are
//! flipped in the same order, near-ties included. The formulas are evaluated in the same
//! order of operations as there (Heron's formula from a face's first half-edge, layouts
//! from the edge's representative half-edge).

use super::cover::{Cover, Unsupported};
use std::collections::VecDeque;

/// Tolerance of the Delaunay test on the (dimensionless) cotangent weight of an edge.
pub const DELAUNAY_EPS: f64 = 1e-6;

/// Flips allowed per edge of the cover before giving up (a guard against cycling on
/// non-finite lengths; Delaunay flipping of finite lengths terminates).
const FLIPS_PER_EDGE: usize = 1000;

/// Area of a triangle from its edge lengths (Heron's formula, clamped at 0).
#[inline]
pub(crate) fn triangle_area(a: f64, b: f64, c: f64) -> f64 {
    let s = (a + b + c) / 2.0;
    let arg = (s * (s - a) * (s - b) * (s - c)).max(0.0);
    arg.sqrt()
}

/// The areas of the faces and the half-cotangent of every half-edge's opposite angle,
/// kept up to date by the flips (a flip changes its two faces only).
#[derive(Debug, Clone)]
pub struct Weights {
    /// Face areas, sketch units squared.
    pub area: Vec<f64>,
    /// Half the cotangent of the angle opposite each half-edge, dimensionless.
    pub half_cot: Vec<f64>,
}

impl Weights {
    /// The weights of every face of `c`.
    pub fn new(c: &Cover) -> Weights {
        let mut w = Weights {
            area: vec![0.0; c.n_faces()],
            half_cot: vec![0.0; c.next.len()],
        };
        for f in 0..c.n_faces() {
            w.update_face(c, f);
        }
        w
    }

    /// Recompute the area and the three half-cotangents of face `f`.
    #[inline]
    fn update_face(&mut self, c: &Cover, f: usize) {
        let h0 = c.face_he[f];
        let h1 = c.next[h0 as usize];
        let h2 = c.next[h1 as usize];
        let (l0, l1, l2) = (c.len_of(h0), c.len_of(h1), c.len_of(h2));
        let area = triangle_area(l0, l1, l2);
        self.area[f] = area;
        let cot = |lij: f64, ljk: f64, lki: f64| {
            (-lij * lij + ljk * ljk + lki * lki) / (4.0 * area) / 2.0
        };
        self.half_cot[h0 as usize] = cot(l0, l1, l2);
        self.half_cot[h1 as usize] = cot(l1, l2, l0);
        self.half_cot[h2 as usize] = cot(l2, l0, l1);
    }

    /// Cotangent weight of edge `e` (both sides), dimensionless.
    #[inline]
    pub fn edge_weight(&self, c: &Cover, e: usize) -> f64 {
        let h = c.edge_he[e];
        let t = c.twin[h as usize];
        self.half_cot[h as usize] + self.half_cot[t as usize]
    }
}

#[inline]
fn norm2d(p: [f64; 2]) -> f64 {
    (p[0] * p[0] + p[1] * p[1]).sqrt()
}

/// The third vertex `C` of a triangle laid out on the left of `A -> B` with `|BC| = l_bc`
/// and `|CA| = l_ca`.
#[inline]
fn layout_vertex(pa: [f64; 2], pb: [f64; 2], l_bc: f64, l_ca: f64) -> [f64; 2] {
    let d = [pb[0] - pa[0], pb[1] - pa[1]];
    let l_ab = norm2d(d);
    let area = triangle_area(l_ab, l_bc, l_ca);
    let h = 2.0 * area / l_ab;
    let w = (l_ab * l_ab - l_bc * l_bc + l_ca * l_ca) / (2.0 * l_ab);
    let r = 1.0 / l_ab;
    let u = [d[0] * r, d[1] * r];
    let perp = [-u[1], u[0]];
    [
        pa[0] + w * u[0] + h * perp[0],
        pa[1] + w * u[1] + h * perp[1],
    ]
}

/// Length of the other diagonal of the two triangles of half-edge `h` (the edge after a
/// flip), from the five edge lengths of the quadrilateral.
fn flipped_length(c: &Cover, h: u32) -> f64 {
    let a1 = c.next[h as usize];
    let a2 = c.next[a1 as usize];
    let b0 = c.twin[h as usize];
    let b1 = c.next[b0 as usize];
    let b2 = c.next[b1 as usize];
    let (l01, l12, l23, l30, l02) = (
        c.len_of(a1),
        c.len_of(a2),
        c.len_of(b1),
        c.len_of(b2),
        c.len_of(h),
    );
    let p3 = [0.0, 0.0];
    let p0 = [l30, 0.0];
    let p2 = layout_vertex(p3, p0, l02, l23);
    let p1 = layout_vertex(p2, p0, l01, l12);
    norm2d([p1[0] - p3[0], p1[1] - p3[1]])
}

/// Flip edge `e` combinatorially (its representative half-edge and its twin become the
/// other diagonal; the faces keep their indices and start at those two half-edges).
/// False, and nothing changed, when an end of the edge has degree 1.
fn flip(c: &mut Cover, e: usize) -> bool {
    let ha1 = c.edge_he[e] as usize;
    let ha2 = c.next[ha1] as usize;
    let ha3 = c.next[ha2] as usize;
    let hb1 = c.twin[ha1] as usize;
    let hb2 = c.next[hb1] as usize;
    let hb3 = c.next[hb2] as usize;
    if ha2 == hb1 || hb2 == ha1 {
        return false;
    }
    let vc = c.tail[ha3];
    let vd = c.tail[hb3];
    let fa = c.face[ha1];
    let fb = c.face[hb1];
    c.face_he[fa as usize] = ha1 as u32;
    c.face_he[fb as usize] = hb1 as u32;
    c.next[ha1] = hb3 as u32;
    c.next[hb3] = ha2 as u32;
    c.next[ha2] = ha1 as u32;
    c.next[hb1] = ha3 as u32;
    c.next[ha3] = hb2 as u32;
    c.next[hb2] = hb1 as u32;
    c.tail[ha1] = vc;
    c.tail[hb1] = vd;
    c.face[ha3] = fb;
    c.face[hb3] = fa;
    true
}

/// Flip the cover to an intrinsic Delaunay triangulation (every cotangent weight
/// `>= -DELAUNAY_EPS`); returns the number of flips and the final weights.
pub fn flip_to_delaunay(c: &mut Cover) -> Result<(usize, Weights), Unsupported> {
    let mut weights = Weights::new(c);
    let ne = c.n_edges();
    let mut queue: VecDeque<u32> = (0..ne as u32).collect();
    let mut waiting = vec![true; ne];
    let budget = FLIPS_PER_EDGE
        .saturating_mul(ne)
        .saturating_add(FLIPS_PER_EDGE);
    let mut flips = 0usize;
    while let Some(e) = queue.pop_front() {
        let e = e as usize;
        waiting[e] = false;
        let w = weights.edge_weight(c, e);
        if w.is_nan() || w >= -DELAUNAY_EPS {
            continue;
        }
        let new_length = flipped_length(c, c.edge_he[e]);
        if !new_length.is_finite() || !flip(c, e) {
            continue;
        }
        c.length[e] = new_length;
        let h = c.edge_he[e] as usize;
        let t = c.twin[h] as usize;
        weights.update_face(c, c.face[h] as usize);
        weights.update_face(c, c.face[t] as usize);
        flips += 1;
        if flips > budget {
            return Err(Unsupported::FlipLimit);
        }
        let hn = c.next[h] as usize;
        let tn = c.next[t] as usize;
        for g in [hn, c.next[hn] as usize, tn, c.next[tn] as usize] {
            let ge = c.edge[g] as usize;
            if !waiting[ge] {
                waiting[ge] = true;
                queue.push_back(ge as u32);
            }
        }
    }
    Ok((flips, weights))
}
