//! The scene description: what a scene file says, as serde reads it, before any check.
//!
//! Strings and enum kinds keep borrowed slices of the source text so that
//! [`Scene::from_desc`](crate::Scene::from_desc) can locate semantic errors by pointer
//! difference; a desc read out of a bigger RON file (a graph with `scene: Scene(...)`)
//! points into that file, and its errors are located there. Optional fields are written
//! plainly (`texture: "a.png"`), so the deserializer must have ron's `IMPLICIT_SOME`
//! extension on (as [`parse_scene`](crate::parse_scene) and the graph parser do).
//!
//! Every default below is the one a file gets when it leaves the field out.

use serde::de::{self, Deserialize, Deserializer, EnumAccess, MapAccess, SeqAccess, VariantAccess, Visitor};
use std::borrow::Cow;
use std::fmt;
use std::marker::PhantomData;

/// A whole scene file: `Scene(cameras: {..}, materials: {..}, objects: {..}, lights: [..], environment: "..")`.
/// Every field may be left out (an empty scene is valid).
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(rename = "Scene", deny_unknown_fields)]
pub struct SceneDesc<'a> {
    /// Cameras by name. Default: none.
    #[serde(default, borrow)]
    pub cameras: NamedMap<'a, CameraDesc<'a>>,
    /// Materials by name. Default: none.
    #[serde(default, borrow)]
    pub materials: NamedMap<'a, MaterialDesc<'a>>,
    /// Objects by name. Default: none.
    #[serde(default, borrow)]
    pub objects: NamedMap<'a, ObjectDesc<'a>>,
    /// Default: no lights.
    #[serde(default, borrow)]
    pub lights: Vec<LightDesc<'a>>,
    /// An environment image (.hdr/.exr/.png), relative to the scene file. Default: none.
    #[serde(default, borrow)]
    pub environment: Option<Str<'a>>,
}

/// A pinhole or thin-lens perspective camera aimed at a point.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(rename = "Camera", deny_unknown_fields)]
pub struct CameraDesc<'a> {
    /// Eye position in world space. Required.
    pub position: [f32; 3],
    /// The point the camera looks at. Required; must differ from `position`.
    pub look_at: [f32; 3],
    /// World-space up hint. Default `(0, 1, 0)`; must not be parallel to the view direction.
    #[serde(default = "y_axis")]
    pub up: [f32; 3],
    /// Vertical field of view in degrees, in (0, 180). Default 45.
    #[serde(default = "default_fov_y")]
    pub fov_y: f32,
    /// Near plane distance, > 0. Default 0.1.
    #[serde(default = "default_near")]
    pub near: f32,
    /// Far plane distance, > near. Default 100.
    #[serde(default = "default_far")]
    pub far: f32,
    /// Lens diameter in world units, ≥ 0; 0 is a pinhole. Default 0.
    #[serde(default)]
    pub aperture: f32,
    /// Distance of the plane in focus along the view direction, > 0.
    /// Default: the distance from `position` to `look_at`.
    #[serde(default)]
    pub focus_distance: Option<f32>,
    /// Shutter open and close times in seconds, open ≤ close. Default `(0, 0)`: no motion blur.
    #[serde(default)]
    pub shutter: (f32, f32),
    /// Name of a flat object that does not move: the camera is this one reflected in the
    /// object's plane, the view a flat mirror shows (drawn without the mirror, clipped at its
    /// plane). Default none.
    #[serde(default, borrow)]
    pub mirror: Option<Str<'a>>,
}

