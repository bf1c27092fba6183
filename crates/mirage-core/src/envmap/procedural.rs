//! Procedural environments: radiance defined for every direction by a formula, so a test knows
//! the exact value along any direction (the ground truth of environment mapping), evaluated in
//! f64. Mirrored in f32 by envmap.wgsl's `env_procedural`.

use glam::DVec3;

/// A far-away environment defined by a formula. Colours are linear RGB radiance.
#[derive(Clone, Debug, PartialEq)]
pub enum Procedural {
    /// Above the horizon `horizon + (zenith − horizon)·y`, below it `ground`; and a sun: a disk
    /// of angular radius `sun_radius` (radians) around `sun` adding `sun_color`.
    Sky { zenith: [f64; 3], horizon: [f64; 3], ground: [f64; 3], sun: [f64; 3], sun_radius: f64, sun_color: [f64; 3] },
    /// A checker of directions: `cells` bands of polar angle from +y down, `2·cells` of
    /// longitude (as the latitude-longitude layout measures them), `a` where the two band indices
    /// have an even sum, `b` where odd.
    Checker { cells: u32, a: [f64; 3], b: [f64; 3] },
    /// Coloured area lights: disks (angular radius in radians) around directions, adding their
    /// colours over `background`.
    Lights { background: [f64; 3], lights: Vec<([f64; 3], f64, [f64; 3])> },
}

impl Procedural {
    /// The radiance arriving from direction `d` (any length but zero).
    pub fn radiance(&self, d: DVec3) -> DVec3 {
        let d = d.normalize();
        match self {
            Procedural::Sky { zenith, horizon, ground, sun, sun_radius, sun_color } => {
                let (zenith, horizon) = (DVec3::from(*zenith), DVec3::from(*horizon));
                let sky = if d.y >= 0.0 { horizon + (zenith - horizon) * d.y } else { DVec3::from(*ground) };
                sky + disk(d, *sun, *sun_radius) * DVec3::from(*sun_color)
            }
            Procedural::Checker { cells, a, b } => {
                let n = f64::from(*cells);
                let theta = d.y.clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
                let phi = 0.5 + d.x.atan2(-d.z) / std::f64::consts::TAU;
                let i = ((theta * n).floor() as i64).min(*cells as i64 - 1);
                let j = ((phi * 2.0 * n).floor() as i64).min(2 * *cells as i64 - 1);
                DVec3::from(if (i + j) % 2 == 0 { *a } else { *b })
            }
            Procedural::Lights { background, lights } => {
                lights.iter().fold(DVec3::from(*background), |sum, (dir, radius, color)| sum + disk(d, *dir, *radius) * DVec3::from(*color))
            }
        }
    }
}

/// 1 inside the disk of angular `radius` around `centre` (any length), else 0.
fn disk(d: DVec3, centre: [f64; 3], radius: f64) -> f64 {
    f64::from(u8::from(d.dot(DVec3::from(centre).normalize()) >= radius.cos()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sky_is_its_formula() {
        let sky = Procedural::Sky { zenith: [0.0, 0.0, 1.0], horizon: [1.0, 1.0, 1.0], ground: [0.2, 0.1, 0.0], sun: [0.0, 0.0, 2.0], sun_radius: 0.1, sun_color: [10.0, 0.0, 0.0] };
        assert_eq!(sky.radiance(DVec3::Y), DVec3::new(0.0, 0.0, 1.0));
        assert_eq!(sky.radiance(DVec3::NEG_Y), DVec3::new(0.2, 0.1, 0.0));
        assert_eq!(sky.radiance(DVec3::X), DVec3::ONE);
        assert_eq!(sky.radiance(DVec3::Z), DVec3::new(11.0, 1.0, 1.0));
        let half_up = DVec3::new(1.0, 1.0, 0.0);
        assert!((sky.radiance(half_up) - DVec3::new(1.0 - 0.5f64.sqrt(), 1.0 - 0.5f64.sqrt(), 1.0)).abs().max_element() < 1e-12);
    }

    #[test]
    fn the_checker_alternates_in_both_angles() {
        let c = Procedural::Checker { cells: 2, a: [1.0; 3], b: [0.0; 3] };
        // θ band 0 (upper hemisphere), φ band 1 (−z is at φ = ½, the start of band 2 of 4).
        assert_eq!(c.radiance(DVec3::new(0.0, 0.5, -1.0)).x, 1.0);
        assert_eq!(c.radiance(DVec3::new(0.0, -0.5, -1.0)).x, 0.0);
        assert_eq!(c.radiance(DVec3::new(-1.0, 0.5, -0.01)).x, 0.0);
        // The poles and the seam fall in a band like any direction.
        for d in [DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::new(0.0, 0.3, 1.0)] {
            let x = c.radiance(d).x;
            assert!(x == 0.0 || x == 1.0, "{d:?}: {x}");
        }
    }
}
