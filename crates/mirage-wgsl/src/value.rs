//! Values and types crossing the API, and their conversion to and from frame words.

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ScalarType {
    F32,
    I32,
    U32,
    Bool,
}

/// A parameter's or result's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ValueType {
    Scalar(ScalarType),
    /// `vecN<T>`: (N, T).
    Vector(u8, ScalarType),
    /// `matCxR<f32>`.
    Matrix {
        columns: u8,
        rows: u8,
    },
    /// A struct or fixed-size array: the type's handle in the compiled module's type arena.
    Other(naga::Handle<naga::Type>),
}

/// The components of a [`Value::Vector`]; entries past its length are zero (`false`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Components {
    F32([f32; 4]),
    I32([i32; 4]),
    U32([u32; 4]),
    Bool([bool; 4]),
}

/// A value crossing the API.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    F32(f32),
    I32(i32),
    U32(u32),
    Bool(bool),
    /// `vecN<T>` with `len` = N (2..=4).
    Vector {
        len: u8,
        components: Components,
    },
    /// `matCxR<f32>`, column-major: `data[column][row]`; entries outside C×R are zero.
    Matrix {
        columns: u8,
        rows: u8,
        data: [[f32; 4]; 4],
    },
    /// A fixed-size array, element by element.
    Array(Vec<Value>),
    /// A struct, member by member in declaration order.
    Struct(Vec<Value>),
}

impl Value {
    pub fn vec2(x: f32, y: f32) -> Value {
        Value::Vector {
            len: 2,
            components: Components::F32([x, y, 0.0, 0.0]),
        }
    }
    pub fn vec3(x: f32, y: f32, z: f32) -> Value {
        Value::Vector {
            len: 3,
            components: Components::F32([x, y, z, 0.0]),
        }
    }
    pub fn vec4(x: f32, y: f32, z: f32, w: f32) -> Value {
        Value::Vector {
            len: 4,
            components: Components::F32([x, y, z, w]),
        }
    }
    pub fn vec2_i32(x: i32, y: i32) -> Value {
        Value::Vector {
            len: 2,
            components: Components::I32([x, y, 0, 0]),
        }
    }
    pub fn vec2_u32(x: u32, y: u32) -> Value {
        Value::Vector {
            len: 2,
            components: Components::U32([x, y, 0, 0]),
        }
    }
    pub fn vec4_i32(x: i32, y: i32, z: i32, w: i32) -> Value {
        Value::Vector {
            len: 4,
            components: Components::I32([x, y, z, w]),
        }
    }
    pub fn vec4_u32(x: u32, y: u32, z: u32, w: u32) -> Value {
        Value::Vector {
            len: 4,
            components: Components::U32([x, y, z, w]),
        }
    }
    pub fn vec4_bool(x: bool, y: bool, z: bool, w: bool) -> Value {
        Value::Vector {
            len: 4,
            components: Components::Bool([x, y, z, w]),
        }
    }

    /// A `matCxR<f32>` from its columns (each `rows` long).
    pub fn matrix(columns: &[&[f32]]) -> Value {
        let mut data = [[0.0; 4]; 4];
        for (c, column) in columns.iter().enumerate() {
            data[c][..column.len()].copy_from_slice(column);
        }
        Value::Matrix {
            columns: columns.len() as u8,
            rows: columns.first().map_or(0, |c| c.len()) as u8,
            data,
        }
    }

    /// The components of a `vec4<f32>`.
    pub fn as_vec4(&self) -> Option<[f32; 4]> {
        match self {
            Value::Vector {
                len: 4,
                components: Components::F32(v),
            } => Some(*v),
            _ => None,
        }
    }

    /// The components of any `vecN<f32>` (N of them).
    pub fn as_f32s(&self) -> Option<&[f32]> {
        match self {
            Value::Vector {
                len,
                components: Components::F32(v),
            } => Some(&v[..*len as usize]),
            _ => None,
        }
    }

    pub fn as_f32(&self) -> Option<f32> {
        match self {
            Value::F32(x) => Some(*x),
            _ => None,
        }
    }
}

/// The layout of a parameter or result, to move a [`Value`] in and out of frame words.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Shape {
    Scalar(ScalarType),
    Vector(u8, ScalarType),
    Matrix { columns: u8, rows: u8 },
    Array(Box<Shape>, u32),
    Struct(Vec<Shape>),
}

fn scalar_to_word(ty: ScalarType, v: &Value) -> Option<u32> {
    match (ty, v) {
        (ScalarType::F32, Value::F32(x)) => Some(x.to_bits()),
        (ScalarType::I32, Value::I32(x)) => Some(*x as u32),
        (ScalarType::U32, Value::U32(x)) => Some(*x),
        (ScalarType::Bool, Value::Bool(x)) => Some(*x as u32),
        _ => None,
    }
}

