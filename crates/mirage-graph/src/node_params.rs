//! A node's parameters as a Rust struct: [`node_params!`](macro@crate::node_params) declares it with
//! its defaults, ranges and docs, and derives the parameter specs, the reading from a graph's
//! [`Params`] and the uniform block both backends share (its WGSL struct and its bytes).

use crate::param::{ParamError, ParamSpec, Params};

/// What [`node_params!`](macro@crate::node_params) implements.
pub trait NodeParams: Sized + Send + Sync + 'static {
    /// The parameters' specs, in declaration order.
    fn specs() -> Vec<ParamSpec>;
    /// The values a step's (validated) parameters hold.
    fn from_params(params: &Params) -> Result<Self, ParamError>;
    /// `struct NAME { field: type, … }`: the WGSL struct whose layout [`Self::uniform_bytes`]
    /// follows.
    fn wgsl_struct(name: &str) -> String;
    /// The values as a WGSL uniform buffer holds them (a multiple of 16 bytes).
    fn uniform_bytes(&self) -> Vec<u8>;
}

/// A field type of a parameter struct: its WGSL type and alignment, and its bytes.
pub trait UniformField {
    const WGSL: &'static str;
    const ALIGN: usize;
    fn bytes(&self) -> Vec<u8>;
}

impl UniformField for f32 {
    const WGSL: &'static str = "f32";
    const ALIGN: usize = 4;
    fn bytes(&self) -> Vec<u8> {
        self.to_le_bytes().to_vec()
    }
}

impl UniformField for i32 {
    const WGSL: &'static str = "i32";
    const ALIGN: usize = 4;
    fn bytes(&self) -> Vec<u8> {
        self.to_le_bytes().to_vec()
    }
}

/// WGSL has no host-shareable bool: a `u32`, 0 or 1.
impl UniformField for bool {
    const WGSL: &'static str = "u32";
    const ALIGN: usize = 4;
    fn bytes(&self) -> Vec<u8> {
        u32::from(*self).to_le_bytes().to_vec()
    }
}

/// A colour: `vec4<f32>`.
impl UniformField for [f32; 4] {
    const WGSL: &'static str = "vec4<f32>";
    const ALIGN: usize = 16;
    fn bytes(&self) -> Vec<u8> {
        self.iter().flat_map(|c| c.to_le_bytes()).collect()
    }
}

/// Appends a field at its WGSL alignment (what [`node_params!`](macro@crate::node_params) expands to).
pub fn push_field<F: UniformField>(out: &mut Vec<u8>, value: &F) {
    out.resize(out.len().next_multiple_of(F::ALIGN), 0);
    out.extend(value.bytes());
}

/// Pads a uniform block to a multiple of 16 bytes (at least 16: WGSL has no empty struct).
pub fn finish_block(mut out: Vec<u8>) -> Vec<u8> {
    out.resize(out.len().next_multiple_of(16).max(16), 0);
    out
}

/// The spec of a field of type `F` (what [`node_params!`](macro@crate::node_params) expands to).
pub trait FieldSpec: Sized {
    fn spec(name: &'static str, default: Self, range: Option<(Self, Self)>, doc: &'static str) -> ParamSpec;
    fn get(params: &Params, name: &str) -> Result<Self, ParamError>;
}

impl FieldSpec for f32 {
    fn spec(name: &'static str, default: f32, range: Option<(f32, f32)>, doc: &'static str) -> ParamSpec {
        let (min, max) = range.unwrap_or((f32::MIN, f32::MAX));
        ParamSpec::float(name, f64::from(default), f64::from(min), f64::from(max), doc)
    }
    fn get(params: &Params, name: &str) -> Result<f32, ParamError> {
        params.float(name)
    }
}

impl FieldSpec for i32 {
    fn spec(name: &'static str, default: i32, range: Option<(i32, i32)>, doc: &'static str) -> ParamSpec {
        let (min, max) = range.unwrap_or((i32::MIN, i32::MAX));
        ParamSpec::int(name, i64::from(default), i64::from(min), i64::from(max), doc)
    }
    fn get(params: &Params, name: &str) -> Result<i32, ParamError> {
        // The range keeps it in i32.
        params.int(name).map(|v| v as i32)
    }
}

impl FieldSpec for bool {
    fn spec(name: &'static str, default: bool, _: Option<(bool, bool)>, doc: &'static str) -> ParamSpec {
        ParamSpec::bool(name, default, doc)
    }
    fn get(params: &Params, name: &str) -> Result<bool, ParamError> {
        params.bool(name)
    }
}

impl FieldSpec for [f32; 4] {
    fn spec(name: &'static str, default: [f32; 4], _: Option<([f32; 4], [f32; 4])>, doc: &'static str) -> ParamSpec {
        ParamSpec::color(name, default, doc)
    }
    fn get(params: &Params, name: &str) -> Result<[f32; 4], ParamError> {
        params.color(name)
    }
}

