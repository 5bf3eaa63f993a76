// Shared checks of the fuzz targets (included with `include!`).

use alphacontours::geom::{bbox_diagonal, Stroke};
use alphacontours::{alpha_contours, ShapeOptions};
use alphacontours::validate::validate;

/// What a reader must return: finite strokes, or an input error naming the file.
#[allow(dead_code)]
fn check_reader(out: alphacontours::Result<Vec<Stroke>>, file: &str) -> Option<Vec<Stroke>> {
    match out {
        Ok(strokes) => {
            assert!(
                !strokes.is_empty(),
                "reader returned no stroke and no error"
            );
            for s in &strokes {
                assert!(
                    s.points
                        .iter()
                        .all(|p| p[0].is_finite() && p[1].is_finite()),
                    "reader returned a non-finite coordinate"
                );
            }
            Some(strokes)
        }
        Err(e) => {
            assert!(e.is_input(), "reader failed with a non-input error: {e}");
            let m = e.to_string();
            assert!(
                m.starts_with(&format!("{file}: ")),
                "error does not name the file: {m}"
            );
            None
        }
    }
}

/// Run the pipeline on small inputs; a shape must pass validation.
#[allow(dead_code)]
fn check_pipeline(strokes: &[Stroke], opts: &ShapeOptions, max_points: usize) {
    let n: usize = strokes.iter().map(|s| s.points.len()).sum();
    if n > max_points {
        return;
    }
    match alpha_contours(strokes, opts) {
        Ok(s) => {
            let tol = 1e-9 * bbox_diagonal(&s.strokes);
            let rep = validate(&s.contours, &s.strokes, tol);
            assert!(rep.is_valid(), "invalid shape: {}", rep.summary());
            assert!(s.area.is_finite(), "non-finite area");
        }
        Err(e) => {
            // the strokes are finite here: a "non-finite" error is an internal NaN
            let m = e.to_string();
            let finite = strokes.iter().all(|s| {
                s.points
                    .iter()
                    .all(|p| p[0].is_finite() && p[1].is_finite())
            });
            assert!(
                !(finite && m.contains("non-finite")),
                "finite input reported as non-finite: {m}"
            );
        }
    }
}