fn word_to_scalar(ty: ScalarType, w: u32) -> Value {
    match ty {
        ScalarType::F32 => Value::F32(f32::from_bits(w)),
        ScalarType::I32 => Value::I32(w as i32),
        ScalarType::U32 => Value::U32(w),
        ScalarType::Bool => Value::Bool(w != 0),
    }
}

impl Shape {
    pub fn words(&self) -> usize {
        match self {
            Shape::Scalar(_) => 1,
            Shape::Vector(n, _) => *n as usize,
            Shape::Matrix { columns, rows } => (*columns * *rows) as usize,
            Shape::Array(elem, len) => elem.words() * *len as usize,
            Shape::Struct(members) => members.iter().map(Shape::words).sum(),
        }
    }

    /// Writes `v` into `out` (exactly `self.words()` long); false when `v` has another shape.
    #[inline]
    pub fn write(&self, v: &Value, out: &mut [u32]) -> bool {
        match (self, v) {
            (Shape::Scalar(ty), v) => scalar_to_word(*ty, v).map(|w| out[0] = w).is_some(),
            (Shape::Vector(n, ty), Value::Vector { len, components }) if len == n => {
                let n = *n as usize;
                match (ty, components) {
                    (ScalarType::F32, Components::F32(c)) => out
                        .iter_mut()
                        .zip(&c[..n])
                        .for_each(|(o, x)| *o = x.to_bits()),
                    (ScalarType::I32, Components::I32(c)) => out
                        .iter_mut()
                        .zip(&c[..n])
                        .for_each(|(o, x)| *o = *x as u32),
                    (ScalarType::U32, Components::U32(c)) => {
                        out.iter_mut().zip(&c[..n]).for_each(|(o, x)| *o = *x)
                    }
                    (ScalarType::Bool, Components::Bool(c)) => out
                        .iter_mut()
                        .zip(&c[..n])
                        .for_each(|(o, x)| *o = *x as u32),
                    _ => return false,
                }
                true
            }
            (
                Shape::Matrix { columns, rows },
                Value::Matrix {
                    columns: c,
                    rows: r,
                    data,
                },
            ) if c == columns && r == rows => {
                let rows = *rows as usize;
                for (column, chunk) in data.iter().zip(out.chunks_exact_mut(rows)) {
                    chunk
                        .iter_mut()
                        .zip(column)
                        .for_each(|(o, x)| *o = x.to_bits());
                }
                true
            }
            (Shape::Array(elem, len), Value::Array(items)) if items.len() == *len as usize => {
                let w = elem.words();
                items
                    .iter()
                    .zip(out.chunks_exact_mut(w))
                    .all(|(item, chunk)| elem.write(item, chunk))
            }
            (Shape::Struct(members), Value::Struct(items)) if items.len() == members.len() => {
                let mut at = 0;
                members.iter().zip(items).all(|(m, item)| {
                    let w = m.words();
                    at += w;
                    m.write(item, &mut out[at - w..at])
                })
            }
            _ => false,
        }
    }

    #[inline]
    pub fn read(&self, words: &[u32]) -> Value {
        match self {
            Shape::Scalar(ty) => word_to_scalar(*ty, words[0]),
            Shape::Vector(n, ty) => {
                let mut bits = [0u32; 4];
                bits.iter_mut()
                    .zip(&words[..*n as usize])
                    .for_each(|(b, w)| *b = *w);
                let components = match ty {
                    ScalarType::F32 => Components::F32(bits.map(f32::from_bits)),
                    ScalarType::I32 => Components::I32(bits.map(|b| b as i32)),
                    ScalarType::U32 => Components::U32(bits),
                    ScalarType::Bool => Components::Bool(bits.map(|b| b != 0)),
                };
                Value::Vector {
                    len: *n,
                    components,
                }
            }
            Shape::Matrix { columns, rows } => {
                let mut data = [[0.0; 4]; 4];
                for (column, chunk) in data
                    .iter_mut()
                    .zip(words.chunks_exact(*rows as usize))
                    .take(*columns as usize)
                {
                    column
                        .iter_mut()
                        .zip(chunk)
                        .for_each(|(d, w)| *d = f32::from_bits(*w));
                }
                Value::Matrix {
                    columns: *columns,
                    rows: *rows,
                    data,
                }
            }
            Shape::Array(elem, len) => {
                let w = elem.words();
                Value::Array(
                    words
                        .chunks_exact(w)
                        .take(*len as usize)
                        .map(|c| elem.read(c))
                        .collect(),
                )
            }
            Shape::Struct(members) => {
                let mut at = 0;
                Value::Struct(
                    members
                        .iter()
                        .map(|m| {
                            at += m.words();
                            m.read(&words[at - m.words()..at])
                        })
                        .collect(),
                )
            }
        }
    }
}
