//! Typed node parameters: their declared types with defaults and ranges, and parsed values.

use crate::diagnostic::Span;
use std::fmt;
use std::path::PathBuf;

/// A parameter's declared type. Values are always read through this type (never through
/// `ron::Value`, which forgets enum variant names).
#[derive(Clone, Debug, PartialEq)]
pub enum ParamType {
    /// A finite number in `[min, max]`.
    Float { min: f64, max: f64 },
    /// An integer in `[min, max]`.
    Int { min: i64, max: i64 },
    Bool,
    Str,
    /// A file path, relative to the graph file; it must exist.
    Path,
    /// `(r, g, b)` or `(r, g, b, a)`, finite.
    Color,
    /// `(x, y)`, finite.
    Vec2,
    /// One of named variants, each with its own fields: `Exp2(density: 0.1)`, `Linear`.
    Enum(Vec<VariantSpec>),
    /// A list of names: `["ball", "floor"]` (scene objects, say).
    Names,
    /// A list of points with weights: `[(x, y, w), …]` (a weight left out is 1), finite.
    Points,
}

#[derive(Clone, Debug, PartialEq)]
pub struct VariantSpec {
    pub name: &'static str,
    pub fields: Vec<ParamSpec>,
    pub doc: &'static str,
}

impl VariantSpec {
    pub fn unit(name: &'static str, doc: &'static str) -> Self {
        Self { name, fields: Vec::new(), doc }
    }
    pub fn with(name: &'static str, doc: &'static str, fields: Vec<ParamSpec>) -> Self {
        Self { name, fields, doc }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    pub ty: ParamType,
    /// `None`: the parameter is required.
    pub default: Option<ParamValue>,
    pub doc: &'static str,
}

impl ParamSpec {
    pub fn float(name: &'static str, default: f64, min: f64, max: f64, doc: &'static str) -> Self {
        Self { name, ty: ParamType::Float { min, max }, default: Some(ParamValue::Float(default)), doc }
    }
    pub fn int(name: &'static str, default: i64, min: i64, max: i64, doc: &'static str) -> Self {
        Self { name, ty: ParamType::Int { min, max }, default: Some(ParamValue::Int(default)), doc }
    }
    pub fn bool(name: &'static str, default: bool, doc: &'static str) -> Self {
        Self { name, ty: ParamType::Bool, default: Some(ParamValue::Bool(default)), doc }
    }
    pub fn color(name: &'static str, default: [f32; 4], doc: &'static str) -> Self {
        Self { name, ty: ParamType::Color, default: Some(ParamValue::Color(default)), doc }
    }
    pub fn vec2(name: &'static str, default: [f32; 2], doc: &'static str) -> Self {
        Self { name, ty: ParamType::Vec2, default: Some(ParamValue::Vec2(default)), doc }
    }
    /// An image file's path, relative to the graph file: validation checks that it may be read
    /// and that its header is within the budget (`Limits::inputs`).
    pub fn path(name: &'static str, doc: &'static str) -> Self {
        Self { name, ty: ParamType::Path, default: None, doc }
    }
    pub fn string(name: &'static str, default: Option<&str>, doc: &'static str) -> Self {
        Self { name, ty: ParamType::Str, default: default.map(|s| ParamValue::Str(s.into())), doc }
    }
    /// An enum parameter whose default is the variant `default` with its fields' defaults.
    pub fn choice(name: &'static str, default: &str, variants: Vec<VariantSpec>, doc: &'static str) -> Self {
        let v = variants.iter().find(|v| v.name == default).expect("default variant is declared");
        let fields = Params::defaults_of(&v.fields);
        let default = ParamValue::Enum { variant: v.name.to_string(), fields };
        Self { name, ty: ParamType::Enum(variants), default: Some(default), doc }
    }
    /// A list of names, empty by default.
    pub fn names(name: &'static str, doc: &'static str) -> Self {
        Self { name, ty: ParamType::Names, default: Some(ParamValue::Names(Vec::new())), doc }
    }
    /// The `format` parameter: an enum over pixel formats, default `default`.
    pub fn pixel_format(default: mirage_core::PixelFormat, allowed: &[mirage_core::PixelFormat]) -> Self {
        Self::pixel_format_named("format", default, allowed, "storage format of the output (both backends store it so; a format with fewer channels keeps the first ones, the others read as g = b = 0, a = 1)")
    }

