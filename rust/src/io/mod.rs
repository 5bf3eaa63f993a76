//! Sketch readers. Each returns the strokes of a file as [`Stroke`]s, in file order, in
//! the file's own coordinates (sketch units, y axis down as in the file):
//!
//! - [`svg`]: every stroked subpath of an SVG drawing, curves flattened, element and
//!   group transforms applied, root viewBox scaling not applied;
//! - [`scap`]: StrokeAggregator / StrokeStrip `.scap` files, with cluster ids;
//! - [`matlab`]: the MATLAB-syntax files of the reference implementation
//!   (`X.m` boundary curves, `X_curves.m` preprocessed curves).
//!
//! [`read_path`] picks the reader from the file name. Every failure is an
//! [`Error::Input`](crate::Error::Input) naming the file.

use std::path::Path;

use crate::geom::Stroke;
use crate::{Error, Result};

pub mod matlab;
pub mod scap;
pub mod svg;

/// Read a sketch file, choosing the reader by the file name's suffix (case-insensitive):
/// `.svg` → [`svg::read_svg`], `.scap` → [`scap::read_scap`], names ending in
/// `_curves.m` → [`matlab::read_curves_m`], other `.m` → [`matlab::read_m`]. `.json` and `.npz` sketches are read by the Python package,
/// not by the Rust core; any other suffix is an input error.
pub fn read_path(path: &Path) -> Result<Vec<Stroke>> {
    let file = path.display().to_string();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "svg" => svg::read_svg(path),
        "scap" => scap::read_scap(path),
        "m" if name.ends_with("_curves.m") => matlab::read_curves_m(path),
        "m" => matlab::read_m(path),
        "json" | "npz" => Err(Error::input_in(
            &file,
            format!(
                "'.{ext}' sketches are read by the Python package, not by the Rust core reader"
            ),
        )),
        "" => Err(Error::input_in(
            &file,
            "sketch file has no suffix (expected .svg, .scap, .m, .json, .npz)",
        )),
        _ => Err(Error::input_in(
            &file,
            format!("unknown sketch format '.{ext}' (expected .svg, .scap, .m, .json, .npz)"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispatch_by_suffix() {
        let e = read_path(Path::new("drawing.xyz")).unwrap_err();
        assert!(e.is_input());
        assert_eq!(
            e.to_string(),
            "drawing.xyz: unknown sketch format '.xyz' (expected .svg, .scap, .m, .json, .npz)"
        );
        let e = read_path(Path::new("drawing")).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("no suffix"));
        for f in [
            "/nonexistent/a.svg",
            "/nonexistent/a.SVG",
            "/nonexistent/a.scap",
        ] {
            let e = read_path(Path::new(f)).unwrap_err();
            assert!(e.is_input(), "{e}");
            assert!(
                e.to_string().starts_with(&format!("{f}: cannot read")),
                "{e}"
            );
        }
        assert!(read_path(Path::new("a.json")).unwrap_err().is_input());
    }

    #[test]
    fn dispatch_reads_files() {
        let dir =
            std::env::temp_dir().join(format!("alphacontours-io-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = [
            (
                "a.svg",
                r#"<svg xmlns="http://www.w3.org/2000/svg"><path d="M0 0L1 1" stroke="black"/></svg>"#,
            ),
            (
                "a.scap",
                "#10\t10\n@1\n{\n\t#0\t3\n\t0\t0\t0\n\t1\t1\t0\n}\n",
            ),
            (
                "a.m",
                "boundaryCurve{1} = [0, 0; 1, 1; ];\nopenCurve = [true];\n",
            ),
            ("a_curves.m", "nCurves\n1\ncurve1\n2\n0 0 1 1\n"),
            ("A_CURVES.M", "nCurves\n1\ncurve1\n2\n0 0 1 1\n"),
        ];
        for (name, text) in files {
            let p = dir.join(name);
            std::fs::write(&p, text).unwrap();
            let s = read_path(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(s.len(), 1, "{name}");
            assert_eq!(s[0].points, vec![[0.0, 0.0], [1.0, 1.0]], "{name}");
        }
        // the suffix decides: a `_curves.m` text under a plain `.m` name is rejected
        let p = dir.join("b.m");
        std::fs::write(&p, files[3].1).unwrap();
        assert!(read_path(&p).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
