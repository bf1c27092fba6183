//! The runtime scene, and the checks that turn a description into one.

use crate::camera::Camera;
use crate::desc::{LightKindDesc, MeshDesc, NamedMap, SceneDesc, ShapeDesc, Str};
use crate::error::{Locator, SceneError, nearest};
use crate::light::Light;
use crate::material::{Material, load_color_map, load_data_map};
use crate::mesh::{Displacement, MAX_SEGMENTS, Mesh};
use mirage_core::height::Height;
use mirage_core::InputLimits;
use crate::object::{Object, Spin, Transform};
use glam::{Quat, UVec2, Vec2, Vec3, Vec4};
use mirage_core::RgbaImage;
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Everything a technique shades, validated: every index is in range, every number finite,
/// every file loaded. Names are unique within each list; order is the file's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    pub cameras: Vec<Camera>,
    pub materials: Vec<Material>,
    pub objects: Vec<Object>,
    pub lights: Vec<Light>,
    /// Environment image file, resolved against the scene's directory (checked to exist;
    /// loading it is the environment node's job, in the layout it wants).
    pub environment: Option<PathBuf>,
    /// Every file the scene names (textures, OBJ meshes, the environment), resolved: what a
    /// tool that re-runs on change must watch besides the scene file.
    pub files: BTreeSet<PathBuf>,
}

/// Reads and checks the scene file at `path`; relative paths in it resolve against its directory,
/// within the default limits.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        message: format!("cannot read scene file: {e}"),
        path: Some(path.to_path_buf()),
        line: 0,
        col: 0,
    })?;
    let dir = path.parent().unwrap_or(Path::new(""));
    parse_scene(&text, &path.display().to_string(), dir, &mirage_core::inputs::DEFAULT_INPUTS)
}

/// Parses and checks scene `text`; `name` is what errors call it (usually its path) and
/// relative paths resolve against `base_dir`; what it reads and builds stays within `limits`.
pub fn parse_scene(text: &str, name: &str, base_dir: &Path, limits: &InputLimits) -> Result<Scene, SceneError> {
    let locator = Locator { text, name };
    // Optional fields are written plainly (`texture: "a.png"`), as in graph files.
    let options = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let desc: SceneDesc = options.from_str(text).map_err(|e| {
        let message = match e.code {
            ron::Error::Message(m) => m,
            other => other.to_string(),
        };
        SceneError { message, path: locator.path(), line: e.span.start.line, col: e.span.start.col }
    })?;
    Scene::from_desc(desc, text, name, base_dir, limits)
}

impl Scene {
    /// Checks a description and loads what it names. `source_text` is the text `desc` was
    /// deserialized from (a scene file, or a bigger file that embeds the scene): errors
    /// are located in it and named `name`. Relative paths resolve against `base_dir`; what it
    /// reads and builds stays within `limits`.
    pub fn from_desc(desc: SceneDesc<'_>, source_text: &str, name: &str, base_dir: &Path, limits: &InputLimits) -> Result<Scene, SceneError> {
        Builder { at: Locator { text: source_text, name }, base_dir, limits, images: HashMap::new(), meshes: HashMap::new(), triangles: 0, files: BTreeSet::new() }.build(desc)
    }

    pub fn camera(&self, name: &str) -> Option<&Camera> {
        self.cameras.iter().find(|c| c.name == name)
    }
    pub fn camera_index(&self, name: &str) -> Option<usize> {
        self.cameras.iter().position(|c| c.name == name)
    }
    pub fn material(&self, name: &str) -> Option<&Material> {
        self.materials.iter().find(|m| m.name == name)
    }
    pub fn material_index(&self, name: &str) -> Option<usize> {
        self.materials.iter().position(|m| m.name == name)
    }
    pub fn object(&self, name: &str) -> Option<&Object> {
        self.objects.iter().find(|o| o.name == name)
    }
    pub fn object_index(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }
    /// The material an object is drawn with.
    pub fn material_of(&self, object: &Object) -> Option<&Material> {
        self.materials.get(object.material)
    }
}

