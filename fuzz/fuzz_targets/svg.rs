#![no_main]
//! SVG reader on arbitrary text; small drawings go through the pipeline too.
use libfuzzer_sys::fuzz_target;

include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let out = alphacontours::io::svg::read_svg_str(text, "f.svg");
    if let Some(strokes) = check_reader(out, "f.svg") {
        check_pipeline(&strokes, &ShapeOptions::default(), 400);
    }
});
