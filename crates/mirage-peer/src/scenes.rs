//! The classic scenes: their list, and the geometry, cameras and jitter the hand-written
//! programs share. mirage renders each from its graph file; OpenGL (gl/peer_gl.c) and the wgpu
//! baseline (baseline.rs) set up the same scene by hand.
//!
//! Adding a scene: a graph under graphs/peer/, an entry in [`SCENES`], a case in peer_gl.c's
//! `scenes[]` (same name), and a baseline builder in baseline.rs.

use crate::baseline::{self, Build};
use glam::{Mat4, Vec2, Vec3};

/// One row of the table.
pub struct Scene {
    /// The name peer_gl takes and the images are written under.
    pub name: &'static str,
    /// Its label in the table.
    pub title: &'static str,
    /// The mirage graph, relative to the workspace root.
    pub graph: &'static str,
    /// The hand-written wgpu program for this scene, at (width, height); the issue asks for one
    /// for scenes (a) and (c) only.
    pub baseline: Option<Build>,
    /// An image file (relative to the workspace root) the OpenGL program takes as its texture.
    pub texture: Option<&'static str>,
}

pub const SCENES: &[Scene] = &[
    Scene { name: "fog_floor", title: "(a) fog: exp2 floor", graph: "graphs/peer/fog_floor.ron", baseline: Some(baseline::fog_floor), texture: None },
    Scene {
        name: "sphere_map",
        title: "(b) sphere map: GL_SPHERE_MAP texgen",
        graph: "graphs/peer/sphere_map.ron",
        baseline: None,
        texture: Some("graphs/assets/venice_sphere_256.png"),
    },
    Scene { name: "accum_sphere", title: "(c) accumulation: 16 subframes", graph: "graphs/peer/accum_sphere.ron", baseline: Some(baseline::accum_sphere), texture: None },
    Scene { name: "glass_panes", title: "(d) blending: 8 panes back to front", graph: "graphs/peer/glass_panes.ron", baseline: None, texture: None },
];

/// Scene (a): the floor quad at y = −1, x ∈ [−60, 60], z ∈ [−50.5, −0.5] (two triangles).
pub mod fog_floor {
    pub const CORNERS: [[f32; 3]; 4] = [[-60.0, -1.0, -50.5], [60.0, -1.0, -50.5], [60.0, -1.0, -0.5], [-60.0, -1.0, -0.5]];
    pub const INDICES: [u32; 6] = [0, 3, 2, 0, 2, 1];
    pub const COLOR: [f32; 3] = [0.8, 0.2, 0.1];
    pub const DENSITY: f32 = 0.1;
    pub const FOV_Y: f32 = 60.0;
    pub const NEAR: f32 = 0.5;
    pub const FAR: f32 = 60.0;
}

/// Scene (c): a white unit sphere at (0, 0, −3), 16 subframes of 4 × 4 grid jitter.
pub mod accum_sphere {
    pub const SEGMENTS: u32 = 64;
    pub const RINGS: u32 = 32;
    pub const CENTRE: [f32; 3] = [0.0, 0.0, -3.0];
    pub const GRID: usize = 4;
    pub const FOV_Y: f32 = 45.0;
    pub const NEAR: f32 = 0.1;
    pub const FAR: f32 = 10.0;
}

/// The camera both scenes use, at the origin looking down −z: eye space is world space, and
/// this is the projection to wgpu's clip space (depth in [0, 1]), as mirage's camera makes it.
pub fn projection(fov_y_deg: f32, size: (u32, u32), near: f32, far: f32) -> Mat4 {
    Mat4::perspective_rh(fov_y_deg.to_radians(), size.0 as f32 / size.1 as f32, near, far)
}

/// The projection shifted by `pixels` (x right, y up, as OpenGL's window): the red book's
/// accPerspective moves the frustum window so the image moves by that many pixels at every
/// depth, which is a translation of NDC by (2·dx / width, 2·dy / height).
pub fn jittered(projection: Mat4, size: (u32, u32), pixels: Vec2) -> Mat4 {
    let ndc = Vec2::new(2.0 * pixels.x / size.0 as f32, 2.0 * pixels.y / size.1 as f32);
    Mat4::from_translation(ndc.extend(0.0)) * projection
}

/// Cell centres of a k × k grid as pixel offsets, ((i + 0.5)/k − 0.5, (j + 0.5)/k − 0.5), row by
/// row: the 16 subframes of the classic 4 × 4 accPerspective loop.
pub fn grid_offsets(k: usize) -> Vec<Vec2> {
    (0..k).flat_map(|j| (0..k).map(move |i| Vec2::new((i as f32 + 0.5) / k as f32 - 0.5, (j as f32 + 0.5) / k as f32 - 0.5))).collect()
}