    /// A pixel-format parameter of another name (one per output of a node with several).
    pub fn pixel_format_named(name: &'static str, default: mirage_core::PixelFormat, allowed: &[mirage_core::PixelFormat], doc: &'static str) -> Self {
        let variants = allowed.iter().map(|f| VariantSpec::unit(f.name(), "")).collect();
        Self::choice(name, default.name(), variants, doc)
    }
}

/// A parsed parameter value.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Float(f64),
    Int(i64),
    Bool(bool),
    Str(String),
    /// Resolved against the directory of the file that named it.
    Path(PathBuf),
    Color([f32; 4]),
    Vec2([f32; 2]),
    Enum { variant: String, fields: Params },
    Names(Vec<String>),
    Points(Vec<[f32; 3]>),
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Float(v) => write!(f, "{v:?}"),
            ParamValue::Int(v) => write!(f, "{v}"),
            ParamValue::Bool(v) => write!(f, "{v}"),
            ParamValue::Str(s) => write!(f, "{s:?}"),
            ParamValue::Path(p) => write!(f, "{:?}", p.display().to_string()),
            ParamValue::Color(c) => write!(f, "({}, {}, {}, {})", c[0], c[1], c[2], c[3]),
            ParamValue::Vec2(v) => write!(f, "({}, {})", v[0], v[1]),
            ParamValue::Names(names) => {
                let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
                write!(f, "[{}]", quoted.join(", "))
            }
            ParamValue::Points(points) => {
                let items: Vec<String> = points.iter().map(|p| format!("({}, {}, {})", p[0], p[1], p[2])).collect();
                write!(f, "[{}]", items.join(", "))
            }
            ParamValue::Enum { variant, fields } if fields.is_empty() => f.write_str(variant),
            ParamValue::Enum { variant, fields } => {
                let inner: Vec<String> = fields.iter().map(|(k, v)| format!("{k}: {v}")).collect();
                write!(f, "{variant}({})", inner.join(", "))
            }
        }
    }
}

impl fmt::Display for ParamType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let range = |f: &mut fmt::Formatter<'_>, min: String, max: String| write!(f, "[{min}, {max}]");
        match self {
            ParamType::Float { min, max } => {
                f.write_str("float ")?;
                range(f, fmt_bound(*min), fmt_bound(*max))
            }
            ParamType::Int { min, max } => {
                f.write_str("int ")?;
                range(f, min.to_string(), max.to_string())
            }
            ParamType::Bool => f.write_str("bool"),
            ParamType::Str => f.write_str("string"),
            ParamType::Path => f.write_str("path"),
            ParamType::Color => f.write_str("colour (r, g, b[, a])"),
            ParamType::Vec2 => f.write_str("(x, y)"),
            ParamType::Enum(vs) => {
                let names: Vec<&str> = vs.iter().map(|v| v.name).collect();
                write!(f, "one of {}", names.join(" | "))
            }
            ParamType::Names => f.write_str("list of names [\"a\", ...]"),
            ParamType::Points => f.write_str("list of number triples [(x, y, z), ...]"),
        }
    }
}

fn fmt_bound(v: f64) -> String {
    if v == f64::INFINITY {
        "inf".into()
    } else if v == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        format!("{v}")
    }
}

/// Parameter values by name, each with the span it was written at (none for defaults).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Params {
    values: Vec<(String, ParamValue, Option<Span>)>,
}

/// A node implementation and its spec disagree (a parameter it asks for is not declared, or a
/// declared enum variant it cannot decode): a bug in the node, never in the graph.
#[derive(Debug, thiserror::Error)]
#[error("node implementation bug: {0}")]
pub struct ParamError(pub String);

impl ParamError {
    fn missing(name: &str) -> Self {
        Self(format!("parameter `{name}` is missing or not of the expected type"))
    }
}