struct Builder<'s> {
    at: Locator<'s>,
    base_dir: &'s Path,
    limits: &'s InputLimits,
    /// Loaded maps by (resolved path, is data), so materials naming one file share it.
    images: HashMap<(PathBuf, bool), Arc<RgbaImage>>,
    /// Built meshes by shape (procedural parameters or resolved OBJ path).
    meshes: HashMap<String, Arc<Mesh>>,
    /// Triangles of the meshes built so far, against `limits.scene_triangles`.
    triangles: u64,
    /// The files named so far, for [`Scene::files`].
    files: BTreeSet<PathBuf>,
}

/// The most bytes of OBJ text a triangle may take (a face and its share of vertices, normals
/// and texture coordinates, with room for comments): an OBJ file larger than its triangle budget
/// times this is refused before it is read.
const OBJ_BYTES_PER_TRIANGLE: u64 = 256;

/// The largest far / near ratio a camera may have.
pub const MAX_FAR_OVER_NEAR: f64 = 1e7;

/// Triangles of a procedural mesh, from its parameters (two a grid cell; counts past the per-mesh
/// cap, which is reported on its own, taken at the cap); OBJ meshes are counted once loaded.
fn procedural_triangles(shape: &ShapeDesc) -> u64 {
    let cells = |a: u32, b: u32| 2 * a.min(MAX_SEGMENTS) as u64 * b.min(MAX_SEGMENTS) as u64;
    match shape {
        ShapeDesc::Sphere(s) => cells(s.segments, s.rings),
        ShapeDesc::Plane(p) => cells(p.subdivisions.0, p.subdivisions.1),
        ShapeDesc::Cube(_) => 12,
        ShapeDesc::Torus(t) => cells(t.segments, t.sides),
        ShapeDesc::Obj(_) => 0,
    }
}

/// What a check found wrong, before it is located.
type Check = Result<(), String>;

/// A shape's `displace`, checked.
fn displacement(d: &Option<crate::desc::DisplaceDesc>) -> Result<Option<Displacement>, String> {
    use crate::desc::HeightDesc;
    let Some(d) = d else { return Ok(None) };
    let height = match d.height {
        HeightDesc::Bumps { repeat_u, repeat_v } => Height::Bumps { repeat: [repeat_u, repeat_v] },
        HeightDesc::Bricks { columns, rows, mortar, bevel } => Height::Bricks { count: [columns, rows], mortar, bevel },
        HeightDesc::Noise { repeat, octaves, seed } => Height::Noise { repeat, octaves, seed },
    };
    height.check().map_err(|e| format!("displace: {e}"))?;
    if !d.scale.is_finite() {
        return Err(format!("displace: scale must be finite, not {}", d.scale));
    }
    Ok(Some(Displacement { height, scale: d.scale }))
}

fn finite(what: &str, values: &[f32]) -> Check {
    if values.iter().all(|v| v.is_finite()) { Ok(()) } else { Err(format!("{what} is not a finite number")) }
}

fn positive(what: &str, v: f32) -> Check {
    finite(what, &[v])?;
    if v > 0.0 { Ok(()) } else { Err(format!("{what} must be greater than 0 (got {v})")) }
}

fn non_negative(what: &str, v: f32) -> Check {
    finite(what, &[v])?;
    if v >= 0.0 { Ok(()) } else { Err(format!("{what} must not be negative (got {v})")) }
}

fn unit_interval(what: &str, v: f32) -> Check {
    finite(what, &[v])?;
    if (0.0..=1.0).contains(&v) { Ok(()) } else { Err(format!("{what} must be in [0, 1] (got {v})")) }
}

fn count(what: &str, v: u32, min: u32) -> Check {
    if v < min {
        Err(format!("{what} must be at least {min} (got {v})"))
    } else if v > MAX_SEGMENTS {
        Err(format!("{what} must be at most {MAX_SEGMENTS} (got {v})"))
    } else {
        Ok(())
    }
}

/// A unit axis; zero is allowed only when the angle is zero (no rotation).
fn axis(what: &str, axis: [f32; 3], angle: f32) -> Result<Vec3, String> {
    finite(what, &axis)?;
    match Vec3::from(axis).try_normalize() {
        Some(a) => Ok(a),
        None if angle == 0.0 => Ok(Vec3::Y),
        None => Err(format!("{what} must not be zero")),
    }
}

