//! Geometric primitives shared by every stage: points, polylines, exact orientation
//! predicates (Shewchuk's adaptive predicates from the `robust` crate) and the segment
//! tests built on them. Every crossing and side test in the core goes through
//! [`orient2d`]; constructions (intersection points, distances) are plain `f64`.

/// A point `[x, y]` in sketch units.
pub type Point = [f64; 2];

/// A polyline: consecutive samples of one stroke. A closed stroke repeats its first
/// point at the end.
pub type Polyline = Vec<Point>;

/// A stroke as read from a file, before preprocessing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Stroke {
    /// Samples (a closed stroke does not need to repeat its first point here).
    pub points: Vec<Point>,
    /// The stroke is a closed loop (SVG `Z`, `<polygon>`, `openCurve = false`).
    pub closed: bool,
    /// Cluster id (`.scap` files), `-1` when unknown.
    pub cluster: i64,
}

impl Stroke {
    /// An open stroke without cluster id.
    pub fn open(points: Vec<Point>) -> Self {
        Stroke {
            points,
            closed: false,
            cluster: -1,
        }
    }

    /// The samples as a polyline; a closed stroke gets its first point repeated at the end
    /// (unless it already is).
    pub fn to_polyline(&self) -> Polyline {
        let mut p = self.points.clone();
        if self.closed && p.len() > 1 && p.first() != p.last() {
            p.push(p[0]);
        }
        p
    }
}

/// Orientation of `c` relative to the directed line `a -> b`, computed exactly:
/// `> 0` if `c` is to the left (counter-clockwise turn), `< 0` to the right, `0` collinear.
/// The magnitude is twice the signed triangle area (approximately).
#[inline]
pub fn orient2d(a: Point, b: Point, c: Point) -> f64 {
    robust::orient2d(
        robust::Coord { x: a[0], y: a[1] },
        robust::Coord { x: b[0], y: b[1] },
        robust::Coord { x: c[0], y: c[1] },
    )
}

/// Sign of [`orient2d`]: `1`, `-1` or `0`.
#[inline]
pub fn orient_sign(a: Point, b: Point, c: Point) -> i8 {
    let o = orient2d(a, b, c);
    if o > 0.0 {
        1
    } else if o < 0.0 {
        -1
    } else {
        0
    }
}

#[inline]
pub fn sub(a: Point, b: Point) -> Point {
    [a[0] - b[0], a[1] - b[1]]
}

#[inline]
pub fn add(a: Point, b: Point) -> Point {
    [a[0] + b[0], a[1] + b[1]]
}

#[inline]
pub fn scale(a: Point, s: f64) -> Point {
    [a[0] * s, a[1] * s]
}

#[inline]
pub fn dot(a: Point, b: Point) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

#[inline]
pub fn cross(a: Point, b: Point) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

#[inline]
pub fn norm(a: Point) -> f64 {
    a[0].hypot(a[1])
}

#[inline]
pub fn dist2(a: Point, b: Point) -> f64 {
    let d = sub(a, b);
    d[0] * d[0] + d[1] * d[1]
}

#[inline]
pub fn dist(a: Point, b: Point) -> f64 {
    dist2(a, b).sqrt()
}

/// `c` lies on the closed segment `ab`, given that it is collinear with it (exact
/// comparisons of coordinates).
#[inline]
fn on_segment_collinear(a: Point, b: Point, c: Point) -> bool {
    c[0] >= a[0].min(b[0])
        && c[0] <= a[0].max(b[0])
        && c[1] >= a[1].min(b[1])
        && c[1] <= a[1].max(b[1])
}

