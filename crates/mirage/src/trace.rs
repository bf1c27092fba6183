//! A ray tracer for the scene's own triangles: the ground truth of what environment mapping
//! assumes away. It shades as `Shade(model: Unlit)` followed by `EnvReflect` does, a surface of
//! albedo a and reflectivity ρ showing `(1 − ρ)·a + ρ·L(r)`, but L(r) is traced: the reflected
//! ray meets the scene's triangles (nearby objects, in their true places: parallax), and on
//! those it is reflected again (inter-reflection), up to a number of bounces, after which (or
//! when it escapes) it takes the environment's exact value. With no bounce it is environment
//! mapping itself, with the exact environment instead of a map.
//!
//! Triangles are the meshes the rasterisers draw (f64, both sides), normals their vertex
//! normals interpolated as the raster interpolates them, so the only difference from mirage's
//! picture that is not the assumption is the map's resolution and the pixel sampling.

use glam::{DMat3, DMat4, DVec3};
use mirage_core::envmap::Procedural;
use mirage_scene::{Camera, Scene};

/// One triangle in world space.
struct Triangle {
    p: [DVec3; 3],
    n: [DVec3; 3],
    /// Index into `Scene::objects`.
    object: usize,
}

/// The scene's triangles at time 0 (by object, each object's bounding sphere first), their
/// materials and the environment.
pub struct Tracer {
    triangles: Vec<Triangle>,
    /// Per object: its triangles' range and bounding sphere (centre, radius).
    objects: Vec<(std::ops::Range<usize>, DVec3, f64)>,
    /// Per object: premultiplied albedo (rgb) and reflectivity.
    materials: Vec<(DVec3, f64)>,
    env: Procedural,
}

/// Where a ray meets the scene.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f64,
    pub point: DVec3,
    /// Unit shading normal, turned towards the ray's origin.
    pub normal: DVec3,
    pub object: usize,
}

impl Tracer {
    pub fn new(scene: &Scene, env: Procedural) -> Self {
        let mut triangles = Vec::new();
        let mut materials = Vec::new();
        let mut objects = Vec::new();
        for (i, o) in scene.objects.iter().enumerate() {
            let world: DMat4 = o.world_matrix(0.0).as_dmat4();
            let normal: DMat3 = o.normal_matrix(0.0).as_dmat3();
            let p: Vec<DVec3> = o.mesh.positions.iter().map(|v| world.transform_point3(v.as_dvec3())).collect();
            let n: Vec<DVec3> = o.mesh.normals.iter().map(|v| (normal * v.as_dvec3()).normalize_or_zero()).collect();
            let centre = p.iter().copied().sum::<DVec3>() / p.len().max(1) as f64;
            let radius = p.iter().map(|q| (*q - centre).length()).fold(0.0, f64::max) * (1.0 + 1e-9);
            let start = triangles.len();
            for t in o.mesh.indices.chunks_exact(3) {
                let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
                triangles.push(Triangle { p: [p[a], p[b], p[c]], n: [n[a], n[b], n[c]], object: i });
            }
            objects.push((start..triangles.len(), centre, radius));
            let m = scene.material_of(o);
            let albedo = m.map_or(DVec3::ZERO, |m| m.base_color.truncate().as_dvec3() * f64::from(m.base_color.w * m.opacity));
            materials.push((albedo, m.map_or(0.0, |m| f64::from(m.reflectivity))));
        }
        Tracer { triangles, objects, materials, env }
    }