impl<'s> Builder<'s> {
    fn offset(&self, s: &str) -> Option<usize> {
        self.at.offset_of(s)
    }

    /// Locates the result of a check at `s`, prefixing `context`.
    fn locate<T>(&self, s: &str, context: &str, r: Result<T, String>) -> Result<T, SceneError> {
        r.map_err(|m| self.at.error(self.offset(s), format!("{context}: {m}")))
    }

    fn build(mut self, desc: SceneDesc<'_>) -> Result<Scene, SceneError> {
        self.unique("camera", &desc.cameras)?;
        self.unique("material", &desc.materials)?;
        self.unique("object", &desc.objects)?;
        let mut scene = Scene::default();
        for (name, c) in &desc.cameras.0 {
            scene.cameras.push(self.camera(name, c)?);
        }
        for (name, m) in &desc.materials.0 {
            scene.materials.push(self.material(name, m)?);
        }
        // The procedural meshes' budget is checked before any is built.
        let mut shapes = std::collections::HashSet::new();
        let mut planned = 0;
        for (name, o) in &desc.objects.0 {
            if shapes.insert(format!("{:?}", o.mesh.value)) {
                planned += procedural_triangles(&o.mesh.value);
            }
            if planned > self.limits.scene_triangles {
                let m = format!("object `{}`: the scene's meshes would have {planned} triangles, more than the limit of {} (raise it with `--limit triangles=N`)", name.as_str(), self.limits.scene_triangles);
                return Err(self.at.error(self.offset(o.mesh.kind.0.as_ref()).or(self.offset(name.as_str())), m));
            }
        }
        for (name, o) in &desc.objects.0 {
            let object = self.object(name, o, &desc.materials)?;
            scene.objects.push(object);
        }
        // Mirrors name objects, so cameras reflected in one are resolved once objects are built.
        for ((name, c), camera) in desc.cameras.0.iter().zip(&mut scene.cameras) {
            if let Some(mirror) = &c.mirror {
                *camera = self.reflected(name, camera, mirror, &scene.objects)?;
            }
        }
        for l in &desc.lights {
            scene.lights.push(self.light(l)?);
        }
        if let Some(env) = &desc.environment {
            scene.environment = Some(self.existing_file(env, "environment")?);
        }
        scene.files = std::mem::take(&mut self.files);
        Ok(scene)
    }

    fn unique<T>(&self, kind: &str, map: &NamedMap<'_, T>) -> Result<(), SceneError> {
        let mut seen: HashMap<&str, &Str> = HashMap::new();
        for (name, _) in &map.0 {
            if let Some(first) = seen.insert(name.as_str(), name) {
                let first_at = self.offset(first.as_str()).map(|o| {
                    let (l, c) = crate::error::line_col(self.at.text, o);
                    format!(" (first defined at {l}:{c})")
                });
                return Err(self.at.error(
                    self.offset(name.as_str()),
                    format!("duplicate {kind} name `{}`{}", name.as_str(), first_at.unwrap_or_default()),
                ));
            }
        }
        Ok(())
    }

