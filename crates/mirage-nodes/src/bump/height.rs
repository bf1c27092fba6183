//! The `height` parameter of BumpMap and BakeNormalMap: a procedural height (mirage-core's
//! `Height`) or a height file, and how either is sampled on both backends.

use mirage_core::RgbaImage;
use mirage_core::height::{Height, HeightSample, sample_image};
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeError, ParamSpec, Params, Plan, Step, VariantSpec};
use std::path::Path;

/// The `height` parameter.
pub(crate) fn height_param() -> ParamSpec {
    let count = |name, default, doc| ParamSpec::int(name, default, 1, 4096, doc);
    ParamSpec::choice(
        "height",
        "Bumps",
        vec![
            VariantSpec::with(
                "Bumps",
                "h = sin²(π·repeat_u·u)·sin²(π·repeat_v·v): round bumps, 1 at their tops, 0 between",
                vec![count("repeat_u", 8, "bumps along u"), count("repeat_v", 4, "bumps along v")],
            ),
            VariantSpec::with(
                "Bricks",
                "columns × rows bricks over [0, 1]² (odd rows shifted by half a brick): h = s(dx)·s(dy), dx and dy the distances in u and v to the brick's nearest vertical and horizontal joints, s(d) = smoothstep(mortar/2, mortar/2 + bevel, d); 1 on a brick's face, 0 in the mortar",
                vec![
                    count("columns", 4, "bricks along u"),
                    count("rows", 8, "bricks along v (an even count also tiles across v = 0 / 1)"),
                    ParamSpec::float("mortar", 0.01, 0.0, 0.5, "the joints' width, in texture units"),
                    ParamSpec::float("bevel", 0.01, 1e-6, 0.5, "the width of a brick's rounded edge, in texture units (mortar/2 + bevel at most half a brick)"),
                ],
            ),
            VariantSpec::with(
                "Noise",
                "periodic gradient (Perlin) noise, quintic fade, fBm: octave k has repeat·2^k lattice cells across [0, 1] and amplitude 0.5^k; h = 0.5 + 0.5·(Σ a_k n_k)/(Σ a_k)",
                vec![count("repeat", 4, "lattice cells across [0, 1] of the first octave"), ParamSpec::int("octaves", 4, 1, 8, ""), ParamSpec::int("seed", 0, 0, 1 << 31, "")],
            ),
            VariantSpec::with(
                "File",
                "an image file's red channel, read as data (8- and 16-bit PNG channels are code / 255 and code / 65535, no sRGB decoding), bilinear with repeat at (u, v) (texel centres at +0.5); b_u, b_v by central differences one texel apart: (h(u + 1/w) − h(u − 1/w))·w/2 for a map w texels wide",
                vec![ParamSpec::path("path", "the file, relative to the graph file")],
            ),
        ],
        "the height field b = scale · h over the uv square",
    )
}

/// What the `height` parameter chooses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum HeightChoice<'a> {
    Procedural(Height),
    File(&'a Path),
}

const HEIGHTS: &Variants<HeightChoice<'static>> = &[
    ("Bumps", |f| Ok(HeightChoice::Procedural(Height::Bumps { repeat: [count(f, "repeat_u")?, count(f, "repeat_v")?] }))),
    ("Bricks", |f| Ok(HeightChoice::Procedural(Height::Bricks { count: [count(f, "columns")?, count(f, "rows")?], mortar: f.float("mortar")?, bevel: f.float("bevel")? }))),
    ("Noise", |f| Ok(HeightChoice::Procedural(Height::Noise { repeat: count(f, "repeat")?, octaves: count(f, "octaves")?, seed: count(f, "seed")? }))),
    ("File", |_| Ok(HeightChoice::File(Path::new("")))),
];

fn count(f: &Params, name: &str) -> Result<u32, ParamError> {
    f.int(name).map(|n| n as u32)
}

/// The `height` parameter, decoded.
pub(crate) fn height_of(params: &Params) -> Result<HeightChoice<'_>, ParamError> {
    match params.decode("height", HEIGHTS)? {
        // The file's path borrows the parameters (the table's functions cannot).
        HeightChoice::File(_) => Ok(HeightChoice::File(params.variant("height")?.1.path("path")?)),
        procedural => Ok(procedural),
    }
}

/// Validation of the `height` parameter (a brick's bevel that does not fit it, …).
pub(crate) fn check_height(params: &Params) -> Result<(), (&'static str, String)> {
    match height_of(params) {
        Ok(HeightChoice::Procedural(h)) => h.check().map_err(|e| ("height", e)),
        Ok(HeightChoice::File(_)) => Ok(()),
        Err(e) => Err(("height", e.to_string())),
    }
}

/// A step's height field, decoded once per execution.
#[derive(Clone, Debug)]
pub(crate) enum HeightSource {
    Procedural(Height),
    /// A height file's texels (its red channel is the height).
    Map(RgbaImage),
}

impl HeightSource {
    pub fn new(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        match height_of(&step.params).map_err(|e| NodeError::param(&step.node, e))? {
            HeightChoice::Procedural(h) => Ok(HeightSource::Procedural(h)),
            HeightChoice::File(path) => Ok(HeightSource::Map(crate::image_file::load_data(&step.node, path, plan)?)),
        }
    }

    /// The height h and its derivatives at (u, v).
    #[inline]
    pub fn sample(&self, u: f32, v: f32) -> HeightSample {
        match self {
            HeightSource::Procedural(h) => h.sample(u, v),
            HeightSource::Map(image) => sample_image(image, u, v),
        }
    }
}
