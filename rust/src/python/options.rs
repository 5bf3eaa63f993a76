//! The options of the bindings: the Python `alphacontours.options.ShapeOptions` (a frozen
//! dataclass with the groups `preprocess`, `gaps`, `ball`, `manifold`, mirroring
//! [`ShapeOptions`]) read into the core's types, and the presets written back.
//!
//! Strings become enums here, once ([`Wrap`], in the way of polars' `Wrap<...>`
//! conversions), and every value is checked here or by the core, never in Python: a bad
//! value is a `SketchError` naming the keyword of `alpha_contours()`, the allowed values,
//! and the option's path in `ShapeOptions`.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::sketch_error;
use crate::options::{
    BallDistance, BallGeometry, BallOptions, Connectivity, GapOptions, GapRule, GapTargets,
    ManifoldOptions, MinPiece, PreprocessOptions, ShapeOptions, Step,
};

/// A core option type converted from (and to) Python.
pub(super) struct Wrap<T>(pub T);

/// An enum option spelled as a string in Python.
pub(super) trait Choice: Copy + PartialEq + 'static {
    /// The keyword of `alpha_contours()` and the path in `ShapeOptions`.
    const NAME: (&'static str, &'static str);
    /// Every value with its spelling.
    const VALUES: &'static [(&'static str, Self)];

    fn as_str(self) -> &'static str {
        Self::VALUES
            .iter()
            .find(|(_, v)| *v == self)
            .map_or("", |(k, _)| k)
    }
}

impl Choice for GapRule {
    const NAME: (&'static str, &'static str) = ("gap_rule", "gaps.rule");
    const VALUES: &'static [(&'static str, Self)] = &[
        ("paper", GapRule::PerComponent),
        ("original", GapRule::TwoPerEndpoint),
    ];
}

impl Choice for GapTargets {
    const NAME: (&'static str, &'static str) = ("gap_targets", "gaps.targets");
    const VALUES: &'static [(&'static str, Self)] = &[
        ("continuous", GapTargets::Continuous),
        ("samples", GapTargets::Samples),
    ];
}

impl Choice for Connectivity {
    const NAME: (&'static str, &'static str) = ("connectivity", "gaps.connectivity");
    const VALUES: &'static [(&'static str, Self)] = &[
        ("paper", Connectivity::Paper),
        ("original", Connectivity::Original),
    ];
}

impl Choice for BallDistance {
    const NAME: (&'static str, &'static str) = ("ball_distance", "ball.distance");
    const VALUES: &'static [(&'static str, Self)] = &[
        ("segments", BallDistance::Segments),
        ("vertices", BallDistance::Vertices),
    ];
}

impl Choice for BallGeometry {
    const NAME: (&'static str, &'static str) = ("ball_geometry", "ball.geometry");
    const VALUES: &'static [(&'static str, Self)] = &[
        ("input", BallGeometry::Input),
        ("samples", BallGeometry::Samples),
    ];
}

/// The presets of [`ShapeOptions`].
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Preset {
    Paper,
    Original,
}

impl Choice for Preset {
    const NAME: (&'static str, &'static str) = ("preset", "preset");
    const VALUES: &'static [(&'static str, Self)] =
        &[("paper", Preset::Paper), ("original", Preset::Original)];
}

impl Preset {
    pub(super) fn options(self) -> ShapeOptions {
        match self {
            Preset::Paper => ShapeOptions::paper(),
            Preset::Original => ShapeOptions::original(),
        }
    }
}

/// `"name: expected 'a' or 'b', got 'x' (ShapeOptions.path)"`.
fn bad_value(py: Python<'_>, name: (&str, &str), expected: &str, got: String) -> PyErr {
    let path = if name.0 == name.1 {
        String::new()
    } else {
        format!(" (ShapeOptions.{})", name.1)
    };
    sketch_error(
        py,
        format!("{}: expected {expected}, got {got}{path}", name.0),
    )
}

