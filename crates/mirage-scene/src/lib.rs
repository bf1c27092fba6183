//! The scene model every technique shades: cameras, procedural and OBJ meshes, materials,
//! lights and simple animation (velocity, spin) for motion blur. No scene graph, no asset
//! pipeline: a scene is a few named lists, read from a RON file.
//!
//! Conventions: world space is right-handed with +Y up; eye space looks down −Z; clip space
//! is wgpu's (z in [0, 1]); texture coordinates have their origin at the top left (v = 0 is
//! the top row of an image); colours are linear RGB(A).
//!
//! ```
//! # use std::path::Path;
//! let scene = mirage_scene::parse_scene(
//!     r#"Scene(
//!         cameras: { "main": (position: (0, 1, 4), look_at: (0, 0.5, 0)) },
//!         materials: { "red": (base_color: (0.8, 0.1, 0.1)) },
//!         objects: { "ball": (mesh: Sphere(radius: 1), material: "red") },
//!         lights: [ Point(position: (0, 3, 0), intensity: 10.0) ],
//!     )"#,
//!     "inline.ron",
//!     Path::new("."),
//!     &mirage_core::InputLimits::default(),
//! ).unwrap();
//! let camera = scene.camera("main").unwrap();
//! let clip_from_world = camera.clip_from_world(16.0 / 9.0, glam::Vec2::ZERO, glam::Vec2::ZERO);
//! let ball = scene.object("ball").unwrap();
//! let _mvp = clip_from_world * ball.world_matrix(0.0);
//! assert_eq!(scene.material_of(ball).unwrap().name, "red");
//! ```

pub mod camera;
pub mod desc;
pub mod error;
pub mod light;
pub mod material;
pub mod mesh;
pub mod mirror;
pub mod object;
pub mod scene;

pub use camera::{Camera, CameraBasis};
pub use desc::SceneDesc;
pub use error::SceneError;
pub use light::Light;
pub use material::Material;
pub use mesh::{MAX_SEGMENTS, Mesh, ObjError};
pub use mirror::Mirror;
pub use object::{Object, Spin, Transform};
pub use scene::{Scene, load_scene, parse_scene};
