//! Triangle meshes in object space: the geometry both rasterisers draw and the bump and
//! environment techniques differentiate.
//!
//! Conventions shared by every shape:
//! - front faces are counter-clockwise seen from outside (right-handed), so each triangle's
//!   geometric normal points the same way as its vertex normals;
//! - texture coordinates have their origin at the top left: `v` runs *down* the image;
//! - `tangents[i].xyz` is the unit tangent along +u and `w` the handedness, so that
//!   `w · cross(n, t)` is the unit bitangent along +v. Because `v` runs down the image, an
//!   unmirrored texture on a front face has `w = −1` (the procedural shapes all do);
//! - `dpdu`, `dpdv` are ∂P/∂u and ∂P/∂v for the uv of this mesh (so they scale with the
//!   shape's size): a bump map displaces by `N' ≈ N + b_u (N × P_v) + b_v (P_u × N)`.

mod cube;
mod displace;
mod obj;
mod plane;
mod sphere;
mod torus;

pub use displace::Displacement;
pub use obj::ObjError;

use glam::{Vec2, Vec3, Vec4};

/// Indexed triangle geometry with per-vertex attributes (all vectors have one entry per
/// vertex; `indices` holds three entries per triangle).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    /// Unit outward normals.
    pub normals: Vec<Vec3>,
    /// Texture coordinates, origin top-left.
    pub uvs: Vec<Vec2>,
    /// xyz: unit tangent along +u, orthogonal to the normal; w: ±1, bitangent = w·cross(n, t).
    pub tangents: Vec<Vec4>,
    /// ∂P/∂u in object space.
    pub dpdu: Vec<Vec3>,
    /// ∂P/∂v in object space.
    pub dpdv: Vec<Vec3>,
    /// Counter-clockwise front-facing triangles.
    pub indices: Vec<u32>,
}

/// The largest segment (or subdivision) count along one direction of a procedural shape:
/// builders clamp to it and scene files that ask for more are rejected, so no input can
/// ask for an allocation that aborts.
pub const MAX_SEGMENTS: u32 = 4096;

impl Mesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The three vertex indices of each triangle.
    pub fn triangles(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        self.indices.chunks_exact(3).map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
    }

    /// Axis-aligned bounds of the positions; `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let first = *self.positions.first()?;
        Some(self.positions.iter().fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))))
    }

    /// Whether every attribute of every vertex is a finite number.
    pub fn is_finite(&self) -> bool {
        self.positions.iter().all(|v| v.is_finite())
            && self.normals.iter().all(|v| v.is_finite())
            && self.uvs.iter().all(|v| v.is_finite())
            && self.tangents.iter().all(|v| v.is_finite())
            && self.dpdu.iter().all(|v| v.is_finite())
            && self.dpdv.iter().all(|v| v.is_finite())
    }

    fn push(&mut self, s: Sample) -> u32 {
        let index = self.positions.len() as u32;
        let t = orthonormal_tangent(s.n, s.t);
        // w from the surface's own orientation; where P_v vanishes, the convention of an
        // unmirrored, v-down texture (−1).
        let w = if s.n.cross(t).dot(s.pv) > 0.0 { 1.0 } else { -1.0 };
        self.positions.push(s.p);
        self.normals.push(s.n);
        self.uvs.push(s.uv);
        self.tangents.push(t.extend(w));
        self.dpdu.push(s.pu);
        self.dpdv.push(s.pv);
        index
    }

    /// Appends an (nu × nv)-quad grid of the parametric surface `f(u, v)` over [0, 1]².
    fn push_grid(&mut self, nu: u32, nv: u32, f: impl Fn(f32, f32) -> Sample) {
        let base = self.positions.len() as u32;
        for j in 0..=nv {
            for i in 0..=nu {
                self.push(f(i as f32 / nu as f32, j as f32 / nv as f32));
            }
        }
        let at = |i: u32, j: u32| base + j * (nu + 1) + i;
        for j in 0..nv {
            for i in 0..nu {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
                push_quad(&mut self.indices, a, b, c, d);
            }
        }
    }
}

/// Emits the two triangles of the parametric quad a=(u0,v0), b=(u1,v0), c=(u0,v1), d=(u1,v1).
/// Every shape here has (P_u, P_v, N) left-handed (v runs down the image), so the outward,
/// counter-clockwise order is clockwise in (u, v): (a, d, b) and (a, c, d).
fn push_quad(indices: &mut Vec<u32>, a: u32, b: u32, c: u32, d: u32) {
    indices.extend_from_slice(&[a, d, b, a, c, d]);
}

/// One vertex of a parametric surface, analytic.
struct Sample {
    p: Vec3,
    n: Vec3,
    uv: Vec2,
    pu: Vec3,
    pv: Vec3,
    /// Direction of +u, given apart from `pu` so that it is defined where `pu` vanishes
    /// (a sphere's poles, a zero-sized shape).
    t: Vec3,
}

/// `candidate` made unit and orthogonal to `n`; any unit vector orthogonal to `n` if the
/// candidate is (nearly) parallel to it or not finite.
pub(crate) fn orthonormal_tangent(n: Vec3, candidate: Vec3) -> Vec3 {
    let n = n.try_normalize().unwrap_or(Vec3::Z);
    let along = candidate - n * n.dot(candidate);
    // Relative test, so that tiny (but valid) derivatives still count; NaN fails it.
    if along.length() > 1e-6 * candidate.length() { along.normalize() } else { n.any_orthonormal_vector() }
}

