//! Every Rust struct uploaded as a uniform block against the WGSL struct it mirrors, as naga lays
//! that out: the same size, and every member at the same offset with the same size and scalar
//! kinds (f32, u32, i32 word by word), matched by name. A Rust array `normal` may stand for WGSL's
//! `normal0`, `normal1`, … (or the other way round); padding (a name starting with `_`, or a gap
//! WGSL's alignment leaves) lines up only with padding. So a field added, moved, retyped or
//! renamed on one side only fails here. A unit test because the structs are private to their
//! techniques (`offset_of!` needs their fields in sight): each gpu.rs lists its own.

use std::ops::Range;

/// What a 4-byte word holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Word {
    F32,
    U32,
    I32,
}

/// The words of a Rust type that goes into a uniform block.
pub(crate) trait Words {
    fn words() -> Vec<Word>;
}
impl Words for f32 {
    fn words() -> Vec<Word> {
        vec![Word::F32]
    }
}
impl Words for u32 {
    fn words() -> Vec<Word> {
        vec![Word::U32]
    }
}
impl Words for i32 {
    fn words() -> Vec<Word> {
        vec![Word::I32]
    }
}
impl<T: Words, const N: usize> Words for [T; N] {
    fn words() -> Vec<Word> {
        (0..N).flat_map(|_| T::words()).collect()
    }
}

/// A member of either side: its bytes and what each word holds (`None`: WGSL's implicit padding).
#[derive(Clone, Debug)]
pub(crate) struct Member {
    pub name: String,
    pub bytes: Range<usize>,
    pub words: Vec<Option<Word>>,
}

impl Member {
    fn is_padding(&self) -> bool {
        self.name.is_empty() || self.name.starts_with('_')
    }
}

/// A Rust struct's layout, from [`rust_layout!`].
pub(crate) struct RustStruct {
    pub name: &'static str,
    pub size: usize,
    pub members: Vec<Member>,
}

impl RustStruct {
    /// Its words in order (for a struct nested in another: `impl Words`).
    pub fn words(&self) -> Vec<Word> {
        let mut members: Vec<&Member> = self.members.iter().collect();
        members.sort_by_key(|m| m.bytes.start);
        members.iter().flat_map(|m| m.words.iter().map(|w| w.expect("Rust words are known"))).collect()
    }
}

/// One field: its name, offset and, through the accessor, its type.
pub(crate) fn member<S, T: Words>(name: &str, offset: usize, _field: impl Fn(&S) -> &T) -> Member {
    Member { name: name.into(), bytes: offset..offset + size_of::<T>(), words: T::words().into_iter().map(Some).collect() }
}

/// The layout of `$ty`, listing every field (a field left out leaves a hole the test reports).
macro_rules! rust_layout {
    ($ty:ident { $($field:ident),* $(,)? }) => {
        $crate::uniform_layout::RustStruct {
            name: stringify!($ty),
            size: ::std::mem::size_of::<$ty>(),
            members: vec![$($crate::uniform_layout::member(stringify!($field), ::std::mem::offset_of!($ty, $field), |s: &$ty| &s.$field)),*],
        }
    };
}
pub(crate) use rust_layout;

/// A Rust struct and the WGSL struct it mirrors, in the module source its pipeline compiles.
pub(crate) struct Mirror {
    pub source: String,
    pub wgsl: &'static str,
    pub rust: RustStruct,
}

mod tests {
    use super::*;
    use naga::{ArraySize, Module, ScalarKind, TypeInner};

    /// Each technique's mirrors, by folder.
    fn mirrors() -> Vec<(&'static str, Vec<Mirror>)> {
        vec![
            ("accumulate", crate::accumulate::uniform_mirrors()),
            ("bump", crate::bump::uniform_mirrors()),
            ("composite", crate::composite::uniform_mirrors()),
            ("envmap", crate::envmap::uniform_mirrors()),
            ("fog", crate::fog::uniform_mirrors()),
            ("mirror", crate::mirror::uniform_mirrors()),
            ("pattern", crate::pattern::uniform_mirrors()),
            ("raster", crate::raster::uniform_mirrors()),
            ("shade", crate::shade::uniform_mirrors()),
            ("shift", crate::shift::uniform_mirrors()),
            ("tonemap", crate::tonemap::uniform_mirrors()),
        ]
    }