/// Closed segments `ab` and `cd` share at least one point (touching and collinear overlap
/// included). Exact.
///
/// `c` and `d` strictly on the same side of the line `ab` (or `a` and `b` of `cd`) decide
/// `false` after two predicates: a point of `ab` on the closed segment `cd` would lie on
/// the line `ab` and between `c` and `d`, which cannot both be on one open side of it.
pub fn segments_intersect(a: Point, b: Point, c: Point, d: Point) -> bool {
    let o1 = orient_sign(a, b, c);
    let o2 = orient_sign(a, b, d);
    if o1 == o2 && o1 != 0 {
        return false;
    }
    let o3 = orient_sign(c, d, a);
    let o4 = orient_sign(c, d, b);
    if o3 == o4 && o3 != 0 {
        return false;
    }
    if o1 != o2 && o3 != o4 && o1 * o2 <= 0 && o3 * o4 <= 0 {
        // General case, or one endpoint on the other segment's line within the span.
        if o1 != 0 || o2 != 0 {
            return true;
        }
    }
    (o1 == 0 && on_segment_collinear(a, b, c))
        || (o2 == 0 && on_segment_collinear(a, b, d))
        || (o3 == 0 && on_segment_collinear(c, d, a))
        || (o4 == 0 && on_segment_collinear(c, d, b))
}

/// The open segments `ab` and `cd` cross at a single point interior to both (a proper
/// crossing: no endpoint on the other segment, not collinear). Exact.
pub fn segments_cross_properly(a: Point, b: Point, c: Point, d: Point) -> bool {
    if orient_sign(a, b, c) * orient_sign(a, b, d) >= 0 {
        return false;
    }
    orient_sign(c, d, a) * orient_sign(c, d, b) < 0
}

/// Parameter `t` along `ab` of the intersection of the lines `ab` and `cd`
/// (`a + t (b - a)`); `None` for parallel lines. Use after an exact test has shown that
/// the segments cross; the value is clamped to `[0, 1]`.
pub fn line_intersection_param(a: Point, b: Point, c: Point, d: Point) -> Option<f64> {
    let r = sub(b, a);
    let s = sub(d, c);
    let den = cross(r, s);
    if den == 0.0 {
        return None;
    }
    let t = cross(sub(c, a), s) / den;
    Some(t.clamp(0.0, 1.0))
}

