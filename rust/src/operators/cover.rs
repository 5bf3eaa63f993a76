//! The intrinsic tufted cover of a triangle mesh, with mollified edge lengths.
//!
//! The cover (Sharp and Crane 2020, Sec. 4.1) replaces every triangle by two copies of
//! opposite orientation, a *front* and a *back* sheet, and glues them so that every edge
//! has exactly two sides. For the edge-manifold meshes handled here the gluing is plain:
//! an interior edge joins its two front triangles (and their two back copies), a boundary
//! edge joins its front triangle to that triangle's back copy. The result is a closed,
//! consistently oriented surface (the mesh doubled along its boundary) on which every edge
//! can be flipped, the boundary edges included.
//!
//! The structure is a half-edge mesh that allows what intrinsic flips create on such a
//! surface: self-edges (both ends at one vertex), several edges between two vertices,
//! faces with a repeated vertex, and an edge whose two sides belong to the same face. It
//! stores no vertex rings (the flips do not need them).
//!
//! Indices follow geometry-central's `buildIntrinsicTuftedCover` on a mesh built from the
//! same triangle list (`SurfaceMesh(polygons)`), so that the queue of the Delaunay flips
//! ([`super::delaunay`]) visits the edges in the same order and near-ties are decided the
//! same way:
//! - faces: front `f` is triangle `f`, back `F + f` its copy;
//! - edges: the mesh's edges in order of first appearance in the triangle list (`(t[f][k],
//!   t[f][k + 1])`, `f` then `k`), then one new edge per interior edge in that order (the
//!   second pair of sides of the edge);
//! - each edge's representative half-edge and each face's first half-edge, which fix the
//!   order of the lengths in the layouts and Heron's formula (round-off only).

use crate::geom::Point;

/// No index.
pub(crate) const NONE: u32 = u32::MAX;

/// Why a mesh is left to the reference implementation (`robust_laplacian`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Unsupported {
    /// An edge with more than two triangles, or two triangles that cross it in the same
    /// direction (not edge-manifold, or inconsistently oriented): vertices `a`, `b`.
    NonManifoldEdge { a: usize, b: usize },
    /// A triangle with a repeated vertex.
    DegenerateTriangle { triangle: usize },
    /// More half-edges than 32-bit indices address.
    TooLarge,
    /// The Delaunay flips did not finish within their budget.
    FlipLimit,
    /// No triangles.
    Empty,
}

impl std::fmt::Display for Unsupported {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unsupported::NonManifoldEdge { a, b } => write!(
                f,
                "edge ({a}, {b}) has more than two triangles or two triangles on one side"
            ),
            Unsupported::DegenerateTriangle { triangle } => {
                write!(f, "triangle {triangle} has a repeated vertex")
            }
            Unsupported::TooLarge => write!(f, "too many triangles for 32-bit half-edge indices"),
            Unsupported::FlipLimit => write!(f, "the intrinsic Delaunay flips did not finish"),
            Unsupported::Empty => write!(f, "the mesh has no triangles"),
        }
    }
}

/// The tufted cover: `6 F` half-edges (front `h = 3 f + k`, back `3 F + h`), `2 F` faces.
#[derive(Debug, Clone)]
pub struct Cover {
    /// Next half-edge around the face.
    pub(crate) next: Vec<u32>,
    /// The other side of the edge.
    pub(crate) twin: Vec<u32>,
    /// Tail (origin) vertex.
    pub(crate) tail: Vec<u32>,
    /// Face of the half-edge.
    pub(crate) face: Vec<u32>,
    /// Edge of the half-edge.
    pub(crate) edge: Vec<u32>,
    /// Representative half-edge of each edge.
    pub(crate) edge_he: Vec<u32>,
    /// First half-edge of each face.
    pub(crate) face_he: Vec<u32>,
    /// Intrinsic edge lengths, sketch units.
    pub(crate) length: Vec<f64>,
    /// Number of vertices of the mesh.
    pub(crate) n_vertices: usize,
    /// Number of edges of the mesh (before the cover).
    pub(crate) n_mesh_edges: usize,
    /// The length added to every edge by the mollification, sketch units.
    pub mollify_eps: f64,
}