    /// `Pod` structs that are not uniform blocks, with why.
    const NOT_UNIFORMS: &[(&str, &str)] = &[("raster", "Vertex")]; // a vertex buffer: its attributes are declared in Rust

    fn parse(source: &str) -> Module {
        naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{}", e.emit_to_string(source)))
    }

    fn words_of(module: &Module, ty: naga::Handle<naga::Type>) -> Vec<Option<Word>> {
        let scalar = |s: naga::Scalar| {
            assert_eq!(s.width, 4, "only 4-byte scalars are mirrored");
            Some(match s.kind {
                ScalarKind::Float => Word::F32,
                ScalarKind::Uint => Word::U32,
                ScalarKind::Sint => Word::I32,
                other => panic!("no Rust mirror for a {other:?} scalar"),
            })
        };
        match &module.types[ty].inner {
            TypeInner::Scalar(s) => vec![scalar(*s)],
            TypeInner::Vector { size, scalar: s } => vec![scalar(*s); *size as usize],
            TypeInner::Matrix { columns, rows, scalar: s } => {
                // Columns are vectors, aligned as vectors: vec3 columns take four words.
                let stride = if *rows as usize == 2 { 2 } else { 4 };
                let column: Vec<_> = (0..stride).map(|r| if r < *rows as usize { scalar(*s) } else { None }).collect();
                column.repeat(*columns as usize)
            }
            TypeInner::Array { base, size: ArraySize::Constant(n), stride } => {
                let mut element = words_of(module, *base);
                element.resize(*stride as usize / 4, None);
                element.repeat(n.get() as usize)
            }
            TypeInner::Struct { members, span } => members_of(module, members, *span).into_iter().flat_map(|m| m.words).collect(),
            other => panic!("no Rust mirror for {other:?}"),
        }
    }

    /// A WGSL struct's members with its implicit gaps as nameless padding, tiling `0..span`.
    fn members_of(module: &Module, members: &[naga::StructMember], span: u32) -> Vec<Member> {
        let mut out: Vec<Member> = Vec::new();
        let gap = |from: usize, to: usize| Member { name: String::new(), bytes: from..to, words: vec![None; (to - from) / 4] };
        for m in members {
            let (start, size) = (m.offset as usize, module.types[m.ty].inner.size(module.to_ctx()) as usize);
            let end = out.last().map_or(0, |p| p.bytes.end);
            if start > end {
                out.push(gap(end, start));
            }
            out.push(Member { name: m.name.clone().unwrap_or_default(), bytes: start..start + size, words: words_of(module, m.ty) });
        }
        let end = out.last().map_or(0, |p| p.bytes.end);
        if (span as usize) > end {
            out.push(gap(end, span as usize));
        }
        out
    }

    /// Why `rust` does not mirror the WGSL `members` (of size `span`), if it does not.
    fn compare(rust: &RustStruct, wgsl: &[Member], span: usize) -> Result<(), String> {
        if rust.size != span {
            return Err(format!("{} bytes in Rust, {span} in WGSL", rust.size));
        }
        let mut r: Vec<&Member> = rust.members.iter().collect();
        r.sort_by_key(|m| m.bytes.start);
        let mut end = 0;
        for m in &r {
            if m.bytes.start != end {
                return Err(format!("bytes {end}..{} are in no listed Rust field: list every field in `rust_layout!`", m.bytes.start));
            }
            end = m.bytes.end;
        }
        if end != rust.size {
            return Err(format!("bytes {end}..{} are in no listed Rust field: list every field in `rust_layout!`", rust.size));
        }
        // Group members until both sides end at the same byte, then judge each group.
        let (mut i, mut j) = (0, 0);
        while i < r.len() && j < wgsl.len() {
            let (mut rs, mut ws) = (vec![r[i]], vec![&wgsl[j]]);
            (i, j) = (i + 1, j + 1);
            while rs.last().unwrap().bytes.end != ws.last().unwrap().bytes.end {
                if rs.last().unwrap().bytes.end < ws.last().unwrap().bytes.end {
                    rs.push(r[i]);
                    i += 1;
                } else {
                    ws.push(&wgsl[j]);
                    j += 1;
                }
            }
            judge(&rs, &ws)?;
        }
        Ok(())
    }

