//! Every declared variant of every enum parameter, at any depth, decodes without error and to a
//! value of its own, so a variant renamed or added in a spec but not in its node's decoding
//! table (or two names decoded alike) fails here instead of becoming another variant.

use crate::Registry;
use mirage_graph::param::{ParamError, ParamSpec, ParamType, ParamValue, Params};

/// Decodes a kind's parameters as its implementations do, printed so that different settings
/// compare unequal.
type Decoder = fn(&Params) -> Result<String, ParamError>;

/// Each kind's decoder (shared by both backends).
fn decoder(kind: &str) -> Option<Decoder> {
    Some(match kind {
        "Pattern" => |p| Ok(format!("{:?}", crate::pattern::pattern_of(p)?)),
        "Tonemap" => |p| Ok(format!("{:?}", crate::tonemap::settings(p)?)),
        "Fog" => |p| Ok(format!("{:?}", crate::fog::FogSettings::new(p)?)),
        "VertexFog" => |p| Ok(format!("{:?}", crate::fog::FogFunction::new(p)?)),
        "Accumulate" => |p| Ok(format!("{:?}", crate::accumulate::AccumSettings::new(p)?)),
        "Shade" | "Gouraud" => |p| Ok(format!("{:?}", crate::shade::ShadeSettings::new(p, None)?.model)),
        "EnvReflect" => |p| Ok(format!("{:?} {}", crate::envmap::fixed_reflectivity(p)?, crate::envmap::trilinear_of(p)?)),
        "PlanarMirror" => |p| Ok(format!("{:?}", crate::envmap::fixed_reflectivity(p)?)),
        "EnvIrradiance" => |p| Ok(format!("{:?}", crate::envmap::IrradianceSettings::new(p)?)),
        "EnvMap" => |p| Ok(format!("{:?} {:?}", crate::envmap::layout_of(p)?, crate::envmap::procedural_of(p).map_or_else(|file| file.0, |formula| format!("{formula:?}")))),
        "TransparentPass" => |p| Ok(format!("{:?} {:?} {:?}", crate::transparent::method_of(p)?, crate::shade::ShadeSettings::with_background(p, None, [0.0; 4])?.model, crate::composite::BlendSettings::new(p)?)),
        "Blend" => |p| Ok(format!("{:?}", crate::composite::BlendSettings::new(p)?)),
        "BumpMap" => |p| Ok(format!("{:?}", crate::bump::height_of(p)?)),
        "BakeNormalMap" => |p| Ok(format!("{:?} {:?} {:?}", crate::bump::height_of(p)?, crate::bump::green_of(p)?, crate::bump::surface_of(p)?)),
        "NormalMap" => |p| Ok(format!("{} {:?}", crate::bump::is_file(p)?, crate::bump::green_of(p)?)),
        "ImageFile" => |p| Ok(format!("{:?} {:?}", crate::image_file::reading_of(p)?, crate::image_file::fitting_of(p)?)),
        _ => return None,
    })
}

/// Defaults, and a valid value for each parameter that has none.
fn filled(specs: &[ParamSpec]) -> Params {
    let mut p = Params::defaults_of(specs);
    for s in specs.iter().filter(|s| s.default.is_none()) {
        let value = match &s.ty {
            ParamType::Points => ParamValue::Points(vec![[0.25, -0.25, 1.0]]),
            ParamType::Path => ParamValue::Path("image.exr".into()),
            ParamType::Str => ParamValue::Str("main".into()),
            other => panic!("no sample value for a required {other} (`{}`)", s.name),
        };
        p.set(s.name, value, None);
    }
    p
}

/// Every way to choose one variant of one enum parameter (nested ones inside a variant's fields
/// included), the rest left at their defaults: (the choice's path, the variant, the parameters).
fn choices(specs: &[ParamSpec]) -> Vec<(String, &'static str, Params)> {
    let base = filled(specs);
    let mut out = Vec::new();
    for s in specs {
        let ParamType::Enum(variants) = &s.ty else { continue };
        for v in variants {
            let with = |fields: Params| {
                let mut p = base.clone();
                p.set(s.name, ParamValue::Enum { variant: v.name.to_string(), fields }, None);
                p
            };
            out.push((s.name.to_string(), v.name, with(filled(&v.fields))));
            for (path, w, fields) in choices(&v.fields) {
                out.push((format!("{}: {}({path})", s.name, v.name), w, with(fields)));
            }
        }
    }
    out
}

#[test]
fn every_declared_variant_decodes_to_a_value_of_its_own() {
    let registry = Registry::with_builtins();
    let mut checked = 0;
    for spec in registry.specs.specs() {
        let mut seen: Vec<(String, String, &str)> = Vec::new();
        for (path, variant, params) in choices(&spec.params) {
            // `format` and the per-output `<port>_format` parameters decode as pixel formats.
            let decoded = if path == "format" || path.ends_with("_format") && !path.contains(':') {
                let format = params.pixel_format_named(&path).unwrap_or_else(|e| panic!("{}: `{path}: {variant}`: {e}", spec.kind));
                assert_eq!(format.name(), variant, "{}: `format: {variant}` decodes as another format", spec.kind);
                format!("{format:?}")
            } else {
                let decode = decoder(spec.kind).unwrap_or_else(|| panic!("{}: the enum parameter `{path}` has no decoder listed in this test", spec.kind));
                decode(&params).unwrap_or_else(|e| panic!("{}: `{path}: {variant}` does not decode: {e}", spec.kind))
            };
            if let Some((_, _, other)) = seen.iter().find(|(p, d, _)| *p == path && *d == decoded) {
                panic!("{}: `{path}` decodes `{variant}` and `{other}` alike: {decoded}", spec.kind);
            }
            seen.push((path, decoded, variant));
            checked += 1;
        }
    }
    // Pattern 3 + direction 2, Tonemap 3, Fog 3 + 2 + 2, VertexFog 3 + 2, Accumulate 6 + 3 + 5 + 3,
    // Shade 2, and at least the colour format everywhere it is declared.
    assert!(checked >= 39, "only {checked} variants were checked");
}

#[test]
fn an_undeclared_variant_is_an_error_not_a_default() {
    // A spec whose `curve` gained a variant the Tonemap table does not know.
    let mut p = Params::default();
    p.set("exposure", ParamValue::Float(0.0), None);
    p.set("curve", ParamValue::Enum { variant: "Filmic".into(), fields: Params::default() }, None);
    let e = crate::tonemap::settings(&p).unwrap_err().to_string();
    assert!(e.contains("`curve` has the declared variant `Filmic`, which the node does not decode"), "{e}");
}