    /// The nearest triangle along the ray from `p` along unit `d`, beyond a small epsilon
    /// (Möller–Trumbore, both sides).
    pub fn nearest(&self, p: DVec3, d: DVec3) -> Option<Hit> {
        let mut best: Option<(f64, usize, f64, f64)> = None;
        // Only the objects whose bounding sphere the ray meets.
        let near = self.objects.iter().filter(|(_, c, r)| {
            let oc = p - *c;
            let b = oc.dot(d);
            let q = oc.length_squared() - r * r;
            q <= 0.0 || (b <= 0.0 && b * b >= q)
        });
        for k in near.flat_map(|(range, ..)| range.clone()) {
            let tri = &self.triangles[k];
            let [a, b, c] = tri.p;
            let (e1, e2) = (b - a, c - a);
            let q = d.cross(e2);
            let det = e1.dot(q);
            if det.abs() < 1e-14 {
                continue;
            }
            let s = p - a;
            let u = s.dot(q) / det;
            let r = s.cross(e1);
            let v = d.dot(r) / det;
            let t = e2.dot(r) / det;
            if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 1e-7 && best.is_none_or(|(bt, ..)| t < bt) {
                best = Some((t, k, u, v));
            }
        }
        best.map(|(t, k, u, v)| {
            let tri = &self.triangles[k];
            let n = (tri.n[0] * (1.0 - u - v) + tri.n[1] * u + tri.n[2] * v).normalize_or_zero();
            Hit { t, point: p + d * t, normal: if n.dot(d) > 0.0 { -n } else { n }, object: tri.object }
        })
    }

    /// What the ray from `p` along unit `d` sees with 0, 1, … `max_bounces` reflections traced
    /// (element b: b bounces; with none, each surface's reflection is the environment along r:
    /// environment mapping), or `None` where it meets nothing. A mirror ray has one path, so
    /// the path is followed once and each truncation evaluated along it.
    pub fn radiances(&self, p: DVec3, d: DVec3, max_bounces: u32) -> Option<Vec<DVec3>> {
        // The path: each surface met (albedo, ρ, the reflected direction), and where the last
        // reflected ray escapes (None: it was not followed further).
        let mut path: Vec<(DVec3, f64, DVec3)> = Vec::new();
        let (mut from, mut dir) = (p, d);
        let mut hit = self.nearest(from, dir)?;
        loop {
            let (albedo, rho) = self.materials[hit.object];
            let n = hit.normal;
            let r = (dir - 2.0 * n.dot(dir) * n).normalize();
            path.push((albedo, rho, r));
            if rho == 0.0 || path.len() > max_bounces as usize {
                break;
            }
            (from, dir) = (hit.point, r);
            match self.nearest(from, dir) {
                Some(next) => hit = next,
                None => break,
            }
        }
        // With b bounces: the first b + 1 surfaces, each (1 − ρ)·a + ρ·L, L the next surface's
        // value, or the environment along r for the last (the ray escaped, or b is spent).
        let with = |b: u32| {
            let end = path.len().min(b as usize + 1);
            path[..end].iter().rev().enumerate().fold(DVec3::ZERO, |beyond, (i, &(albedo, rho, r))| {
                let l = if i == 0 { self.env.radiance(r) } else { beyond };
                if rho == 0.0 { albedo } else { albedo * (1.0 - rho) + l * rho }
            })
        };
        Some((0..=max_bounces).map(with).collect())
    }

    /// The pictures through `camera` at `size` with 0 … `max_bounces` reflections traced
    /// ([`Tracer::radiances`] at each pixel centre's ray); `None` where the ray meets nothing.
    pub fn pictures(&self, camera: &Camera, size: (u32, u32), max_bounces: u32) -> Vec<Option<Vec<DVec3>>> {
        let eye = camera.position.as_dvec3();
        (0..size.0 * size.1).map(|i| self.radiances(eye, camera_ray(camera, size, i % size.0, i / size.0), max_bounces)).collect()
    }
}

/// The unit ray of the pinhole `camera` through the centre of pixel (x, y) of an image of
/// `size` (y down), in f64.
pub fn camera_ray(camera: &Camera, size: (u32, u32), x: u32, y: u32) -> DVec3 {
    let b = camera.basis();
    let tan = (f64::from(camera.fov_y).to_radians() * 0.5).tan();
    let aspect = f64::from(size.0) / f64::from(size.1);
    let ndc_x = 2.0 * (f64::from(x) + 0.5) / f64::from(size.0) - 1.0;
    let ndc_y = 1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(size.1);
    (b.forward.as_dvec3() + b.right.as_dvec3() * (ndc_x * tan * aspect) + b.up.as_dvec3() * (ndc_y * tan)).normalize()
}
