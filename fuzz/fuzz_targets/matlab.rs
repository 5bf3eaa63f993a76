#![no_main]
//! The original code's `.m` and `_curves.m` readers on arbitrary text.
use libfuzzer_sys::fuzz_target;

include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    check_reader(alphacontours::io::matlab::read_m_str(text, "f.m"), "f.m");
    check_reader(
        alphacontours::io::matlab::read_curves_m_str(text, "f_curves.m"),
        "f_curves.m",
    );
});