    fn judge(rs: &[&Member], ws: &[&Member]) -> Result<(), String> {
        let names = |ms: &[&Member]| ms.iter().map(|m| if m.name.is_empty() { "(gap)".to_string() } else { format!("`{}`", m.name) }).collect::<Vec<_>>().join(", ");
        let bytes = rs[0].bytes.start..rs.last().unwrap().bytes.end;
        let (r_pad, w_pad) = (rs.iter().all(|m| m.is_padding()), ws.iter().all(|m| m.is_padding()));
        if r_pad && w_pad {
            return Ok(());
        }
        let at = format!("bytes {bytes:?}: Rust {} against WGSL {}", names(rs), names(ws));
        if r_pad || w_pad || rs.iter().chain(ws).any(|m| m.is_padding()) {
            return Err(format!("{at}: data on one side is padding on the other"));
        }
        let split = |one: &Member, many: &[&Member]| many.iter().enumerate().all(|(k, m)| m.name == format!("{}{k}", one.name));
        let named = match (rs, ws) {
            ([r], [w]) => r.name == w.name,
            ([r], many) => split(r, many),
            (many, [w]) => split(w, many),
            _ => false,
        };
        if !named {
            return Err(format!("{at}: the names do not agree"));
        }
        let (rw, ww): (Vec<_>, Vec<_>) = (rs.iter().flat_map(|m| m.words.clone()).collect(), ws.iter().flat_map(|m| m.words.clone()).collect());
        if rw != ww {
            return Err(format!("{at}: Rust holds {rw:?}, WGSL {ww:?}"));
        }
        Ok(())
    }

