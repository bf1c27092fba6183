//! The glass scenes of the blending measurements: translucent panes over a lit wall, drawn by
//! `TransparentPass` with any `order`, and measured against its `Exact` per-pixel sorted
//! reference (CPU). The blending charts and tests share them.

const COLORS: [[f64; 3]; 6] = [[0.9, 0.15, 0.1], [0.1, 0.8, 0.2], [0.15, 0.25, 0.95], [0.95, 0.8, 0.1], [0.8, 0.2, 0.85], [0.1, 0.8, 0.85]];

/// The size of the glass pictures.
pub const SIZE: (u32, u32) = (128, 96);

/// A graph of the glass `objects` (their `materials`) in front of the wall at depth `wall`.
fn graph(materials: &str, objects: &str, wall: f64, order: &str, format: &str) -> String {
    let far = (wall + 10.0).max(50.0);
    format!(
        r#"Graph(
    size: ({}, {}),
    scene: Scene(
        cameras: {{ "main": (position: (0.3, 0.4, 2.2), look_at: (0, 0, -1.5), fov_y: 50, near: 0.05, far: {far}) }},
        materials: {{ {materials} "wall": (base_color: (0.3, 0.29, 0.27)) }},
        objects: {{ {objects} "wall": (mesh: Plane(size: ({w}, {w})), material: "wall", translate: (0, 0, {}), rotate: (axis: (1, 0, 0), degrees: 90)) }},
        lights: [Directional(direction: (-0.3, -0.4, -1), intensity: 1), Ambient(color: (1, 1, 1), intensity: 0.25)],
    ),
    nodes: {{
        "opaque": Raster,
        "lit":    Shade(gbuffer: "opaque", model: Lambert),
        "glass":  TransparentPass(color: "lit", depth: "opaque.depth", order: {order}, model: Lambert, format: {format}),
    }},
    outputs: {{ "glass": "glass" }},
)"#,
        SIZE.0,
        SIZE.1,
        -wall,
        w = 2.0 * (wall + 2.2),
    )
}

/// `n` panes of `opacity` stacked one behind another (`spacing` apart from 0.5 in front of the
/// camera's target, each a little offset and as large as its distance makes it look the same),
/// all covering the middle of the view: a depth complexity of `n` there.
pub fn stack(n: u32, opacity: f64, spacing: f64, order: &str, format: &str) -> String {
    let (mut materials, mut objects) = (String::new(), String::new());
    for k in 0..n {
        let c = COLORS[k as usize % COLORS.len()];
        materials += &format!(r#""m{k}": (base_color: ({}, {}, {}), opacity: {opacity}, double_sided: true), "#, c[0], c[1], c[2]);
        let z = -0.5 - spacing * k as f64;
        // Seen from z = 2.2: scaled by the distance, each pane covers the same part of the view.
        let s = (2.2 - z) / 2.7;
        let (x, y) = ((0.08 * (k % 3) as f64 - 0.08) * s, (0.06 * (k % 2) as f64 - 0.03) * s);
        objects += &format!(r#""p{k}": (mesh: Plane(size: ({}, {})), material: "m{k}", translate: ({x}, {y}, {z}), rotate: (axis: (1, 0, 0), degrees: 90)), "#, 1.6 * s, 1.2 * s);
    }
    graph(&materials, &objects, 3.5 + spacing * n as f64, order, format)
}

/// Panes that cut through each other (no order of whole objects is right for every pixel) and a
/// double-sided ball among them (it overlaps itself): what per-object sorting cannot get right.
pub fn tangle(order: &str, format: &str) -> String {
    let mut materials = String::new();
    for (k, c) in COLORS.iter().enumerate() {
        materials += &format!(r#""m{k}": (base_color: ({}, {}, {}), opacity: {}, double_sided: true), "#, c[0], c[1], c[2], 0.3 + 0.1 * k as f64);
    }
    let pane = |k: usize, x: f64, z: f64, axis: &str, degrees: f64| format!(r#""p{k}": (mesh: Plane(size: (1.4, 1.1)), material: "m{k}", translate: ({x}, 0, {z}), rotate: (axis: {axis}, degrees: {degrees})), "#);
    let objects = [
        pane(0, -0.45, -1.2, "(1, 0.3, 0)", 75.0),
        pane(1, 0.0, -1.4, "(1, -0.4, 0)", 105.0),
        pane(2, 0.4, -1.3, "(1, 0, 0.3)", 60.0),
        pane(3, 0.1, -2.0, "(1, 0, 0)", 90.0),
        pane(4, -0.2, -1.7, "(0.8, 0.6, 0)", 80.0),
        r#""ball": (mesh: Sphere(radius: 0.35, segments: 48, rings: 24), material: "m5", translate: (0.05, 0.05, -1.45)), "#.to_string(),
    ]
    .concat();
    graph(&materials, &objects, 4.0, order, format)
}