/// Euclidean norm of `(x, y, 0)` as geometry-central computes it (`sqrt(x x + y y + z z)`).
#[inline]
fn norm3(x: f64, y: f64, z: f64) -> f64 {
    (x * x + y * y + z * z).sqrt()
}

/// `v / |v|` as geometry-central's `Vector3::normalize` (multiplication by the inverse).
#[inline]
fn normalize3(v: [f64; 3]) -> [f64; 3] {
    let r = 1.0 / norm3(v[0], v[1], v[2]);
    [v[0] * r, v[1] * r, v[2] * r]
}

#[inline]
fn dot3(u: [f64; 3], v: [f64; 3]) -> f64 {
    u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
}

#[inline]
fn cross3(u: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

/// Whether the triangle of the edge's first half-edge (`tail -> tip`, opposite `opp1`)
/// comes first in the angular order around the edge, before the triangle opposite
/// `opp2` (geometry-central sorts the faces around an edge by decreasing angle of the
/// opposite vertex in a basis normal to the edge; the mesh lies in the plane `z = 0`).
/// The answer decides which pair of sides keeps the edge's index in the cover.
fn first_face_first(tail: Point, tip: Point, opp1: Point, opp2: Point) -> bool {
    let p0 = [tail[0], tail[1], 0.0];
    let p1 = [tip[0], tip[1], 0.0];
    let dir = normalize3([p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]]);
    let mut test = [1.0, 0.0, 0.0];
    if dot3(test, dir).abs() > 0.9 {
        test = [0.0, 1.0, 0.0];
    }
    let bx = normalize3(cross3(test, dir));
    let by = normalize3(cross3(dir, bx));
    let out = |q: Point| normalize3([q[0] - p0[0], q[1] - p0[1], 0.0 - p0[2]]);
    let (o1, o2) = (out(opp1), out(opp2));
    let (y1, y2) = (dot3(by, o1), dot3(by, o2));
    // `bx` is normal to the plane: both abscissae are (signed) zeros, and the angles are
    // +-pi/2 by the sign of the ordinate unless an ordinate is zero (or NaN)
    if y1 != 0.0 && y2 != 0.0 {
        return !(y2 > 0.0 && y1 < 0.0);
    }
    let a1 = y1.atan2(dot3(bx, o1));
    let a2 = y2.atan2(dot3(bx, o2));
    // a two-element insertion sort by decreasing angle swaps only on a strict inequality
    a2.partial_cmp(&a1) != Some(std::cmp::Ordering::Greater)
}

impl Cover {
    /// The cover of a mesh whose triangles index `vertices` (indices checked by the
    /// caller), with every edge lengthened by the mollification of `mollify_factor`
    /// (relative to the mean edge length; 0: none).
    pub fn build(
        vertices: &[Point],
        triangles: &[[usize; 3]],
        mollify_factor: f64,
    ) -> Result<Cover, Unsupported> {
        let nf = triangles.len();
        let nv = vertices.len();
        let nh = 3 * nf;
        if 2 * nh >= NONE as usize || nv >= NONE as usize {
            return Err(Unsupported::TooLarge);
        }
        for (f, t) in triangles.iter().enumerate() {
            if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
                return Err(Unsupported::DegenerateTriangle { triangle: f });
            }
        }
        // tail and head of every front half-edge `3 f + k`
        let mut tails: Vec<u32> = Vec::with_capacity(nh);
        let mut heads: Vec<u32> = Vec::with_capacity(nh);
        for t in triangles {
            tails.extend([t[0] as u32, t[1] as u32, t[2] as u32]);
            heads.extend([t[1] as u32, t[2] as u32, t[0] as u32]);
        }
        let tail_of = |h: usize| tails[h] as usize;
        let head_of = |h: usize| heads[h] as usize;

