//! Port types: what flows along an edge, and what an input accepts.

pub use mirage_core::color::{Alpha, Transfer};
use std::fmt;

/// The type of a node output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PortType {
    /// RGBA colour with its alpha convention and transfer function.
    Color { alpha: Alpha, transfer: Transfer },
    /// Depth (NDC depth in the red channel, linear eye distance in green).
    Depth,
    /// One scalar per pixel, in the red channel.
    Scalar,
    /// An environment map in some layout.
    EnvMap,
    /// A G-buffer channel, by name.
    GBuffer(&'static str),
}

impl PortType {
    /// Linear, premultiplied colour: what most compositing nodes take and give.
    pub const COLOR: PortType = PortType::Color { alpha: Alpha::Premultiplied, transfer: Transfer::Linear };
}

/// What an input accepts: a port type, with `None` meaning "either" for colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PortPattern {
    Color { alpha: Option<Alpha>, transfer: Option<Transfer> },
    Exactly(PortType),
}

impl PortPattern {
    pub const COLOR: PortPattern = PortPattern::Color { alpha: Some(Alpha::Premultiplied), transfer: Some(Transfer::Linear) };
    pub const ANY_COLOR: PortPattern = PortPattern::Color { alpha: None, transfer: None };

    pub fn accepts(&self, ty: PortType) -> bool {
        match (*self, ty) {
            (PortPattern::Color { alpha, transfer }, PortType::Color { alpha: a, transfer: t }) => {
                alpha.is_none_or(|x| x == a) && transfer.is_none_or(|x| x == t)
            }
            (PortPattern::Exactly(p), t) => p == t,
            _ => false,
        }
    }
}

fn alpha_name(a: Alpha) -> &'static str {
    match a {
        Alpha::Premultiplied => "premultiplied",
        Alpha::Straight => "straight",
    }
}

fn transfer_name(t: Transfer) -> &'static str {
    match t {
        Transfer::Linear => "linear",
        Transfer::Srgb => "sRGB-encoded",
    }
}

impl fmt::Display for PortType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PortType::Color { alpha, transfer } => write!(f, "Color({}, {})", transfer_name(*transfer), alpha_name(*alpha)),
            PortType::Depth => f.write_str("Depth"),
            PortType::Scalar => f.write_str("Scalar"),
            PortType::EnvMap => f.write_str("EnvMap"),
            PortType::GBuffer(c) => write!(f, "GBuffer({c})"),
        }
    }
}

impl fmt::Display for PortPattern {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PortPattern::Color { alpha, transfer } => {
                let t = transfer.map_or("any transfer", transfer_name);
                let a = alpha.map_or("any alpha", alpha_name);
                write!(f, "Color({t}, {a})")
            }
            PortPattern::Exactly(t) => t.fmt(f),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_patterns_match_by_convention() {
        let srgb = PortType::Color { alpha: Alpha::Straight, transfer: Transfer::Srgb };
        assert!(PortPattern::COLOR.accepts(PortType::COLOR));
        assert!(!PortPattern::COLOR.accepts(srgb));
        assert!(PortPattern::ANY_COLOR.accepts(srgb));
        assert!(!PortPattern::ANY_COLOR.accepts(PortType::Depth));
        assert!(PortPattern::Exactly(PortType::Depth).accepts(PortType::Depth));
        assert_eq!(srgb.to_string(), "Color(sRGB-encoded, straight)");
    }
}