/// Declares a node's parameter struct: each field with its type (`f32`, `i32`, `bool`, or
/// `[f32; 4]` for a colour) and its default, its doc comment as the parameter's doc and an
/// optional inclusive `#[range(min, max)]` after it. Implements [`NodeParams`].
///
/// ```
/// mirage_graph::node_params! {
///     /// Invert's parameters.
///     pub struct InvertParams {
///         /// 0 keeps the input, 1 inverts fully
///         #[range(0.0, 1.0)]
///         amount: f32 = 1.0,
///     }
/// }
/// use mirage_graph::node_params::NodeParams;
/// let specs = InvertParams::specs();
/// assert_eq!((specs[0].name, specs[0].doc), ("amount", "0 keeps the input, 1 inverts fully"));
/// assert_eq!(InvertParams::wgsl_struct("InvertParams"), "struct InvertParams {\n    amount: f32,\n}\n");
/// assert_eq!(InvertParams { amount: 0.5 }.uniform_bytes().len(), 16);
/// ```
#[macro_export]
macro_rules! node_params {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $(
                $(#[doc = $doc:literal])*
                $(#[range($min:literal, $max:literal)])?
                $field:ident : $ty:ty = $default:expr
            ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        $vis struct $name {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }

        impl $crate::node_params::NodeParams for $name {
            fn specs() -> Vec<$crate::ParamSpec> {
                vec![$(
                    <$ty as $crate::node_params::FieldSpec>::spec(
                        stringify!($field),
                        $default,
                        $crate::node_params!(@range $($min, $max)?),
                        concat!($($doc),*).trim_ascii(),
                    )
                ),*]
            }
            fn from_params(params: &$crate::Params) -> Result<Self, $crate::param::ParamError> {
                Ok(Self { $( $field: <$ty as $crate::node_params::FieldSpec>::get(params, stringify!($field))?, )* })
            }
            fn wgsl_struct(name: &str) -> String {
                let mut s = format!("struct {name} {{\n");
                $( s.push_str(&format!("    {}: {},\n", stringify!($field), <$ty as $crate::node_params::UniformField>::WGSL)); )*
                if s.ends_with("{\n") {
                    s.push_str("    unused: u32,\n");
                }
                s.push_str("}\n");
                s
            }
            fn uniform_bytes(&self) -> Vec<u8> {
                let mut out = Vec::new();
                $( $crate::node_params::push_field(&mut out, &self.$field); )*
                $crate::node_params::finish_block(out)
            }
        }
    };
    (@range $min:literal, $max:literal) => { Some(($min, $max)) };
    (@range) => { None };
}

#[cfg(test)]
mod tests {
    use super::NodeParams;
    use crate::param::{ParamType, ParamValue};

    crate::node_params! {
        /// Every field type.
        struct Every {
            /// a gain
            /// in stops
            #[range(-4.0, 4.0)]
            gain: f32 = 1.5,
            /// taps
            #[range(1, 9)]
            taps: i32 = 3,
            flip: bool = true,
            /// a tint
            tint: [f32; 4] = [1.0, 0.5, 0.25, 1.0],
        }
    }

    #[test]
    fn the_specs_carry_defaults_ranges_and_docs() {
        let specs = Every::specs();
        let names: Vec<&str> = specs.iter().map(|s| s.name).collect();
        assert_eq!(names, ["gain", "taps", "flip", "tint"]);
        assert!(matches!(specs[0].ty, ParamType::Float { min: -4.0, max: 4.0 }));
        assert_eq!(specs[0].default, Some(ParamValue::Float(1.5)));
        assert_eq!(specs[0].doc, "a gain in stops");
        assert!(matches!(specs[1].ty, ParamType::Int { min: 1, max: 9 }));
        assert_eq!(specs[2].default, Some(ParamValue::Bool(true)));
        assert_eq!(specs[2].doc, "");
        assert_eq!(specs[3].default, Some(ParamValue::Color([1.0, 0.5, 0.25, 1.0])));
    }

    /// The bytes follow WGSL's uniform layout of the struct it declares: naga's offsets.
    #[test]
    fn the_uniform_bytes_follow_the_wgsl_structs_layout() {
        let value = Every { gain: 2.0, taps: 5, flip: true, tint: [0.1, 0.2, 0.3, 0.4] };
        let bytes = value.uniform_bytes();
        let source = format!("{}@group(0) @binding(0) var<uniform> p: Every;\n", Every::wgsl_struct("Every"));
        let module = naga::front::wgsl::parse_str(&source).expect("the struct parses");
        let (_, ty) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("Every")).expect("declared");
        let naga::TypeInner::Struct { members, span } = &ty.inner else { panic!("a struct") };
        assert_eq!(bytes.len(), (*span as usize).next_multiple_of(16));
        let at = |name: &str| members.iter().find(|m| m.name.as_deref() == Some(name)).expect("member").offset as usize;
        let word = |o: usize| [bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]];
        assert_eq!(f32::from_le_bytes(word(at("gain"))), 2.0);
        assert_eq!(i32::from_le_bytes(word(at("taps"))), 5);
        assert_eq!(u32::from_le_bytes(word(at("flip"))), 1);
        assert_eq!(at("tint"), 16);
        assert_eq!(f32::from_le_bytes(word(at("tint") + 12)), 0.4);
    }
}
