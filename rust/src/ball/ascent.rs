//! The local ascent of a clearance function that refines a Voronoi candidate towards
//! the maximum inscribed circle of its face.

/// Near-threshold candidates refined per face.
pub(super) const REFINED_PER_FACE: usize = 6;

/// Local ascent of the clearance function `f` from `p` (clearance `fp`): a pattern search
/// over 8 directions whose step starts at a quarter of the clearance and never exceeds it
/// (so every trial point lies in the current empty disc, inside the face). Returns the
/// best point and its clearance.
pub(super) fn ascend(p: [f64; 2], fp: f64, f: &impl Fn([f64; 2]) -> f64) -> ([f64; 2], f64) {
    ascend_to(p, fp, f, f64::INFINITY)
}

/// [`ascend`], stopping as soon as the clearance reaches `target`.
pub(super) fn ascend_to(
    mut p: [f64; 2],
    mut fp: f64,
    f: &impl Fn([f64; 2]) -> f64,
    target: f64,
) -> ([f64; 2], f64) {
    const DIRS: [[f64; 2]; 8] = [
        [1.0, 0.0],
        [
            std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ],
        [0.0, 1.0],
        [
            -std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ],
        [-1.0, 0.0],
        [
            -std::f64::consts::FRAC_1_SQRT_2,
            -std::f64::consts::FRAC_1_SQRT_2,
        ],
        [0.0, -1.0],
        [
            std::f64::consts::FRAC_1_SQRT_2,
            -std::f64::consts::FRAC_1_SQRT_2,
        ],
    ];
    if !(fp > 0.0 && fp.is_finite()) {
        return (p, fp);
    }
    let mut step = 0.25 * fp;
    let stop = 1e-7 * fp;
    let mut iters = 0;
    while step > stop && iters < 2000 && fp < target {
        iters += 1;
        let mut best = (p, fp);
        for d in DIRS {
            let q = [p[0] + step * d[0], p[1] + step * d[1]];
            let fq = f(q);
            if fq > best.1 {
                best = (q, fq);
            }
        }
        if best.1 > fp {
            p = best.0;
            fp = best.1;
            step = step.min(0.5 * fp);
        } else {
            step *= 0.5;
        }
    }
    (p, fp)
}
