#![no_main]
//! The whole pipeline on sketches decoded from bytes (see `decode`); every shape must
//! pass `validate`, every failure must be an error value (never a panic).
use alphacontours::preprocess::Step;
use libfuzzer_sys::fuzz_target;

include!("common.rs");

/// Byte 0: flags (bit 0: grid mode; bits 1-2: scale 1, 1e-9, 1e9, or offset 1e6; bit 3:
/// closed strokes). Byte 1: alpha (0: automatic, else k / 8 units of the grid). Byte 2:
/// step (0: 2% of the bounding-box diagonal, else k / 16 units). Then the points: `0xFF` starts a new
/// stroke; grid mode: one byte per point, `(b & 15, b >> 4)` on a 16 x 16 integer grid
/// (shared endpoints, collinear overlaps and T-junctions are frequent); otherwise 4 bytes
/// per point, two `i16` in 1/64 units.
fn decode(data: &[u8]) -> Option<(Vec<Stroke>, ShapeOptions)> {
    if data.len() < 4 {
        return None;
    }
    let (flags, a, h) = (data[0], data[1], data[2]);
    let grid = flags & 1 != 0;
    let (scale, offset) = match (flags >> 1) & 3 {
        0 => (1.0, 0.0),
        1 => (1e-9, 0.0),
        2 => (1e9, 0.0),
        _ => (1.0, 1e6),
    };
    let closed = flags & 8 != 0;
    let mut strokes = vec![Vec::new()];
    let mut rest = &data[3..];
    while let Some(&b) = rest.first() {
        if b == 0xFF {
            strokes.push(Vec::new());
            rest = &rest[1..];
            continue;
        }
        let p = if grid {
            rest = &rest[1..];
            [(b & 15) as f64, (b >> 4) as f64]
        } else {
            if rest.len() < 4 {
                break;
            }
            let x = i16::from_le_bytes([rest[0], rest[1]]) as f64 / 64.0;
            let y = i16::from_le_bytes([rest[2], rest[3]]) as f64 / 64.0;
            rest = &rest[4..];
            [x, y]
        };
        strokes
            .last_mut()?
            .push([p[0] * scale + offset, p[1] * scale + offset]);
    }
    let n: usize = strokes.iter().map(|s| s.len()).sum();
    if n > 200 || strokes.len() > 64 {
        return None;
    }
    let unit = if grid { 1.0 } else { 16.0 };
    let mut opts = ShapeOptions::default();
    if a != 0 {
        opts.alpha = Some(a as f64 / 8.0 * unit * scale);
    }
    opts.preprocess.step = if h != 0 {
        Step::Absolute(h as f64 / 16.0 * unit * scale)
    } else {
        Step::BBoxFraction(0.02)
    };
    let strokes = strokes
        .into_iter()
        .map(|points| Stroke {
            points,
            closed,
            cluster: -1,
        })
        .collect();
    Some((strokes, opts))
}

fuzz_target!(|data: &[u8]| {
    let Some((strokes, opts)) = decode(data) else {
        return;
    };
    // bounded work: a small step on a large sketch would only be slow, not wrong
    if let Step::Absolute(h) = opts.preprocess.step {
        let len: f64 = strokes
            .iter()
            .flat_map(|s| s.points.windows(2))
            .map(|w| ((w[0][0] - w[1][0]).powi(2) + (w[0][1] - w[1][1]).powi(2)).sqrt())
            .sum();
        if len / h > 20_000.0 {
            return;
        }
    }
    check_pipeline(&strokes, &opts, usize::MAX);
});