/// A Phong / Blinn-Phong material with optional maps. Every field has a default.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(rename = "Material", deny_unknown_fields)]
pub struct MaterialDesc<'a> {
    /// Linear diffuse colour, RGB or RGBA (straight alpha). Default `(0.8, 0.8, 0.8, 1)`,
    /// OpenGL's default diffuse.
    #[serde(default = "default_base_color")]
    pub base_color: Rgba,
    /// Linear specular colour. Default `(0, 0, 0)` (matte, as OpenGL's default material).
    #[serde(default)]
    pub specular: Rgb,
    /// Phong exponent, ≥ 0. Default 32.
    #[serde(default = "default_shininess")]
    pub shininess: f32,
    /// Colour texture that modulates `base_color`. Default none.
    #[serde(default, borrow)]
    pub texture: Option<Str<'a>>,
    /// Tangent-space normal map (data, not colour). Default none.
    #[serde(default, borrow)]
    pub normal_map: Option<Str<'a>>,
    /// Height (bump) map, red channel (data, not colour). Default none.
    #[serde(default, borrow)]
    pub height_map: Option<Str<'a>>,
    /// Object-space displacement per unit of height-map value, ≥ 0. Default 0.05.
    #[serde(default = "default_height_scale")]
    pub height_scale: f32,
    /// Mirror (environment) reflection weight in [0, 1]. Default 0.
    #[serde(default)]
    pub reflectivity: f32,
    /// Coverage in [0, 1]; translucency is 1 − opacity. Default 1.
    #[serde(default = "one")]
    pub opacity: f32,
    /// Whether back faces are drawn (and lit with the flipped normal). Default false.
    #[serde(default)]
    pub double_sided: bool,
}

/// One object: a mesh with a material and a transform, optionally moving.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(rename = "Object", deny_unknown_fields)]
pub struct ObjectDesc<'a> {
    /// Required.
    #[serde(borrow)]
    pub mesh: MeshDesc<'a>,
    /// Name of a material in `materials`. Required.
    #[serde(borrow)]
    pub material: Str<'a>,
    /// Default `(0, 0, 0)`.
    #[serde(default)]
    pub translate: [f32; 3],
    /// Default: no rotation.
    #[serde(default)]
    pub rotate: RotateDesc,
    /// Per-axis scale, each > 0. Default `(1, 1, 1)`.
    #[serde(default = "ones")]
    pub scale: [f32; 3],
    /// World units per second. Default `(0, 0, 0)`.
    #[serde(default)]
    pub velocity: [f32; 3],
    /// Rotation per second about an axis through the object's origin. Default: none.
    #[serde(default)]
    pub spin: SpinDesc,
}

/// `(axis: (x, y, z), degrees: a)`. The axis need not be unit; it must be non-zero when
/// the angle is not. Default: axis `(0, 1, 0)`, 0 degrees.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(rename = "Rotate", deny_unknown_fields)]
pub struct RotateDesc {
    #[serde(default = "y_axis")]
    pub axis: [f32; 3],
    #[serde(default)]
    pub degrees: f32,
}

impl Default for RotateDesc {
    fn default() -> Self {
        Self { axis: y_axis(), degrees: 0.0 }
    }
}

/// `(axis: (x, y, z), degrees_per_second: w)`. Default: axis `(0, 1, 0)`, 0 degrees per second.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(rename = "Spin", deny_unknown_fields)]
pub struct SpinDesc {
    #[serde(default = "y_axis")]
    pub axis: [f32; 3],
    #[serde(default)]
    pub degrees_per_second: f32,
}

impl Default for SpinDesc {
    fn default() -> Self {
        Self { axis: y_axis(), degrees_per_second: 0.0 }
    }
}

/// A mesh kind with its parameters, e.g. `Sphere(radius: 1)`; `kind` locates errors.
pub type MeshDesc<'a> = Tagged<'a, ShapeDesc<'a>>;

/// The mesh kinds a scene can name.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeDesc<'a> {
    Sphere(SphereDesc),
    Plane(PlaneDesc),
    Cube(CubeDesc),
    Torus(TorusDesc),
    Obj(ObjDesc<'a>),
}

/// UV sphere centred at the origin. Default radius 1, 32 segments, 16 rings.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereDesc {
    /// > 0. Default 1.
    #[serde(default = "one")]
    pub radius: f32,
    /// Divisions around the Y axis, ≥ 3. Default 32.
    #[serde(default = "default_segments")]
    pub segments: u32,
    /// Divisions from pole to pole, ≥ 2. Default 16.
    #[serde(default = "default_rings")]
    pub rings: u32,
    /// Moves each vertex along its normal by a height field (true displaced geometry, what a
    /// bump map stands in for). Default none.
    #[serde(default)]
    pub displace: Option<DisplaceDesc>,
}

