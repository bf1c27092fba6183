//! Light sources, in world space.

use glam::Vec3;

/// A validated light (finite values, non-negative intensities, unit directions).
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Light from infinitely far away; `direction` is the unit direction it travels
    /// (from the light into the scene), so the direction towards the light is −direction.
    Directional { direction: Vec3, color: Vec3, intensity: f32 },
    /// Light from a point; irradiance at distance d is color · intensity / d². At time t it is
    /// at `position + velocity · t` (see [`Light::at`]).
    Point { position: Vec3, velocity: Vec3, color: Vec3, intensity: f32 },
    /// Constant light from all directions.
    Ambient { color: Vec3, intensity: f32 },
}

impl Light {
    /// Colour times intensity.
    pub fn radiance(&self) -> Vec3 {
        match self {
            Light::Directional { color, intensity, .. } | Light::Point { color, intensity, .. } | Light::Ambient { color, intensity } => {
                *color * *intensity
            }
        }
    }

    /// The light at `time` (seconds): a moving point light moved by its velocity.
    pub fn at(&self, time: f32) -> Light {
        match self {
            Light::Point { position, velocity, color, intensity } if *velocity != Vec3::ZERO => {
                Light::Point { position: *position + *velocity * time, velocity: *velocity, color: *color, intensity: *intensity }
            }
            other => other.clone(),
        }
    }

    /// Whether the light moves over time.
    pub fn moves(&self) -> bool {
        matches!(self, Light::Point { velocity, .. } if *velocity != Vec3::ZERO)
    }

    /// Unit direction from `point` towards the light and the irradiance scale there
    /// (1/d² for point lights); `None` for ambient light, or at the point light itself.
    pub fn incident(&self, point: Vec3) -> Option<(Vec3, f32)> {
        match self {
            Light::Directional { direction, .. } => Some((-*direction, 1.0)),
            Light::Point { position, .. } => {
                let d = *position - point;
                let d2 = d.length_squared();
                (d2 > 0.0 && d2.is_finite()).then(|| (d / d2.sqrt(), 1.0 / d2))
            }
            Light::Ambient { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incident_directions_and_falloff() {
        let sun = Light::Directional { direction: Vec3::NEG_Y, color: Vec3::ONE, intensity: 2.0 };
        assert_eq!(sun.incident(Vec3::ZERO), Some((Vec3::Y, 1.0)));
        assert_eq!(sun.radiance(), Vec3::splat(2.0));
        let bulb = Light::Point { position: Vec3::new(0.0, 2.0, 0.0), velocity: Vec3::ZERO, color: Vec3::X, intensity: 8.0 };
        let (l, s) = bulb.incident(Vec3::ZERO).unwrap();
        // Exact: d = (0, 2, 0), |d|² = 4, its root 2 and 1/4 are exact in f32.
        assert_eq!((l, s), (Vec3::Y, 0.25));
        assert_eq!(bulb.incident(Vec3::new(0.0, 2.0, 0.0)), None);
        assert_eq!(Light::Ambient { color: Vec3::ONE, intensity: 1.0 }.incident(Vec3::ZERO), None);
    }
}