fn repr(obj: &Bound<'_, PyAny>) -> String {
    obj.repr()
        .map_or_else(|_| "an unprintable value".into(), |r| r.to_string())
}

impl<'a, 'py, T: Choice> FromPyObject<'a, 'py> for Wrap<T> {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let value: Option<String> = obj.extract().ok();
        if let Some(v) = value.as_deref() {
            if let Some(&(_, x)) = T::VALUES.iter().find(|(k, _)| *k == v) {
                return Ok(Wrap(x));
            }
        }
        let names: Vec<String> = T::VALUES.iter().map(|(k, _)| format!("'{k}'")).collect();
        Err(bad_value(
            obj.py(),
            T::NAME,
            &names.join(" or "),
            repr(&obj.to_owned()),
        ))
    }
}

/// Attribute `name` of `obj` as `T`; a value of the wrong type is a `SketchError` naming
/// `keyword` and `path`.
fn attr<'py, T>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    keyword: (&str, &str),
    expected: &str,
) -> PyResult<T>
where
    T: for<'a> FromPyObject<'a, 'py>,
{
    let value = obj.getattr(name)?;
    let got: Option<T> = value.extract::<T>().ok();
    got.ok_or_else(|| bad_value(obj.py(), keyword, expected, repr(&value)))
}

fn choice_attr<T: Choice>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<T> {
    Ok(obj.getattr(name)?.extract::<Wrap<T>>()?.0)
}