/// `displace: (height: Bumps(repeat_u: 8, repeat_v: 4), scale: 0.02)`: P' = P + b·N with
/// b = scale · h(u, v), the heights of mirage-core's `Height` (BumpMap's `height` parameter).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisplaceDesc {
    /// Required.
    pub height: HeightDesc,
    /// World units per unit of height; finite. Default 0.02.
    #[serde(default = "default_displace_scale")]
    pub scale: f32,
}

/// A procedural height field, with BumpMap's parameters and defaults.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub enum HeightDesc {
    Bumps {
        #[serde(default = "default_repeat_u")]
        repeat_u: u32,
        #[serde(default = "default_repeat_v")]
        repeat_v: u32,
    },
    Bricks {
        #[serde(default = "default_columns")]
        columns: u32,
        #[serde(default = "default_rows")]
        rows: u32,
        #[serde(default = "default_mortar")]
        mortar: f32,
        #[serde(default = "default_mortar")]
        bevel: f32,
    },
    Noise {
        #[serde(default = "default_noise_repeat")]
        repeat: u32,
        #[serde(default = "default_noise_repeat")]
        octaves: u32,
        #[serde(default)]
        seed: u32,
    },
}

fn default_displace_scale() -> f32 {
    0.02
}
fn default_repeat_u() -> u32 {
    8
}
fn default_repeat_v() -> u32 {
    4
}
fn default_columns() -> u32 {
    4
}
fn default_rows() -> u32 {
    8
}
fn default_mortar() -> f32 {
    0.01
}
fn default_noise_repeat() -> u32 {
    4
}

/// Rectangle in the XZ plane facing +Y, centred at the origin.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneDesc {
    /// Extent along X and Z, each > 0. Default `(1, 1)`.
    #[serde(default = "ones2")]
    pub size: (f32, f32),
    /// Quads along X and Z, each ≥ 1 (more for per-vertex effects). Default `(1, 1)`.
    #[serde(default = "ones2u")]
    pub subdivisions: (u32, u32),
    /// Moves each vertex along the normal by a height field. Default none.
    #[serde(default)]
    pub displace: Option<DisplaceDesc>,
}

/// Axis-aligned cube centred at the origin.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CubeDesc {
    /// Edge length, > 0. Default 1.
    #[serde(default = "one")]
    pub size: f32,
}

/// Torus around the Y axis (its major circle lies in the XZ plane).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorusDesc {
    /// Radius of the major circle, > 0. Default 1.
    #[serde(default = "one")]
    pub major: f32,
    /// Radius of the tube, > 0. Default 0.25.
    #[serde(default = "default_minor")]
    pub minor: f32,
    /// Divisions around the major circle, ≥ 3. Default 48.
    #[serde(default = "default_torus_segments")]
    pub segments: u32,
    /// Divisions around the tube, ≥ 3. Default 16.
    #[serde(default = "default_sides")]
    pub sides: u32,
}

/// A Wavefront OBJ file, relative to the scene file. Its materials are ignored.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjDesc<'a> {
    /// Required.
    #[serde(borrow)]
    pub path: Str<'a>,
}

/// A light kind with its parameters, e.g. `Point(position: (0, 3, 0))`; `kind` locates errors.
pub type LightDesc<'a> = Tagged<'a, LightKindDesc>;

#[derive(Clone, Debug, PartialEq)]
pub enum LightKindDesc {
    Directional(DirectionalDesc),
    Point(PointDesc),
    Ambient(AmbientDesc),
}

/// A light at infinity.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionalDesc {
    /// Direction the light travels (from the light into the scene), non-zero. Required.
    pub direction: [f32; 3],
    /// Linear colour. Default `(1, 1, 1)`.
    #[serde(default = "white")]
    pub color: Rgb,
    /// Irradiance scale, ≥ 0. Default 1.
    #[serde(default = "one")]
    pub intensity: f32,
}