        // outgoing and incoming half-edges of every vertex (counting sorts)
        let csr = |key: &[u32]| {
            let mut start = vec![0u32; nv + 1];
            for &v in key {
                start[v as usize + 1] += 1;
            }
            for i in 0..nv {
                start[i + 1] += start[i];
            }
            let mut cursor = start.clone();
            let mut list = vec![0u32; key.len()];
            for (h, &v) in key.iter().enumerate() {
                list[cursor[v as usize] as usize] = h as u32;
                cursor[v as usize] += 1;
            }
            (start, list)
        };
        let (out_start, out_he) = csr(&tails);
        let (in_start, in_he) = csr(&heads);

        // the other side of every front half-edge, if any: at each vertex `a`, the
        // outgoing half-edges are filed under their heads, the incoming ones look up
        // their tails
        let mut mate = vec![NONE; nh];
        let mut stamp = vec![NONE; nv];
        let mut slot = vec![NONE; nv];
        for a in 0..nv {
            for &h in &out_he[out_start[a] as usize..out_start[a + 1] as usize] {
                let b = heads[h as usize] as usize;
                if stamp[b] == a as u32 {
                    return Err(Unsupported::NonManifoldEdge { a, b });
                }
                stamp[b] = a as u32;
                slot[b] = h;
            }
            for &g in &in_he[in_start[a] as usize..in_start[a + 1] as usize] {
                let b = tails[g as usize] as usize;
                if stamp[b] == a as u32 {
                    mate[slot[b] as usize] = g;
                }
            }
        }
        drop((out_start, out_he, in_start, in_he, stamp, slot));

        // the mesh's edges, in order of first appearance
        let mut edge = vec![NONE; 2 * nh];
        let mut edge_he: Vec<u32> = Vec::with_capacity(nh);
        for h in 0..nh {
            let g = mate[h];
            if g != NONE && (g as usize) < h {
                edge[h] = edge[g as usize];
            } else {
                edge[h] = edge_he.len() as u32;
                edge_he.push(h as u32);
            }
        }
        let ne = edge_he.len();
        let mut length: Vec<f64> = edge_he
            .iter()
            .map(|&h| {
                let (p, q) = (vertices[tail_of(h as usize)], vertices[head_of(h as usize)]);
                norm3(p[0] - q[0], p[1] - q[1], 0.0)
            })
            .collect();

        let mollify_eps = if mollify_factor > 0.0 {
            mollify(&mut length, &edge, nf, mollify_factor)
        } else {
            0.0
        };