    fn camera(&self, name: &Str, c: &crate::desc::CameraDesc) -> Result<Camera, SceneError> {
        let context = format!("camera `{}`", name.as_str());
        let check = || -> Result<Camera, String> {
            finite("position", &c.position)?;
            finite("look_at", &c.look_at)?;
            finite("up", &c.up)?;
            finite("fov_y", &[c.fov_y])?;
            if !(c.fov_y > 0.0 && c.fov_y < 180.0) {
                return Err(format!("fov_y must be in (0, 180) degrees (got {})", c.fov_y));
            }
            positive("near", c.near)?;
            finite("far", &[c.far])?;
            if c.far <= c.near {
                return Err(format!("far ({}) must be greater than near ({})", c.far, c.near));
            }
            // f32 depth cannot tell surfaces apart beyond this ratio, and the projection's terms
            // overflow long before near = 1e-30: the backends' coverage would differ.
            let ratio = c.far as f64 / c.near as f64;
            if ratio > MAX_FAR_OVER_NEAR {
                return Err(format!("far / near = {ratio:.1e} is more than {MAX_FAR_OVER_NEAR:e}: f32 depth cannot resolve that range; raise near"));
            }
            non_negative("aperture", c.aperture)?;
            finite("shutter", &[c.shutter.0, c.shutter.1])?;
            if c.shutter.0 > c.shutter.1 {
                return Err(format!("shutter opens ({}) after it closes ({})", c.shutter.0, c.shutter.1));
            }
            let (position, look_at, up) = (Vec3::from(c.position), Vec3::from(c.look_at), Vec3::from(c.up));
            let view = look_at - position;
            if !view.is_finite() {
                return Err("position and look_at are too far apart".into());
            }
            let forward = view.try_normalize().ok_or("position and look_at are the same point: no view direction")?;
            if forward.cross(up).length() <= 1e-6 * up.length() {
                return Err("up is parallel to the view direction (or zero)".into());
            }
            let focus_distance = c.focus_distance.unwrap_or(view.length());
            positive("focus_distance", focus_distance)?;
            Ok(Camera {
                name: name.as_str().to_owned(),
                position,
                look_at,
                up,
                fov_y: c.fov_y,
                near: c.near,
                far: c.far,
                aperture: c.aperture,
                focus_distance,
                shutter: c.shutter,
                mirror: None,
            })
        };
        self.locate(name.as_str(), &context, check())
    }

    /// `camera` reflected in the plane of the object named `mirror`.
    fn reflected(&self, name: &Str, camera: &Camera, mirror: &Str, objects: &[Object]) -> Result<Camera, SceneError> {
        let context = format!("camera `{}`: mirror", name.as_str());
        let at = mirror.as_str();
        let Some(index) = objects.iter().position(|o| o.name == at) else {
            let near = nearest(at, objects.iter().map(|o| o.name.as_str()));
            let hint = if near.is_empty() { String::new() } else { format!(" (did you mean {}?)", near.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(" or ")) };
            return self.locate(at, &context, Err(format!("the scene has no object `{at}`{hint}")));
        };
        let m = self.locate(at, &context, crate::mirror::Mirror::of_object(index, &objects[index], camera.position))?;
        Ok(camera.reflected_in(m))
    }

    fn material(&mut self, name: &Str, m: &crate::desc::MaterialDesc) -> Result<Material, SceneError> {
        let context = format!("material `{}`", name.as_str());
        let check = || -> Check {
            finite("base_color", &m.base_color.0)?;
            finite("specular", &m.specular.0)?;
            if m.base_color.0.iter().chain(&m.specular.0).any(|c| *c < 0.0) {
                return Err("colours must not be negative".into());
            }
            unit_interval("base_color alpha", m.base_color.0[3])?;
            non_negative("shininess", m.shininess)?;
            non_negative("height_scale", m.height_scale)?;
            unit_interval("reflectivity", m.reflectivity)?;
            unit_interval("opacity", m.opacity)
        };
        self.locate(name.as_str(), &context, check())?;
        let mut map = |path: &Option<Str>, what: &str, data: bool| -> Result<Option<Arc<RgbaImage>>, SceneError> {
            path.as_ref().map(|p| self.image(p, &format!("{context}: {what}"), data)).transpose()
        };
        Ok(Material {
            name: name.as_str().to_owned(),
            base_color: Vec4::from(m.base_color.0),
            specular: Vec3::from(m.specular.0),
            shininess: m.shininess,
            texture: map(&m.texture, "texture", false)?,
            normal_map: map(&m.normal_map, "normal_map", true)?,
            height_map: map(&m.height_map, "height_map", true)?,
            height_scale: m.height_scale,
            reflectivity: m.reflectivity,
            opacity: m.opacity,
            double_sided: m.double_sided,
        })
    }