/// A point light; irradiance falls off as intensity / distance².
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointDesc {
    /// Where the light is at time 0. Required.
    pub position: [f32; 3],
    /// World units per second it moves by (as objects' `velocity`). Default `(0, 0, 0)`.
    #[serde(default)]
    pub velocity: [f32; 3],
    /// Linear colour. Default `(1, 1, 1)`.
    #[serde(default = "white")]
    pub color: Rgb,
    /// Radiant intensity scale, ≥ 0. Default 1.
    #[serde(default = "one")]
    pub intensity: f32,
}

/// Constant light from everywhere.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmbientDesc {
    /// Linear colour. Required.
    pub color: Rgb,
    /// Scale, ≥ 0. Default 1.
    #[serde(default = "one")]
    pub intensity: f32,
}

/// A string of the scene text: borrowed (and so locatable) unless it was written with escapes.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Str<'a>(pub Cow<'a, str>);

impl Str<'_> {
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl<'de: 'a, 'a> Deserialize<'de> for Str<'a> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_str(StrVisitor(PhantomData))
    }
}

struct StrVisitor<'a>(PhantomData<&'a ()>);

impl<'de: 'a, 'a> Visitor<'de> for StrVisitor<'a> {
    type Value = Str<'a>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a string")
    }
    fn visit_borrowed_str<E: de::Error>(self, v: &'de str) -> Result<Self::Value, E> {
        Ok(Str(Cow::Borrowed(v)))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        Ok(Str(Cow::Owned(v.to_owned())))
    }
    fn visit_string<E: de::Error>(self, v: String) -> Result<Self::Value, E> {
        Ok(Str(Cow::Owned(v)))
    }
}

/// An enum variant name as written (ron lends identifiers from the text).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Ident<'a>(pub Cow<'a, str>);

impl<'de: 'a, 'a> Deserialize<'de> for Ident<'a> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_identifier(StrVisitor(PhantomData)).map(|s| Ident(s.0))
    }
}

/// A RON map in file order. Duplicate keys are kept so that the scene check can report
/// them with both positions (a `HashMap` would silently keep the last).
#[derive(Clone, Debug, PartialEq)]
pub struct NamedMap<'a, T>(pub Vec<(Str<'a>, T)>);

impl<T> Default for NamedMap<'_, T> {
    fn default() -> Self {
        Self(Vec::new())
    }
}

impl<'de: 'a, 'a, T: Deserialize<'de>> Deserialize<'de> for NamedMap<'a, T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<'a, T>(PhantomData<(&'a (), T)>);
        impl<'de: 'a, 'a, T: Deserialize<'de>> Visitor<'de> for V<'a, T> {
            type Value = NamedMap<'a, T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a map from names to entries")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut entries = Vec::new();
                while let Some(entry) = map.next_entry::<Str<'a>, T>()? {
                    entries.push(entry);
                }
                Ok(NamedMap(entries))
            }
        }
        d.deserialize_map(V(PhantomData))
    }
}

/// Linear RGB, written `(r, g, b)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(transparent)]
pub struct Rgb(pub [f32; 3]);

/// Linear RGB or RGBA, written `(r, g, b)` or `(r, g, b, a)`; alpha defaults to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rgba(pub [f32; 4]);

impl<'de> Deserialize<'de> for Rgba {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Rgba;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a colour (r, g, b) or (r, g, b, a)")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Rgba, A::Error> {
                let mut c = [0.0, 0.0, 0.0, 1.0];
                for (i, slot) in c.iter_mut().enumerate() {
                    match seq.next_element::<f32>()? {
                        Some(v) => *slot = v,
                        None if i == 3 => break,
                        None => return Err(de::Error::invalid_length(i, &self)),
                    }
                }
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(5, &self));
                }
                Ok(Rgba(c))
            }
        }
        d.deserialize_tuple(4, V)
    }
}

/// An enum value whose variant name is kept with its position in the text, so that
/// checks of its parameters can point at it (ron lends no position for numbers).
#[derive(Clone, Debug, PartialEq)]
pub struct Tagged<'a, T> {
    pub kind: Ident<'a>,
    pub value: T,
}