    #[test]
    fn every_uniform_struct_matches_its_wgsl_mirror() {
        let mut failures = Vec::new();
        let mut modules: Vec<(String, Module)> = Vec::new();
        let all = mirrors();
        for m in all.iter().flat_map(|(_, ms)| ms) {
            if !modules.iter().any(|(s, _)| *s == m.source) {
                modules.push((m.source.clone(), parse(&m.source)));
            }
            let module = &modules.iter().find(|(s, _)| *s == m.source).unwrap().1;
            let found = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(m.wgsl));
            let Some((_, naga::Type { inner: TypeInner::Struct { members, span }, .. })) = found else {
                failures.push(format!("{} mirrors `{}`, which is no struct of its shader", m.rust.name, m.wgsl));
                continue;
            };
            if let Err(e) = compare(&m.rust, &members_of(module, members, *span), *span as usize) {
                failures.push(format!("{} against {}: {e}", m.rust.name, m.wgsl));
            }
        }
        // Every struct a module reads as a uniform (nested ones too) has its mirror, in this
        // module or another that shares its file (vertex_fog.wgsl composes raster.wgsl's).
        for (_, module) in &modules {
            let mut pending: Vec<_> = module.global_variables.iter().filter(|(_, g)| g.space == naga::AddressSpace::Uniform).map(|(_, g)| g.ty).collect();
            while let Some(ty) = pending.pop() {
                match &module.types[ty].inner {
                    TypeInner::Struct { members, .. } => {
                        let name = module.types[ty].name.as_deref().unwrap_or("?");
                        if !all.iter().flat_map(|(_, ms)| ms).any(|m| m.wgsl == name) {
                            failures.push(format!("the uniform struct `{name}` has no Rust mirror listed"));
                        }
                        pending.extend(members.iter().map(|m| m.ty));
                    }
                    TypeInner::Array { base, .. } => pending.push(*base),
                    _ => {}
                }
            }
        }
        // Every shader file that declares a uniform is in some mirror's module.
        let shaders = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shaders");
        for entry in std::fs::read_dir(shaders).expect("shaders/") {
            let path = entry.expect("a shader").path();
            let text = std::fs::read_to_string(&path).expect("a WGSL file");
            if text.contains("var<uniform>") && !modules.iter().any(|(s, _)| s.contains(&text)) {
                failures.push(format!("{} declares uniforms that no Rust struct is checked against", path.display()));
            }
        }
        // Every `Pod` struct of a gpu.rs is mirrored (or said not to be a uniform).
        let src = concat!(env!("CARGO_MANIFEST_DIR"), "/src");
        for entry in std::fs::read_dir(src).expect("src/") {
            let folder = entry.expect("a folder").path();
            // gpu.rs, or the *_gpu.rs files of a folder with several nodes.
            let Ok(files) = std::fs::read_dir(&folder) else { continue };
            let text: String = files.flatten().map(|f| f.path()).filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().ends_with("gpu.rs"))).filter_map(|p| std::fs::read_to_string(p).ok()).collect();
            let name = folder.file_name().unwrap().to_string_lossy().to_string();
            let mine = all.iter().find(|(f, _)| *f == name).map(|(_, ms)| ms.as_slice()).unwrap_or(&[]);
            for part in text.split("bytemuck::Pod").skip(1) {
                let rust = part.split("struct ").nth(1).and_then(|s| s.split(|c: char| !c.is_alphanumeric() && c != '_').next()).unwrap_or("?");
                if !mine.iter().any(|m| m.rust.name == rust) && !NOT_UNIFORMS.contains(&(name.as_str(), rust)) {
                    failures.push(format!("{name}/gpu.rs: `{rust}` is Pod but mirrors no WGSL struct listed in its uniform_mirrors()"));
                }
            }
        }
        assert!(failures.is_empty(), "{}", failures.join("\n"));
        assert!(all.iter().map(|(_, ms)| ms.len()).sum::<usize>() >= 11, "every uniform struct is listed");
    }

    /// The comparison itself, on hand-made layouts: what it must accept and what it must refuse.
    #[test]
    fn a_field_on_one_side_only_fails() {
        let wgsl = |source: &str, name: &str| {
            let module = parse(source);
            let (_, t) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).unwrap();
            let TypeInner::Struct { members, span } = &t.inner else { unreachable!() };
            (members_of(&module, members, *span), *span as usize)
        };
        #[allow(dead_code)] // never built: only its layout is read
        #[repr(C)]
        struct P {
            a: [f32; 4],
            n: u32,
            _pad: [u32; 3],
        }
        let rust = rust_layout!(P { a, n, _pad });
        let check = |src: &str| {
            let (w, span) = wgsl(src, "P");
            compare(&rust, &w, span)
        };
        assert_eq!(check("struct P { a: vec4<f32>, n: u32, _p0: u32, _p1: u32, _p2: u32 }"), Ok(()));
        // A Rust array may stand for numbered WGSL members; other names must agree.
        assert_eq!(check("struct P { a0: vec2<f32>, a1: vec2<f32>, n: u32, _p: vec3<u32> }"), Err("32 bytes in Rust, 48 in WGSL".into()));
        assert_eq!(check("struct P { a0: vec2<f32>, a1: vec2<f32>, n: u32, _p0: u32, _p1: u32, _p2: u32 }"), Ok(()));
        assert_eq!(check("struct P { b0: vec2<f32>, b1: vec2<f32>, n: u32, _p0: u32, _p1: u32, _p2: u32 }"), Err("bytes 0..16: Rust `a` against WGSL `b0`, `b1`: the names do not agree".into()));
        // An implicit gap at the end (the struct rounds to 16) lines up with Rust's padding.
        assert_eq!(check("struct P { a: vec4<f32>, n: u32 }"), Ok(()));
        assert!(check("struct P { a: vec4<f32>, n: f32 }").unwrap_err().contains("Rust holds [Some(U32)], WGSL [Some(F32)]"));
        assert!(check("struct P { a: vec4<f32>, n: u32, extra: u32 }").unwrap_err().contains("data on one side is padding on the other"));
        assert!(check("struct P { a: vec4<f32>, extra: u32, n: u32 }").unwrap_err().contains("the names do not agree"));
        assert_eq!(check("struct P { a: vec4<f32>, n: u32, _p: vec4<u32> }"), Err("32 bytes in Rust, 48 in WGSL".into()));
        // A field missing from the Rust list leaves a hole.
        let partial = rust_layout!(P { a, _pad });
        let (w, span) = wgsl("struct P { a: vec4<f32>, n: u32 }", "P");
        assert!(compare(&partial, &w, span).unwrap_err().contains("bytes 16..20 are in no listed Rust field"));
    }
}
