//! Hardening (issue 13): sizes that come from the input are bounded before anything is
//! allocated (Rust aborts the process when an allocation fails), and the SVG reader
//! reads its file and nothing else. See docs/robustness.md.

use alphacontours::geom::{Point, Polyline, Stroke};
use alphacontours::intersections::insert_intersections_within;
use alphacontours::io::svg::{decode_svg, read_svg_str};
use alphacontours::options::ShapeOptions;
use alphacontours::pipeline::alpha_contours;
use alphacontours::preprocess::{
    insert_intersections_bounded, preprocess, PreprocessOptions, Step, MAX_SAMPLES,
};

fn square(side: f64) -> Stroke {
    Stroke {
        points: vec![[0., 0.], [side, 0.], [side, side], [0., side]],
        closed: true,
        cluster: -1,
    }
}

#[test]
fn a_tiny_step_is_an_input_error_not_an_abort() {
    for step in [1e-9, 1e-5, 1e-300, f64::MIN_POSITIVE] {
        let opts = PreprocessOptions {
            step: Step::Absolute(step),
            ..PreprocessOptions::default()
        };
        let e = preprocess(&[square(40.0)], &opts).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("too small"), "{e}");
    }
    let opts = PreprocessOptions {
        step: Step::BBoxFraction(1e-12),
        ..PreprocessOptions::default()
    };
    assert!(preprocess(&[square(40.0)], &opts).unwrap_err().is_input());
    // huge coordinates with a small absolute step: the same bound
    let opts = PreprocessOptions {
        step: Step::Absolute(1.0),
        ..PreprocessOptions::default()
    };
    let e = preprocess(&[square(1e12)], &opts).unwrap_err();
    assert!(
        e.to_string().contains("samples, more than the limit"),
        "{e}"
    );
    // at the limit's scale a step is accepted: 1.6e5 samples
    let opts = PreprocessOptions {
        step: Step::Absolute(1e-3),
        ..PreprocessOptions::default()
    };
    let pre = preprocess(&[square(40.0)], &opts).unwrap();
    let n: usize = pre.curves.iter().map(|c| c.len()).sum();
    assert!((159_000..=161_000).contains(&n) && n < MAX_SAMPLES, "{n}");
}

#[test]
fn a_tiny_step_through_the_pipeline() {
    let mut opts = ShapeOptions::default();
    opts.preprocess.step = Step::Absolute(1e-9);
    let e = alpha_contours(&[square(40.0)], &opts).unwrap_err();
    assert!(e.is_input(), "{e}");
}

/// `n` segments between random points of a square of side 316 (a fixed generator).
fn random_segments(n: usize) -> Vec<Polyline> {
    let mut seed = 7u64;
    let mut rnd = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        316.0 * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    (0..n)
        .map(|_| vec![[rnd(), rnd()], [rnd(), rnd()]])
        .collect()
}

#[test]
fn crossings_are_counted_before_they_are_stored() {
    let segs = random_segments(400);
    let all = insert_intersections_within(&segs, usize::MAX).unwrap();
    let added: usize = all.iter().map(|c| c.len()).sum::<usize>() - 800;
    assert!(added > 2000, "{added}"); // about 400^2 x 0.17 / 2 crossings, 2 samples each
    let crossings = added / 2;
    assert!(insert_intersections_within(&segs, crossings + 10).is_ok());
    assert_eq!(insert_intersections_within(&segs, 100), Err(101));
}

#[test]
fn many_long_crossing_strokes_are_an_input_error() {
    // 10,000 random strokes cross about 8e6 times: refused after counting 1e6 of them
    let segs = random_segments(10_000);
    let e = insert_intersections_bounded(&segs).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("cross each other more than"),
        "{e}"
    );
}

#[test]
fn svg_images_are_not_read() {
    let ns = r#"xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink""#;
    let inner = "PHN2ZyB4bWxucz0iaHR0cDovL3d3dy53My5vcmcvMjAwMC9zdmciPjxwYXRoIGQ9Ik0wIDBMMSAxIiBzdHJva2U9ImJsYWNrIi8+PC9zdmc+";
    let svg = format!(
        r#"<svg {ns}><path d="M0 0 L9 9" stroke="black"/>
        <image href="/dev/zero" width="5" height="5"/>
        <image xlink:href="/etc/passwd" width="5" height="5"/>
        <image href="data:image/svg+xml;base64,{inner}" width="5" height="5"/></svg>"#
    );
    assert_eq!(read_svg_str(&svg, "x.svg").unwrap().len(), 1);
}

#[test]
fn invisible_svg_strokes_are_dropped() {
    let ns = r#"xmlns="http://www.w3.org/2000/svg""#;
    let base = r#"<path d="M0 0 L9 9" stroke="black"/>"#;
    for hidden in [
        r#"<path d="M0 0 L5 1" stroke="black" opacity="0"/>"#,
        r#"<path d="M0 0 L5 1" stroke="black" stroke-opacity="0"/>"#,
        r#"<path d="M0 0 L5 1" stroke="transparent"/>"#,
        r#"<g opacity="0"><path d="M0 0 L5 1" stroke="black"/></g>"#,
    ] {
        let svg = format!("<svg {ns}>{base}{hidden}</svg>");
        assert_eq!(read_svg_str(&svg, "x.svg").unwrap().len(), 1, "{hidden}");
    }
    let svg =
        format!(r#"<svg {ns}>{base}<path d="M0 0 L5 1" stroke="black" opacity="0.1"/></svg>"#);
    assert_eq!(read_svg_str(&svg, "x.svg").unwrap().len(), 2);
}

#[test]
fn svg_encodings() {
    let body = r#"<svg xmlns="http://www.w3.org/2000/svg"><title>café</title><path d="M0 0 L9 9" stroke="black"/></svg>"#;
    let decl = |e: &str| format!("<?xml version=\"1.0\" encoding=\"{e}\"?>{body}");
    // ISO-8859-1: é is one byte
    let latin1: Vec<u8> = decl("ISO-8859-1").chars().map(|c| c as u8).collect();
    assert!(decode_svg(latin1, "x").unwrap().contains("café"));
    // UTF-16 LE with a byte-order mark, and BE without
    let text = decl("UTF-16");
    let mut le = vec![0xff, 0xfe];
    le.extend(text.encode_utf16().flat_map(|u| u.to_le_bytes()));
    assert!(decode_svg(le, "x").unwrap().contains("café"));
    let be: Vec<u8> = text.encode_utf16().flat_map(|u| u.to_be_bytes()).collect();
    assert!(decode_svg(be, "x").unwrap().contains("café"));
    // undeclared ISO-8859-1 is not UTF-8
    let bad: Vec<u8> = body.chars().map(|c| c as u8).collect();
    assert!(decode_svg(bad, "x")
        .unwrap_err()
        .to_string()
        .contains("not UTF-8"));
    // windows-1252: 0x80 is the euro sign
    let mut w = decl("windows-1252").into_bytes();
    w.retain(|b| b.is_ascii());
    let at = w.windows(7).position(|x| x == b"</title").unwrap();
    w.insert(at, 0x80);
    assert!(decode_svg(w, "x").unwrap().contains('€'));
    let _: Point = [0.0, 0.0];
}