        // the cover: back half-edge `nh + h` is the copy of `h`, reversed
        let mut next: Vec<u32> = Vec::with_capacity(2 * nh);
        let mut face: Vec<u32> = Vec::with_capacity(2 * nh);
        for f in 0..nf as u32 {
            next.extend([3 * f + 1, 3 * f + 2, 3 * f]);
            face.extend([f, f, f]);
        }
        for f in 0..nf as u32 {
            let b = nh as u32 + 3 * f;
            next.extend([b + 2, b, b + 1]);
            let g = nf as u32 + f;
            face.extend([g, g, g]);
        }
        let tail = {
            let mut tail = tails;
            tail.extend_from_slice(&heads);
            tail
        };
        let face_he: Vec<u32> = (0..2 * nf).map(|f| 3 * f as u32).collect();
        let mut twin = vec![NONE; 2 * nh];
        edge_he.reserve(ne);
        for e in 0..ne {
            let h1 = edge_he[e] as usize;
            let b1 = nh + h1;
            let h2 = mate[h1];
            if h2 == NONE {
                // boundary edge: the front side meets its own back copy
                twin[h1] = b1 as u32;
                twin[b1] = h1 as u32;
                edge[b1] = e as u32;
                continue;
            }
            let h2 = h2 as usize;
            let b2 = nh + h2;
            twin[h1] = h2 as u32;
            twin[h2] = h1 as u32;
            twin[b1] = b2 as u32;
            twin[b2] = b1 as u32;
            let new = edge_he.len() as u32;
            // the vertex opposite a front half-edge: the head of the next one
            let opp = |h: usize| vertices[tail[nh + 3 * (h / 3) + (h % 3 + 1) % 3] as usize];
            let (p, q) = (vertices[tail[h1] as usize], vertices[tail[b1] as usize]);
            if first_face_first(p, q, opp(h1), opp(h2)) {
                // the front pair keeps the edge, the back pair is the new one
                edge[b1] = new;
                edge[b2] = new;
                edge_he.push(b1 as u32);
            } else {
                edge[h1] = new;
                edge[h2] = new;
                edge[b1] = e as u32;
                edge[b2] = e as u32;
                edge_he[e] = b1 as u32;
                edge_he.push(h2 as u32);
            }
            length.push(length[e]);
        }
        Ok(Cover {
            next,
            twin,
            tail,
            face,
            edge,
            edge_he,
            face_he,
            length,
            n_vertices: nv,
            n_mesh_edges: ne,
            mollify_eps,
        })
    }

    /// Number of faces (`2 F`).
    pub fn n_faces(&self) -> usize {
        self.face_he.len()
    }

    /// Number of edges of the cover.
    pub fn n_edges(&self) -> usize {
        self.edge_he.len()
    }

    /// Number of edges of the mesh the cover was built from.
    pub fn n_mesh_edges(&self) -> usize {
        self.n_mesh_edges
    }

    /// The intrinsic length of the edge of half-edge `h`.
    #[inline]
    pub(crate) fn len_of(&self, h: u32) -> f64 {
        self.length[self.edge[h as usize] as usize]
    }

    /// The vertices of face `f`, from its first half-edge.
    pub fn face_vertices(&self, f: usize) -> [usize; 3] {
        let h0 = self.face_he[f] as usize;
        let h1 = self.next[h0] as usize;
        let h2 = self.next[h1] as usize;
        [
            self.tail[h0] as usize,
            self.tail[h1] as usize,
            self.tail[h2] as usize,
        ]
    }

    /// The endpoints of edge `e` (tail and tip of its representative half-edge).
    pub fn edge_vertices(&self, e: usize) -> [usize; 2] {
        let h = self.edge_he[e] as usize;
        [
            self.tail[h] as usize,
            self.tail[self.next[h] as usize] as usize,
        ]
    }

    /// The intrinsic length of edge `e`, sketch units.
    pub fn edge_length(&self, e: usize) -> f64 {
        self.length[e]
    }
}

/// Intrinsic mollification (Sharp and Crane 2020, Sec. 4.5): add to every edge the
/// smallest `eps >= 0` with which every triangle satisfies the triangle inequality with a
/// slack of `delta = factor * mean edge length`; returns `eps`. `edge` maps the front
/// half-edges (the first `3 nf` entries) to the mesh's edges.
fn mollify(length: &mut [f64], edge: &[u32], nf: usize, factor: f64) -> f64 {
    let mut sum = 0.0;
    for &l in length.iter() {
        sum += l;
    }
    let delta = sum / length.len() as f64 * factor;
    let mut eps: f64 = 0.0;
    for f in 0..nf {
        let l = [
            length[edge[3 * f] as usize],
            length[edge[3 * f + 1] as usize],
            length[edge[3 * f + 2] as usize],
        ];
        for k in 0..3 {
            let (a, b, c) = (l[k], l[(k + 1) % 3], l[(k + 2) % 3]);
            eps = eps.max(c - a - b + delta);
        }
    }
    for l in length.iter_mut() {
        *l += eps;
    }
    eps
}