    fn object(
        &mut self,
        name: &Str,
        o: &crate::desc::ObjectDesc,
        materials: &NamedMap<'_, crate::desc::MaterialDesc>,
    ) -> Result<Object, SceneError> {
        let context = format!("object `{}`", name.as_str());
        let material = materials.0.iter().position(|(n, _)| n == &o.material).ok_or_else(|| {
            let near = nearest(o.material.as_str(), materials.0.iter().map(|(n, _)| n.as_str()));
            let hint = match near.as_slice() {
                [] => " (the scene defines no materials)".to_owned(),
                names => format!(" (did you mean {}?)", names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(" or ")),
            };
            // Point at the material name; at the object if the string had escapes.
            let at = self.offset(o.material.as_str()).or(self.offset(name.as_str()));
            self.at.error(at, format!("{context}: unknown material `{}`{hint}", o.material.as_str()))
        })?;
        let check = || -> Result<(Transform, Vec3, Spin), String> {
            finite("translate", &o.translate)?;
            finite("rotate.degrees", &[o.rotate.degrees])?;
            let rotate_axis = axis("rotate.axis", o.rotate.axis, o.rotate.degrees)?;
            finite("scale", &o.scale)?;
            if o.scale.iter().any(|s| *s <= 0.0) {
                return Err(format!("scale must be greater than 0 on every axis (got {:?})", o.scale));
            }
            finite("velocity", &o.velocity)?;
            finite("spin.degrees_per_second", &[o.spin.degrees_per_second])?;
            let spin_axis = axis("spin.axis", o.spin.axis, o.spin.degrees_per_second)?;
            let transform = Transform {
                translation: o.translate.into(),
                rotation: Quat::from_axis_angle(rotate_axis, o.rotate.degrees.to_radians()),
                scale: o.scale.into(),
            };
            Ok((transform, Vec3::from(o.velocity), Spin { axis: spin_axis, degrees_per_second: o.spin.degrees_per_second }))
        };
        let (transform, velocity, spin) = self.locate(name.as_str(), &context, check())?;
        let mesh = self.mesh(name, &o.mesh, &context)?;
        Ok(Object { name: name.as_str().to_owned(), mesh, material, transform, velocity, spin })
    }

    fn mesh(&mut self, object: &Str, mesh: &MeshDesc, context: &str) -> Result<Arc<Mesh>, SceneError> {
        let kind = mesh.kind.0.as_ref();
        // Parameter errors point at the mesh kind (`Sphere`), or the object if unlocatable.
        let at = if self.offset(kind).is_some() { kind } else { object.as_str() };
        let context = format!("{context}: {kind}");
        let check = || -> Check {
            match &mesh.value {
                ShapeDesc::Sphere(s) => {
                    positive("radius", s.radius)?;
                    count("segments", s.segments, 3)?;
                    count("rings", s.rings, 2)?;
                    displacement(&s.displace).map(drop)
                }
                ShapeDesc::Plane(p) => {
                    positive("size.0", p.size.0)?;
                    positive("size.1", p.size.1)?;
                    count("subdivisions.0", p.subdivisions.0, 1)?;
                    count("subdivisions.1", p.subdivisions.1, 1)?;
                    displacement(&p.displace).map(drop)
                }
                ShapeDesc::Cube(c) => positive("size", c.size),
                ShapeDesc::Torus(t) => {
                    positive("major", t.major)?;
                    positive("minor", t.minor)?;
                    count("segments", t.segments, 3)?;
                    count("sides", t.sides, 3)
                }
                ShapeDesc::Obj(_) => Ok(()),
            }
        };
        self.locate(at, &context, check())?;
        if let ShapeDesc::Obj(obj) = &mesh.value {
            let path = self.existing_file(&obj.path, &context)?;
            let key = format!("obj:{}", path.display());
            if let Some(m) = self.meshes.get(&key) {
                return Ok(m.clone());
            }
            // Its triangles are counted once it is loaded; its size is bounded before it is read,
            // by what the triangles left in the budget could take.
            let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
            let allowed = OBJ_BYTES_PER_TRIANGLE.saturating_mul(self.limits.scene_triangles.saturating_sub(self.triangles));
            if bytes > allowed {
                let m = format!(
                    "{context}: the OBJ file `{}` has {bytes} bytes, more than the {allowed} that the triangles left in the budget allow ({OBJ_BYTES_PER_TRIANGLE} a triangle; raise it with `--limit triangles=N`)",
                    path.display()
                );
                return Err(self.at.error(self.offset(obj.path.as_str()), m));
            }
            let loaded = Mesh::load_obj(&path).map_err(|e| {
                self.at.error(self.offset(obj.path.as_str()), format!("{context}: cannot load OBJ `{}`: {e}", path.display()))
            })?;
            self.count_triangles(at, &context, loaded.triangle_count() as u64)?;
            let m = Arc::new(loaded);
            self.meshes.insert(key, m.clone());
            return Ok(m);
        }
        let key = format!("{:?}", mesh.value);
        if !self.meshes.contains_key(&key) {
            self.count_triangles(at, &context, procedural_triangles(&mesh.value))?;
        }
        let built = self.meshes.entry(key).or_insert_with(|| {
            Arc::new(match &mesh.value {
                // Checked above: displacement() succeeds.
                ShapeDesc::Sphere(s) => Mesh::sphere_displaced(s.radius, s.segments, s.rings, displacement(&s.displace).ok().flatten().as_ref()),
                ShapeDesc::Plane(p) => {
                    Mesh::plane_displaced(Vec2::new(p.size.0, p.size.1), UVec2::new(p.subdivisions.0, p.subdivisions.1), displacement(&p.displace).ok().flatten().as_ref())
                }
                ShapeDesc::Cube(c) => Mesh::cube(c.size),
                ShapeDesc::Torus(t) => Mesh::torus(t.major, t.minor, t.segments, t.sides),
                ShapeDesc::Obj(_) => Mesh::default(),
            })
        });
        Ok(built.clone())
    }