/// mirage's `Sphere(radius: 1, segments, rings)` (crates/mirage-scene/src/mesh/sphere.rs):
/// positions and triangle indices, same order. One vertex per segment at each pole with u at the
/// segment's middle, rings 1..r−1 of s + 1 vertices (the seam duplicated), pole fans, and each
/// quad (a, b, c, d) split into (a, d, b), (a, c, d). peer_gl.c builds the same in C.
pub fn sphere(segments: u32, rings: u32) -> (Vec<[f32; 3]>, Vec<u32>) {
    use std::f32::consts::{PI, TAU};
    let (s, r) = (segments.max(3), rings.max(2));
    let point = |u: f32, v: f32| {
        let (sp, cp) = (TAU * u).sin_cos();
        let (st, ct) = (PI * v).sin_cos();
        [-cp * st, ct, sp * st]
    };
    let mut positions = Vec::with_capacity((2 * s + (r - 1) * (s + 1)) as usize);
    positions.extend((0..s).map(|i| point((i as f32 + 0.5) / s as f32, 0.0)));
    for j in 1..r {
        positions.extend((0..=s).map(|i| point(i as f32 / s as f32, j as f32 / r as f32)));
    }
    positions.extend((0..s).map(|i| point((i as f32 + 0.5) / s as f32, 1.0)));
    let at = |i: u32, j: u32| match j {
        0 => i,
        j if j == r => s + (r - 1) * (s + 1) + i,
        j => s + (j - 1) * (s + 1) + i,
    };
    let mut indices = Vec::with_capacity(6 * (s * r) as usize);
    for j in 0..r {
        for i in 0..s {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            match j {
                0 => indices.extend_from_slice(&[a, c, d]),
                j if j == r - 1 => indices.extend_from_slice(&[a, c, b]),
                _ => indices.extend_from_slice(&[a, d, b, a, c, d]),
            }
        }
    }
    (positions, indices)
}

/// The sphere moved to its place in the scene.
pub fn placed_sphere() -> (Vec<[f32; 3]>, Vec<u32>) {
    let (mut p, i) = sphere(accum_sphere::SEGMENTS, accum_sphere::RINGS);
    let c = Vec3::from(accum_sphere::CENTRE);
    for v in &mut p {
        *v = (Vec3::from(*v) + c).to_array();
    }
    (p, i)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_is_mirages_tessellation() {
        for (s, r) in [(64, 32), (8, 4), (3, 2), (5, 3)] {
            let mesh = mirage_scene::Mesh::sphere(1.0, s, r);
            let (positions, indices) = sphere(s, r);
            // The same f32 operations on the same values: exactly equal.
            assert_eq!(positions, mesh.positions.iter().map(|p| p.to_array()).collect::<Vec<_>>(), "{s} × {r}");
            assert_eq!(indices, mesh.indices, "{s} × {r}");
        }
    }

    #[test]
    fn grid_offsets_are_mirages_grid_cell_centres() {
        // mirage's Accumulate takes pattern points in [0, 1)² and jitters by (p − ½) pixels.
        let mirage: Vec<Vec2> = mirage::core::jitter::Pattern::Grid.points(16).iter().map(|p| Vec2::new(p[0] - 0.5, p[1] - 0.5)).collect();
        assert_eq!(grid_offsets(4), mirage);
        let o = grid_offsets(4);
        assert_eq!(o[0], Vec2::new(-0.375, -0.375));
        assert_eq!(o[15], Vec2::new(0.375, 0.375));
        // Centred: the mean offset is zero.
        assert_eq!(o.iter().sum::<Vec2>(), Vec2::ZERO);
    }

    #[test]
    fn jitter_moves_every_depth_by_the_same_pixels() {
        let size = (1920, 1080);
        let p = projection(45.0, size, 0.1, 10.0);
        let j = jittered(p, size, Vec2::new(0.25, -0.5));
        for z in [-0.2f32, -3.0, -9.0] {
            let a = p.project_point3(Vec3::new(0.3, 0.1, z));
            let b = j.project_point3(Vec3::new(0.3, 0.1, z));
            // Pixels: NDC × size / 2. Measured ≤ 1.2e-4 px (f32 NDC near ±1 at 1920 px), ×4.
            assert!(((b.x - a.x) * 960.0 - 0.25).abs() < 5e-4, "{z}");
            assert!(((b.y - a.y) * 540.0 + 0.5).abs() < 5e-4, "{z}");
            assert_eq!(a.z, b.z);
        }
    }

    #[test]
    fn scene_names_are_unique_and_graphs_exist() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for (i, s) in SCENES.iter().enumerate() {
            assert!(SCENES[..i].iter().all(|t| t.name != s.name), "{}", s.name);
            assert!(root.join(s.graph).is_file(), "{}", s.graph);
        }
        // peer_gl.c knows every scene by name.
        let c = std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("gl/peer_gl.c")).unwrap();
        for s in SCENES {
            assert!(c.contains(&format!("{{\"{}\",", s.name)), "peer_gl.c has no scene {}", s.name);
        }
        // A texture is the 256² image peer_gl.c reads (its MAP_SIZE).
        for file in SCENES.iter().filter_map(|s| s.texture) {
            let image = mirage::core::io::load_image(&root.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
            assert_eq!((image.width(), image.height()), (256, 256), "{file}");
            assert!(c.contains("#define MAP_SIZE 256"));
        }
    }
}