/// A finite number `>= 0` (`"a number >= 0"`).
fn non_negative(py: Python<'_>, value: f64, keyword: (&str, &str)) -> PyResult<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(bad_value(py, keyword, "a number >= 0", format!("{value}")))
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Wrap<PreprocessOptions> {
    type Error = PyErr;

    /// From `alphacontours.options.PreprocessOptions` (its `step` is read by the caller).
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let obj = obj.to_owned();
        let number = "a number";
        let flag = "True or False";
        let step: Option<f64> = attr(
            &obj,
            "step",
            ("step", "preprocess.step"),
            "a positive number or None",
        )?;
        let step_frac: f64 = attr(
            &obj,
            "step_frac",
            ("step_frac", "preprocess.step_frac"),
            number,
        )?;
        let edges: Option<usize> = attr(
            &obj,
            "min_piece_edges",
            ("min_piece_edges", "preprocess.min_piece_edges"),
            "a number of edges >= 0 or None",
        )?;
        let length: f64 = attr(
            &obj,
            "min_piece_length",
            ("min_piece_length", "preprocess.min_piece_length"),
            number,
        )?;
        Ok(Wrap(PreprocessOptions {
            step: match step {
                Some(h) => Step::Absolute(h),
                None => Step::BBoxFraction(step_frac),
            },
            merge_tol: attr(
                &obj,
                "merge_tol",
                ("merge_tol", "preprocess.merge_tol"),
                number,
            )?,
            split_sharp_angles: attr(
                &obj,
                "split_sharp_angles",
                ("split_sharp_angles", "preprocess.split_sharp_angles"),
                flag,
            )?,
            split_self_intersections: attr(
                &obj,
                "split_self_intersections",
                (
                    "split_self_intersections",
                    "preprocess.split_self_intersections",
                ),
                flag,
            )?,
            insert_intersections: attr(
                &obj,
                "insert_intersections",
                ("insert_intersections", "preprocess.insert_intersections"),
                flag,
            )?,
            respect_closed: attr(
                &obj,
                "respect_closed",
                ("respect_closed", "preprocess.respect_closed"),
                flag,
            )?,
            densify: attr(&obj, "densify", ("densify", "preprocess.densify"), flag)?,
            min_piece: match edges {
                Some(k) => MinPiece::Edges(k),
                None => MinPiece::Length(length),
            },
            drop_duplicates: attr(
                &obj,
                "drop_duplicates",
                ("drop_duplicates", "preprocess.drop_duplicates"),
                flag,
            )?,
            merge_at_junctions: attr(
                &obj,
                "merge_at_junctions",
                ("merge_at_junctions", "preprocess.merge_at_junctions"),
                flag,
            )?,
            corner_angle_deg: attr(
                &obj,
                "corner_angle",
                ("corner_angle", "preprocess.corner_angle"),
                "an angle in degrees or None",
            )?,
        }))
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Wrap<ShapeOptions> {
    type Error = PyErr;

    /// From `alphacontours.options.ShapeOptions` (`alpha` is not part of it: the caller
    /// sets it).
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let obj = obj.to_owned();
        let py = obj.py();
        let gaps = obj.getattr("gaps")?;
        let ball = obj.getattr("ball")?;
        let manifold = obj.getattr("manifold")?;
        let eps_name = ("manifold_eps", "manifold.eps");
        let eps: f64 = attr(&manifold, "eps", eps_name, "a number >= 0")?;
        Ok(Wrap(ShapeOptions {
            alpha: None,
            preprocess: obj
                .getattr("preprocess")?
                .extract::<Wrap<PreprocessOptions>>()?
                .0,
            gaps: GapOptions {
                rule: choice_attr(&gaps, "rule")?,
                targets: choice_attr(&gaps, "targets")?,
                connectivity: choice_attr(&gaps, "connectivity")?,
            },
            ball: BallOptions {
                distance: choice_attr(&ball, "distance")?,
                geometry: choice_attr(&ball, "geometry")?,
            },
            manifold: ManifoldOptions {
                eps: non_negative(py, eps, eps_name)?,
            },
            ..ShapeOptions::paper()
        }))
    }
}

/// `opts` as nested dicts with the fields of `alphacontours.options.ShapeOptions` (the
/// presets' one definition is the core's).
pub(super) fn options_to_dict<'py>(
    py: Python<'py>,
    opts: &ShapeOptions,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &opts.preprocess;
    let pre = PyDict::new(py);
    let (step, step_frac) = match p.step {
        Step::Absolute(h) => (Some(h), Step::DEFAULT_FRACTION),
        Step::BBoxFraction(f) => (None, f),
    };
    pre.set_item("step", step)?;
    pre.set_item("step_frac", step_frac)?;
    pre.set_item("merge_tol", p.merge_tol)?;
    pre.set_item("split_sharp_angles", p.split_sharp_angles)?;
    pre.set_item("split_self_intersections", p.split_self_intersections)?;
    pre.set_item("insert_intersections", p.insert_intersections)?;
    pre.set_item("respect_closed", p.respect_closed)?;
    pre.set_item("densify", p.densify)?;
    let (edges, length) = match p.min_piece {
        MinPiece::Edges(k) => (Some(k), MinPiece::DEFAULT_LENGTH),
        MinPiece::Length(f) => (None, f),
    };
    pre.set_item("min_piece_edges", edges)?;
    pre.set_item("min_piece_length", length)?;
    pre.set_item("drop_duplicates", p.drop_duplicates)?;
    pre.set_item("merge_at_junctions", p.merge_at_junctions)?;
    pre.set_item("corner_angle", p.corner_angle_deg)?;
    let gaps = PyDict::new(py);
    gaps.set_item("rule", opts.gaps.rule.as_str())?;
    gaps.set_item("targets", opts.gaps.targets.as_str())?;
    gaps.set_item("connectivity", opts.gaps.connectivity.as_str())?;
    let ball = PyDict::new(py);
    ball.set_item("distance", opts.ball.distance.as_str())?;
    ball.set_item("geometry", opts.ball.geometry.as_str())?;
    let manifold = PyDict::new(py);
    manifold.set_item("eps", opts.manifold.eps)?;
    let out = PyDict::new(py);
    out.set_item("preprocess", pre)?;
    out.set_item("gaps", gaps)?;
    out.set_item("ball", ball)?;
    out.set_item("manifold", manifold)?;
    Ok(out)
}