#[cfg(test)]
pub(crate) mod checks {
    //! Properties every mesh must have, shared by the shape tests.
    use super::*;

    /// Unit normals, unit tangents orthogonal to them, ±1 handedness, finite everything,
    /// indices in range, and consistent winding: each non-degenerate triangle's geometric
    /// normal agrees with its vertex normals.
    pub fn assert_well_formed(m: &Mesh) {
        let n = m.vertex_count();
        for len in [m.normals.len(), m.uvs.len(), m.tangents.len(), m.dpdu.len(), m.dpdv.len()] {
            assert_eq!(len, n);
        }
        assert!(m.is_finite());
        assert_eq!(m.indices.len() % 3, 0);
        assert!(m.indices.iter().all(|&i| (i as usize) < n));
        // Over every mesh that calls this (cube, plane, sphere, torus, the OBJ quads and
        // tetrahedron) measured at most 6.0e-8 (normal length), 1.2e-7 (tangent length: 1 ulp
        // of 1) and 8.9e-8 (tangent · normal); ×3.
        for i in 0..n {
            let (nn, t) = (m.normals[i], m.tangents[i]);
            assert!((nn.length() - 1.0).abs() < 2e-7, "normal {i} not unit: {nn}");
            assert!((t.truncate().length() - 1.0).abs() < 4e-7, "tangent {i} not unit: {t}");
            assert!(t.truncate().dot(nn).abs() < 3e-7, "tangent {i} not orthogonal to normal");
            assert!(t.w == 1.0 || t.w == -1.0);
        }
        let mut checked = 0;
        for [a, b, c] in m.triangles() {
            let (pa, pb, pc) = (m.positions[a], m.positions[b], m.positions[c]);
            let g = (pb - pa).cross(pc - pa);
            if g.length() < 1e-9 {
                continue;
            }
            let vn = m.normals[a] + m.normals[b] + m.normals[c];
            assert!(g.dot(vn) > 0.0, "triangle {a},{b},{c} winds against its normals");
            checked += 1;
        }
        assert!(checked > 0 || m.indices.is_empty());
    }

    /// Tangent along dpdu where dpdu is not zero, bitangent along dpdv (every caller's uvs
    /// are orthogonal, so the bitangent is parallel to dpdv, not merely close). The cosines
    /// are 1 up to rounding: 1 − cos measured at most 1.2e-7 (1 ulp of 1) for both, ×3.
    /// (The 1e-4 on the lengths only skips zero derivatives, such as a pole's dpdu.)
    pub fn assert_frames_follow_derivatives(m: &Mesh) {
        for i in 0..m.vertex_count() {
            let (n, t, w) = (m.normals[i], m.tangents[i].truncate(), m.tangents[i].w);
            if m.dpdu[i].length() > 1e-4 {
                assert!(1.0 - t.dot(m.dpdu[i].normalize()) < 4e-7, "tangent {i} not along dpdu");
            }
            if m.dpdv[i].length() > 1e-4 {
                let b = w * n.cross(t);
                assert!(1.0 - b.dot(m.dpdv[i].normalize()) < 4e-7, "bitangent {i} not along dpdv");
            }
        }
    }

    /// dpdu, dpdv equal central differences of the parametric surface `p(u, v)` at each
    /// vertex's uv, within `tol` (each caller's own, from what it measured: the difference's
    /// error is mostly the f32 rounding of p(u ± h), about an ulp of |p| over 2h = 2e-3).
    pub fn assert_derivatives_match(m: &Mesh, p: impl Fn(f32, f32) -> Vec3, tol: f32) {
        let h = 1e-3_f64;
        for i in 0..m.vertex_count() {
            let uv = m.uvs[i].as_dvec2();
            let pd = |u: f64, v: f64| p(u as f32, v as f32).as_dvec3();
            let du = ((pd(uv.x + h, uv.y) - pd(uv.x - h, uv.y)) / (2.0 * h)).as_vec3();
            let dv = ((pd(uv.x, uv.y + h) - pd(uv.x, uv.y - h)) / (2.0 * h)).as_vec3();
            assert!((du - m.dpdu[i]).length() < tol, "dpdu {i}: {} vs difference {du}", m.dpdu[i]);
            assert!((dv - m.dpdv[i]).length() < tol, "dpdv {i}: {} vs difference {dv}", m.dpdv[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_fallbacks_are_orthonormal() {
        for (n, c) in [
            (Vec3::Y, Vec3::Y),
            (Vec3::Y, Vec3::ZERO),
            (Vec3::Y, Vec3::NAN),
            (Vec3::ZERO, Vec3::X),
            (Vec3::new(0.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 0.0)),
        ] {
            let t = orthonormal_tangent(n, c);
            // Exact: every input here has an axis-aligned answer (components 0 and ±1), which
            // the projection and glam's any_orthonormal_vector compute without rounding.
            assert!(t.is_finite() && t.length() == 1.0, "{n} {c} -> {t}");
            let nn = n.try_normalize().unwrap_or(Vec3::Z);
            assert_eq!(t.dot(nn), 0.0);
        }
        assert_eq!(orthonormal_tangent(Vec3::Y, Vec3::new(2.0, 0.5, 0.0)), Vec3::X);
    }

    #[test]
    fn empty_mesh_has_no_bounds() {
        assert_eq!(Mesh::default().bounds(), None);
        let m = Mesh::cube(2.0);
        assert_eq!(m.bounds(), Some((Vec3::splat(-1.0), Vec3::splat(1.0))));
    }
}