/// How a node decodes an enum parameter into its own typed value: each variant name the spec
/// declares, with the constructor that reads that variant's fields. [`Params::decode`] looks the
/// chosen name up and fails on a name the table lacks, so a variant renamed or added in the spec
/// but not here is an error, never a silent fallback to another variant.
pub type Variants<T> = [(&'static str, fn(&Params) -> Result<T, ParamError>)];

impl Params {
    pub fn defaults_of(specs: &[ParamSpec]) -> Params {
        let mut p = Params::default();
        for s in specs {
            if let Some(d) = &s.default {
                p.set(s.name, d.clone(), None);
            }
        }
        p
    }

    pub fn set(&mut self, name: &str, value: ParamValue, span: Option<Span>) {
        match self.values.iter_mut().find(|(n, ..)| n == name) {
            Some(slot) => *slot = (name.to_string(), value, span),
            None => self.values.push((name.to_string(), value, span)),
        }
    }

    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.values.iter().find(|(n, ..)| n == name).map(|(_, v, _)| v)
    }
    pub fn span(&self, name: &str) -> Option<Span> {
        self.values.iter().find(|(n, ..)| n == name).and_then(|(.., s)| *s)
    }
    pub fn iter(&self) -> impl Iterator<Item = (&str, &ParamValue)> {
        self.values.iter().map(|(n, v, _)| (n.as_str(), v))
    }
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    pub fn float(&self, name: &str) -> Result<f32, ParamError> {
        match self.get(name) {
            Some(ParamValue::Float(v)) => Ok(*v as f32),
            _ => Err(ParamError::missing(name)),
        }
    }
    pub fn int(&self, name: &str) -> Result<i64, ParamError> {
        match self.get(name) {
            Some(ParamValue::Int(v)) => Ok(*v),
            _ => Err(ParamError::missing(name)),
        }
    }
    pub fn bool(&self, name: &str) -> Result<bool, ParamError> {
        match self.get(name) {
            Some(ParamValue::Bool(v)) => Ok(*v),
            _ => Err(ParamError::missing(name)),
        }
    }
    pub fn color(&self, name: &str) -> Result<[f32; 4], ParamError> {
        match self.get(name) {
            Some(ParamValue::Color(v)) => Ok(*v),
            _ => Err(ParamError::missing(name)),
        }
    }
    pub fn vec2(&self, name: &str) -> Result<[f32; 2], ParamError> {
        match self.get(name) {
            Some(ParamValue::Vec2(v)) => Ok(*v),
            _ => Err(ParamError::missing(name)),
        }
    }
    pub fn path(&self, name: &str) -> Result<&std::path::Path, ParamError> {
        match self.get(name) {
            Some(ParamValue::Path(p)) => Ok(p),
            _ => Err(ParamError::missing(name)),
        }
    }
    pub fn str(&self, name: &str) -> Result<&str, ParamError> {
        match self.get(name) {
            Some(ParamValue::Str(s)) => Ok(s),
            _ => Err(ParamError::missing(name)),
        }
    }
    pub fn names(&self, name: &str) -> Result<&[String], ParamError> {
        match self.get(name) {
            Some(ParamValue::Names(v)) => Ok(v),
            _ => Err(ParamError::missing(name)),
        }
    }
    pub fn points(&self, name: &str) -> Result<&[[f32; 3]], ParamError> {
        match self.get(name) {
            Some(ParamValue::Points(v)) => Ok(v),
            _ => Err(ParamError::missing(name)),
        }
    }
    /// The chosen variant of an enum parameter and its fields.
    pub fn variant(&self, name: &str) -> Result<(&str, &Params), ParamError> {
        match self.get(name) {
            Some(ParamValue::Enum { variant, fields }) => Ok((variant, fields)),
            _ => Err(ParamError::missing(name)),
        }
    }
    /// The enum parameter `name` as the typed value its `variants` table builds.
    pub fn decode<T>(&self, name: &str, variants: &Variants<T>) -> Result<T, ParamError> {
        let (variant, fields) = self.variant(name)?;
        let (_, make) = variants
            .iter()
            .find(|(v, _)| *v == variant)
            .ok_or_else(|| ParamError(format!("parameter `{name}` has the declared variant `{variant}`, which the node does not decode")))?;
        make(fields)
    }
    /// The `format` parameter as a pixel format.
    pub fn pixel_format(&self) -> Result<mirage_core::PixelFormat, ParamError> {
        self.pixel_format_named("format")
    }

    /// The pixel-format parameter `name`.
    pub fn pixel_format_named(&self, name: &str) -> Result<mirage_core::PixelFormat, ParamError> {
        let (v, _) = self.variant(name)?;
        mirage_core::PixelFormat::from_name(v).ok_or_else(|| ParamError(format!("`{name}` is `{v}`, which is no pixel format")))
    }
}