/// An enum of struct variants that [`Tagged`] can read.
pub trait Variants<'de>: Sized {
    const NAME: &'static str;
    const VARIANTS: &'static [&'static str];
    /// Reads the parameters of variant `kind` (one of `VARIANTS`).
    fn variant<A: VariantAccess<'de>>(kind: &str, access: A) -> Result<Self, A::Error>;
}

impl<'de: 'a, 'a, T: Variants<'de>> Deserialize<'de> for Tagged<'a, T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<'a, T>(PhantomData<(&'a (), T)>);
        impl<'de: 'a, 'a, T: Variants<'de>> Visitor<'de> for V<'a, T> {
            type Value = Tagged<'a, T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "one of {}", T::VARIANTS.join(", "))
            }
            fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<Self::Value, A::Error> {
                let (kind, access): (Ident<'a>, A::Variant) = data.variant()?;
                if !T::VARIANTS.contains(&&*kind.0) {
                    return Err(de::Error::unknown_variant(&kind.0, T::VARIANTS));
                }
                let value = T::variant(&kind.0, access)?;
                Ok(Tagged { kind, value })
            }
        }
        d.deserialize_enum(T::NAME, T::VARIANTS, V(PhantomData))
    }
}

/// Presents a struct variant's parameters as a deserializer, so a derived struct reads them.
struct StructVariant<A>(A);

impl<'de, A: VariantAccess<'de>> Deserializer<'de> for StructVariant<A> {
    type Error = A::Error;
    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, A::Error> {
        self.0.struct_variant(&[], visitor)
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, A::Error> {
        self.0.struct_variant(fields, visitor)
    }
    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier ignored_any
    }
}

fn read<'de, T: Deserialize<'de>, A: VariantAccess<'de>>(access: A) -> Result<T, A::Error> {
    T::deserialize(StructVariant(access))
}

impl<'de: 'a, 'a> Variants<'de> for ShapeDesc<'a> {
    const NAME: &'static str = "Mesh";
    const VARIANTS: &'static [&'static str] = &["Sphere", "Plane", "Cube", "Torus", "Obj"];
    fn variant<A: VariantAccess<'de>>(kind: &str, access: A) -> Result<Self, A::Error> {
        Ok(match kind {
            "Sphere" => ShapeDesc::Sphere(read(access)?),
            "Plane" => ShapeDesc::Plane(read(access)?),
            "Cube" => ShapeDesc::Cube(read(access)?),
            "Torus" => ShapeDesc::Torus(read(access)?),
            "Obj" => ShapeDesc::Obj(read(access)?),
            other => return Err(de::Error::unknown_variant(other, Self::VARIANTS)),
        })
    }
}

impl<'de> Variants<'de> for LightKindDesc {
    const NAME: &'static str = "Light";
    const VARIANTS: &'static [&'static str] = &["Directional", "Point", "Ambient"];
    fn variant<A: VariantAccess<'de>>(kind: &str, access: A) -> Result<Self, A::Error> {
        Ok(match kind {
            "Directional" => LightKindDesc::Directional(read(access)?),
            "Point" => LightKindDesc::Point(read(access)?),
            "Ambient" => LightKindDesc::Ambient(read(access)?),
            other => return Err(de::Error::unknown_variant(other, Self::VARIANTS)),
        })
    }
}

fn one() -> f32 {
    1.0
}
fn ones() -> [f32; 3] {
    [1.0; 3]
}
fn ones2() -> (f32, f32) {
    (1.0, 1.0)
}
fn ones2u() -> (u32, u32) {
    (1, 1)
}
fn y_axis() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn white() -> Rgb {
    Rgb([1.0; 3])
}
fn default_fov_y() -> f32 {
    45.0
}
fn default_near() -> f32 {
    0.1
}
fn default_far() -> f32 {
    100.0
}
fn default_base_color() -> Rgba {
    Rgba([0.8, 0.8, 0.8, 1.0])
}
fn default_shininess() -> f32 {
    32.0
}
fn default_height_scale() -> f32 {
    0.05
}
fn default_segments() -> u32 {
    32
}
fn default_rings() -> u32 {
    16
}
fn default_minor() -> f32 {
    0.25
}
fn default_torus_segments() -> u32 {
    48
}
fn default_sides() -> u32 {
    16
}
