//! What each person looks like: height, build, skin, hair and clothing colours and texture,
//! drawn from the seed and the person's id (the same person looks the same in every view).

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Linear RGB in [0, 1].
pub type Rgb = [f32; 3];

/// How a garment's surface varies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pattern {
    Plain,
    /// Horizontal stripes of this period (mm) alternating with `second`.
    Stripes {
        period_mm: f32,
        second: Rgb,
    },
    /// Mottled cloth or foliage: value noise of this cell size (mm) and amplitude.
    Mottled {
        cell_mm: f32,
        amplitude: f32,
    },
}

/// A surface: its colour, texture and a seed for the texture's noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub colour: Rgb,
    pub pattern: Pattern,
    pub seed: u64,
}

impl Material {
    pub fn plain(colour: Rgb, seed: u64) -> Material {
        Material {
            colour,
            pattern: Pattern::Mottled {
                cell_mm: 40.0,
                amplitude: 0.06,
            },
            seed,
        }
    }
}

/// One person's look.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Appearance {
    /// Standing height, metres (1.6-1.9).
    pub height_m: f64,
    /// Half the shoulder width, metres.
    pub shoulder_m: f64,
    pub skin: Material,
    pub hair: Material,
    pub top: Material,
    /// Forearms: skin (short sleeves) or the top's colour.
    pub forearm: Material,
    pub legs: Material,
    pub shoes: Material,
}

const SKIN: [Rgb; 5] = [
    [0.92, 0.74, 0.62],
    [0.80, 0.60, 0.46],
    [0.65, 0.46, 0.33],
    [0.45, 0.30, 0.21],
    [0.30, 0.20, 0.14],
];
const HAIR: [Rgb; 5] = [
    [0.06, 0.05, 0.04],
    [0.20, 0.12, 0.07],
    [0.45, 0.32, 0.18],
    [0.75, 0.62, 0.40],
    [0.55, 0.55, 0.55],
];
const TROUSERS: [Rgb; 6] = [
    [0.10, 0.14, 0.30],
    [0.20, 0.28, 0.50],
    [0.08, 0.08, 0.09],
    [0.30, 0.30, 0.32],
    [0.55, 0.48, 0.34],
    [0.22, 0.16, 0.12],
];

/// The look of person `id` under `seed`.
pub fn appearance(seed: u64, id: i64) -> Appearance {
    let mut rng = StdRng::seed_from_u64(crate::hash::hash3(seed, id as u64, 0xA99E_A2A1));
    let s = crate::hash::mix(seed ^ (id as u64).rotate_left(17));
    let pick = |rng: &mut StdRng, palette: &[Rgb]| palette[rng.random_range(0..palette.len())];
    let jitter = |rng: &mut StdRng, c: Rgb| c.map(|v| (v * rng.random_range(0.85..1.15f32)).clamp(0.0, 1.0));
    let top_colour = {
        // Saturated, muted or dark tops in about equal shares: crowds wear all of them.
        let hue = rng.random_range(0.0..6.0f32);
        let (sat, val) = match rng.random_range(0..3) {
            0 => (rng.random_range(0.5..0.9), rng.random_range(0.45..0.9)),
            1 => (rng.random_range(0.1..0.4), rng.random_range(0.3..0.8)),
            _ => (rng.random_range(0.0..0.3), rng.random_range(0.05..0.25)),
        };
        hsv(hue, sat, val)
    };
    let top_pattern = match rng.random_range(0..4) {
        0 => Pattern::Stripes {
            period_mm: rng.random_range(40.0..120.0),
            second: jitter(&mut rng, [0.9, 0.9, 0.88]),
        },
        1 => Pattern::Mottled {
            cell_mm: 25.0,
            amplitude: 0.18,
        },
        _ => Pattern::Mottled {
            cell_mm: 40.0,
            amplitude: 0.06,
        },
    };
    let skin_base = pick(&mut rng, &SKIN);
    let skin = Material::plain(jitter(&mut rng, skin_base), s ^ 1);
    let top = Material {
        colour: top_colour,
        pattern: top_pattern,
        seed: s ^ 2,
    };
    let hair_base = pick(&mut rng, &HAIR);
    let legs_base = pick(&mut rng, &TROUSERS);
    Appearance {
        height_m: rng.random_range(1.6..1.9),
        shoulder_m: rng.random_range(0.19..0.23),
        skin,
        hair: Material::plain(jitter(&mut rng, hair_base), s ^ 3),
        top,
        forearm: if rng.random_bool(0.3) { skin } else { top },
        legs: Material::plain(jitter(&mut rng, legs_base), s ^ 4),
        shoes: Material::plain(jitter(&mut rng, [0.07, 0.06, 0.06]), s ^ 5),
    }
}

/// HSV (hue in [0, 6)) to RGB.
fn hsv(h: f32, s: f32, v: f32) -> Rgb {
    let c = v * s;
    let x = c * (1.0 - ((h % 2.0) - 1.0).abs());
    let m = v - c;
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    [r + m, g + m, b + m]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn looks_are_deterministic_and_varied() {
        assert_eq!(appearance(1, 5), appearance(1, 5));
        assert_ne!(appearance(1, 5), appearance(1, 6));
        assert_ne!(appearance(1, 5), appearance(2, 5));
        for id in 0..200 {
            let a = appearance(9, id);
            assert!((1.6..1.9).contains(&a.height_m));
            assert!(a.top.colour.iter().all(|c| (0.0..=1.0).contains(c)));
        }
    }
}