    fn count_triangles(&mut self, at: &str, context: &str, triangles: u64) -> Result<(), SceneError> {
        self.triangles += triangles;
        if self.triangles > self.limits.scene_triangles {
            let m = format!("{context}: the scene's meshes would have {} triangles, more than the limit of {} (raise it with `--limit triangles=N`)", self.triangles, self.limits.scene_triangles);
            return Err(self.at.error(self.offset(at), m));
        }
        Ok(())
    }

    fn light(&self, l: &crate::desc::LightDesc) -> Result<Light, SceneError> {
        let kind = l.kind.0.as_ref();
        let check = || -> Result<Light, String> {
            let colour = |c: [f32; 3]| -> Result<Vec3, String> {
                finite("color", &c)?;
                if c.iter().any(|v| *v < 0.0) { Err("color must not be negative".into()) } else { Ok(c.into()) }
            };
            Ok(match &l.value {
                LightKindDesc::Directional(d) => {
                    finite("direction", &d.direction)?;
                    let direction = Vec3::from(d.direction).try_normalize().ok_or("direction must not be zero")?;
                    non_negative("intensity", d.intensity)?;
                    Light::Directional { direction, color: colour(d.color.0)?, intensity: d.intensity }
                }
                LightKindDesc::Point(p) => {
                    finite("position", &p.position)?;
                    finite("velocity", &p.velocity)?;
                    non_negative("intensity", p.intensity)?;
                    Light::Point { position: p.position.into(), velocity: p.velocity.into(), color: colour(p.color.0)?, intensity: p.intensity }
                }
                LightKindDesc::Ambient(a) => {
                    non_negative("intensity", a.intensity)?;
                    Light::Ambient { color: colour(a.color.0)?, intensity: a.intensity }
                }
            })
        };
        self.locate(kind, &format!("{kind} light"), check())
    }

    /// The resolved path of a file the scene names, which must exist.
    fn existing_file(&mut self, path: &Str, context: &str) -> Result<PathBuf, SceneError> {
        let resolved = self.base_dir.join(path.as_str());
        match self.limits.read.problem(&resolved) {
            None => {
                self.files.insert(resolved.clone());
                Ok(resolved)
            }
            Some(why) => Err(self.at.error(self.offset(path.as_str()), format!("{context}: file `{}` {why}", resolved.display()))),
        }
    }

    fn image(&mut self, path: &Str, context: &str, data: bool) -> Result<Arc<RgbaImage>, SceneError> {
        let resolved = self.existing_file(path, context)?;
        let key = (resolved.clone(), data);
        if let Some(img) = self.images.get(&key) {
            return Ok(img.clone());
        }
        let max = self.limits.image_pixels;
        let loaded = if data { load_data_map(&resolved, max) } else { load_color_map(&resolved, max) };
        let img = Arc::new(loaded.map_err(|e| self.at.error(self.offset(path.as_str()), format!("{context}: {e}")))?);
        self.images.insert(key, img.clone());
        Ok(img)
    }
}
