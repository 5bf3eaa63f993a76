//! Step 0 of [`super::preprocess`]: validation of the strokes (finite coordinates, no
//! consecutive duplicates, at least two distinct points) and the removal of exact copies.

use crate::geom::{Point, Polyline, Stroke};
use crate::{Error, Result};

/// Step 0: finite coordinates, no consecutive duplicates, at least 2 distinct points.
/// Closed strokes repeat their first point at the end.
pub fn validate(strokes: &[Stroke], warnings: &mut Vec<String>) -> Result<Vec<Polyline>> {
    validate_with(strokes, true, warnings, &mut Vec::new())
}

/// [`validate`]; with `respect_closed == false` every stroke is taken as open.
pub(super) fn validate_with(
    strokes: &[Stroke],
    respect_closed: bool,
    warnings: &mut Vec<String>,
    index: &mut Vec<usize>,
) -> Result<Vec<Polyline>> {
    index.clear();
    let mut out = Vec::with_capacity(strokes.len());
    for (i, s) in strokes.iter().enumerate() {
        if let Some(j) = s
            .points
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(Error::input(format!(
                "stroke {i}: non-finite coordinate at sample {j}"
            )));
        }
        let closed = s.closed && respect_closed;
        let n0 = s.points.len();
        // Copy without consecutive duplicates (as `Vec::dedup`), room for the closing point.
        let mut pts: Polyline = Vec::with_capacity(n0 + 1);
        for &p in &s.points {
            if pts.last() != Some(&p) {
                pts.push(p);
            }
        }
        if closed {
            while pts.len() > 1 && pts.first() == pts.last() {
                pts.pop();
            }
        }
        if pts.len() < 2 {
            warnings.push(format!(
                "stroke {i}: fewer than 2 distinct points ({n0} sample(s)), dropped"
            ));
            continue;
        }
        if closed {
            if pts.len() >= 3 {
                pts.push(pts[0]);
            } else {
                warnings.push(format!(
                    "stroke {i}: closed stroke with 2 distinct points, kept open"
                ));
            }
        }
        out.push(pts);
        index.push(i);
    }
    if out.is_empty() {
        return Err(Error::input("no stroke with at least 2 distinct points"));
    }
    Ok(out)
}

/// The bit patterns of `c`'s points (see [`crate::spatial::point_key`]), in the order
/// (forward or reverse) whose sequence is lexicographically smaller.
pub(super) fn canonical_bits(c: &[Point]) -> impl Iterator<Item = (u64, u64)> + Clone + '_ {
    use crate::spatial::point_key;
    let forward = c
        .iter()
        .map(|&p| point_key(p))
        .lt(c.iter().rev().map(|&p| point_key(p)));
    let n = c.len();
    (0..n).map(move |k| point_key(c[if forward { k } else { n - 1 - k }]))
}

/// Remove the curves that repeat an earlier one exactly (same points in the same or the
/// reverse order; a closed curve repeats its first point, so the flag is part of the
/// sequence). One warning with the count and the first duplicate, named by its input
/// stroke index `index[i]` (`index` empty: by its position in `curves`).
pub fn drop_duplicate_curves(
    curves: &mut Vec<Polyline>,
    index: &[usize],
    warnings: &mut Vec<String>,
) {
    use std::hash::Hasher;
    if curves.len() < 2 {
        return;
    }
    // Canonical form: the bit patterns of the sequence, or of its reverse when that is
    // smaller; `0.0` and `-0.0` are the same point. Curves are bucketed by a hash of the
    // canonical form (no copy of it) and compared exactly within a bucket.
    let fingerprint = |c: &Polyline| {
        let mut h = crate::spatial::KeyHasher::default();
        h.write_usize(c.len());
        for (x, y) in canonical_bits(c) {
            h.write_u64(x);
            h.write_u64(y);
        }
        h.finish()
    };
    let mut seen: crate::spatial::KeyMap<u64, Vec<usize>> =
        crate::spatial::KeyMap::with_capacity_and_hasher(curves.len(), Default::default());
    let mut keep = vec![true; curves.len()];
    let mut first_dup: Option<(usize, usize)> = None;
    for (i, c) in curves.iter().enumerate() {
        let bucket = seen.entry(fingerprint(c)).or_default();
        let same = |&&j: &&usize| {
            let o: &Polyline = &curves[j];
            o.len() == c.len() && canonical_bits(o).eq(canonical_bits(c))
        };
        if let Some(&j) = bucket.iter().find(same) {
            keep[i] = false;
            first_dup.get_or_insert((i, j));
        } else {
            bucket.push(i);
        }
    }
    let dropped = keep.iter().filter(|k| !**k).count();
    if let Some((i, j)) = first_dup {
        let name = |k: usize| index.get(k).copied().unwrap_or(k);
        warnings.push(format!(
            "{dropped} duplicate stroke(s) dropped (exact copies of other strokes; first: \
             stroke {} repeats stroke {})",
            name(i),
            name(j)
        ));
        let mut k = 0;
        curves.retain(|_| {
            k += 1;
            keep[k - 1]
        });
    }
}

pub(super) fn is_closed(c: &[Point]) -> bool {
    c.len() >= 4 && c.first() == c.last()
}
