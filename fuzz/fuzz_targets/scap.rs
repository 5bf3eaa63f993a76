#![no_main]
//! `.scap` reader on arbitrary text; small sketches go through the pipeline too.
use libfuzzer_sys::fuzz_target;

include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let out = alphacontours::io::scap::read_scap_str(text, "f.scap");
    if let Some(strokes) = check_reader(out, "f.scap") {
        check_pipeline(&strokes, &ShapeOptions::default(), 400);
    }
});