/// Point on the segment at parameter `t`.
#[inline]
pub fn lerp(a: Point, b: Point, t: f64) -> Point {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// Squared Euclidean distance from `p` to the closed segment `ab`.
pub fn point_segment_dist2(p: Point, a: Point, b: Point) -> f64 {
    let ab = sub(b, a);
    let len2 = dot(ab, ab);
    if len2 == 0.0 {
        return dist2(p, a);
    }
    let t = (dot(sub(p, a), ab) / len2).clamp(0.0, 1.0);
    dist2(p, lerp(a, b, t))
}

/// Squared distance between the closed segments `ab` and `cd` (0 when they intersect).
pub fn segment_segment_dist2(a: Point, b: Point, c: Point, d: Point) -> f64 {
    if segments_intersect(a, b, c, d) {
        return 0.0;
    }
    point_segment_dist2(a, c, d)
        .min(point_segment_dist2(b, c, d))
        .min(point_segment_dist2(c, a, b))
        .min(point_segment_dist2(d, a, b))
}

/// Signed area of a closed polygon given without repeating its first vertex
/// (positive when counter-clockwise in the x-right, y-up frame).
pub fn signed_area(poly: &[Point]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    let mut s = 0.0;
    // Shift to the first vertex for accuracy with large coordinates.
    let o = poly[0];
    for i in 1..n - 1 {
        s += cross(sub(poly[i], o), sub(poly[i + 1], o));
    }
    0.5 * s
}

/// Axis-aligned bounding box `(min, max)` of a set of polylines; `None` if empty.
pub fn bbox<'a, I>(polys: I) -> Option<(Point, Point)>
where
    I: IntoIterator<Item = &'a Polyline>,
{
    let mut lo = [f64::INFINITY, f64::INFINITY];
    let mut hi = [f64::NEG_INFINITY, f64::NEG_INFINITY];
    let mut any = false;
    for p in polys {
        for q in p {
            any = true;
            lo[0] = lo[0].min(q[0]);
            lo[1] = lo[1].min(q[1]);
            hi[0] = hi[0].max(q[0]);
            hi[1] = hi[1].max(q[1]);
        }
    }
    any.then_some((lo, hi))
}

/// Length of the bounding-box diagonal of a set of polylines (0 if empty).
pub fn bbox_diagonal(polys: &[Polyline]) -> f64 {
    match bbox(polys) {
        Some((lo, hi)) => dist(lo, hi),
        None => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_is_exact_on_near_collinear_points() {
        // Classic failure case for naive floating point: points almost on a line.
        let a = [0.5, 0.5];
        let b = [12.0, 12.0];
        let c = [24.0, 24.0];
        assert_eq!(orient_sign(a, b, c), 0);
        let c2 = [24.0, 24.000000000000004];
        assert_eq!(orient_sign(a, b, c2), 1);
    }

    #[test]
    fn segment_predicates() {
        assert!(segments_cross_properly(
            [0., 0.],
            [2., 2.],
            [0., 2.],
            [2., 0.]
        ));
        assert!(segments_intersect([0., 0.], [2., 2.], [0., 2.], [2., 0.]));
        // touching at an endpoint: intersects, not a proper crossing
        assert!(segments_intersect([0., 0.], [1., 1.], [1., 1.], [2., 0.]));
        assert!(!segments_cross_properly(
            [0., 0.],
            [1., 1.],
            [1., 1.],
            [2., 0.]
        ));
        // collinear overlap
        assert!(segments_intersect([0., 0.], [2., 0.], [1., 0.], [3., 0.]));
        // collinear disjoint
        assert!(!segments_intersect([0., 0.], [1., 0.], [2., 0.], [3., 0.]));
        // parallel
        assert!(!segments_intersect([0., 0.], [1., 0.], [0., 1.], [1., 1.]));
        // T-junction: endpoint on the interior of the other
        assert!(segments_intersect([0., 0.], [2., 0.], [1., 0.], [1., 1.]));
    }

    #[test]
    fn the_early_exits_give_the_four_predicate_answers() {
        // all segment pairs on a 4 x 3 lattice (collinear, touching, shared ends and
        // degenerate segments included) against the tests that evaluate all four
        // orientations first
        let full_intersect = |a: Point, b: Point, c: Point, d: Point| {
            let (o1, o2) = (orient_sign(a, b, c), orient_sign(a, b, d));
            let (o3, o4) = (orient_sign(c, d, a), orient_sign(c, d, b));
            if o1 != o2 && o3 != o4 && o1 * o2 <= 0 && o3 * o4 <= 0 && (o1 != 0 || o2 != 0) {
                return true;
            }
            (o1 == 0 && on_segment_collinear(a, b, c))
                || (o2 == 0 && on_segment_collinear(a, b, d))
                || (o3 == 0 && on_segment_collinear(c, d, a))
                || (o4 == 0 && on_segment_collinear(c, d, b))
        };
        let full_cross = |a: Point, b: Point, c: Point, d: Point| {
            orient_sign(a, b, c) * orient_sign(a, b, d) < 0
                && orient_sign(c, d, a) * orient_sign(c, d, b) < 0
        };
        let pts: Vec<Point> = (0..12).map(|k| [(k % 4) as f64, (k / 4) as f64]).collect();
        let (mut hits, mut crossings, mut pairs) = (0, 0, 0);
        for &a in &pts {
            for &b in &pts {
                for &c in &pts {
                    for &d in &pts {
                        let i = segments_intersect(a, b, c, d);
                        let x = segments_cross_properly(a, b, c, d);
                        assert_eq!(i, full_intersect(a, b, c, d), "{a:?} {b:?} {c:?} {d:?}");
                        assert_eq!(x, full_cross(a, b, c, d), "{a:?} {b:?} {c:?} {d:?}");
                        hits += i as usize;
                        crossings += x as usize;
                        pairs += 1;
                    }
                }
            }
        }
        assert!(hits > pairs / 10 && hits < pairs && crossings > 0 && crossings < hits);
    }

    #[test]
    fn distances_and_area() {
        assert_eq!(point_segment_dist2([1., 1.], [0., 0.], [2., 0.]), 1.0);
        assert_eq!(point_segment_dist2([3., 0.], [0., 0.], [2., 0.]), 1.0);
        assert_eq!(
            segment_segment_dist2([0., 0.], [1., 0.], [0., 2.], [1., 2.]),
            4.0
        );
        let sq = [[0., 0.], [1., 0.], [1., 1.], [0., 1.]];
        assert_eq!(signed_area(&sq), 1.0);
        let t = line_intersection_param([0., 0.], [2., 2.], [0., 2.], [2., 0.]).unwrap();
        assert_eq!(t, 0.5);
    }
}
