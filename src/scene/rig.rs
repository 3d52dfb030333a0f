//! What a scene's lighting is, as the relighter sees it: its [`Rig`] (the default weights of the
//! basis) and the SH order its environment is rendered at.

use super::{Scene, ShOrder};
use crate::environment::WaveletSettings;
use crate::light::{BasisChoice, LightKind};
use crate::lighting::{AmbientSetting, EnvironmentSetting, LightSetting, LightType, Rig};
use crate::material::{Brdf, LobeWidth};

impl Scene {
    /// The camera rays per sample that see the emitters and the environment directly
    /// ([`RenderSettings::view_rays`](super::RenderSettings::view_rays) for this scene).
    pub fn view_rays(&self) -> u32 {
        self.render.view_rays(self.has_area_lights())
    }

    /// Whether the scene has an area light (an emitter the camera may see).
    pub fn has_area_lights(&self) -> bool {
        self.lights
            .iter()
            .any(|l| matches!(l.kind, LightKind::Area(_)))
    }

    /// The area lights' surfaces, for the BVH: light index and emitter.
    pub fn emitters(&self) -> Vec<(usize, crate::geometry::Emitter)> {
        self.lights
            .iter()
            .enumerate()
            .filter_map(|(i, l)| match &l.kind {
                LightKind::Area(e) => Some((i, e.clone())),
                _ => None,
            })
            .collect()
    }

    /// The scene's own lighting.
    pub fn rig(&self) -> Rig {
        let lights = self
            .lights
            .iter()
            .map(|l| LightSetting {
                name: l.name.clone(),
                kind: match &l.kind {
                    LightKind::Point { .. } => LightType::Point,
                    LightKind::Directional { .. } => LightType::Directional,
                    LightKind::Spot { .. } => LightType::Spot,
                    LightKind::Area(e) => LightType::Area(e.type_name()),
                },
                intensity: l.intensity,
                color: l.color,
                enabled: true,
            })
            .collect();
        let ambient = self.ambient.map(|a| AmbientSetting {
            color: a.color,
            enabled: true,
        });
        let environment = self.environment.as_ref().map(|e| EnvironmentSetting {
            scale: e.scale,
            rotation: e.rotation,
            window: e.window,
            // A wavelet basis has no SH terms: the setting's SH is the constant band only.
            ..EnvironmentSetting::new(&e.source, self.sh_order_of_rig())
        });
        Rig {
            lights,
            ambient,
            environment,
        }
    }

    /// The SH order of the rig's environment setting: the SH terms' order, or 0 for a wavelet
    /// basis (which has none).
    fn sh_order_of_rig(&self) -> usize {
        match self.environment_basis().0 {
            Some(_) => 0,
            None => self.sh_order().0 as usize,
        }
    }

    /// The wavelet basis's settings if the environment's transport is rendered in it (`None`:
    /// SH terms, or no environment), and why. `basis = "auto"` takes the wavelet basis when the
    /// brightest 0.1% of the map's solid angle holds at least `AUTO_WAVELET_SHARE` (20%) of its
    /// power (a sun, a window: light SH at any order we store spreads into rings and cannot
    /// cast a hard shadow), else SH.
    pub fn environment_basis(&self) -> (Option<WaveletSettings>, String) {
        let Some(env) = &self.environment else {
            return (None, "no environment".into());
        };
        match env.basis {
            BasisChoice::Sh => (None, "basis = \"sh\"".into()),
            BasisChoice::Wavelet => (Some(env.wavelet), "basis = \"wavelet\"".into()),
            BasisChoice::Auto { share: None } => {
                (None, "auto: inline SH coefficients are SH already".into())
            }
            BasisChoice::Auto { share: Some(share) } => {
                let percent = 100.0 * share;
                if share >= AUTO_WAVELET_SHARE {
                    (
                        Some(env.wavelet),
                        format!("auto: the brightest 0.1% of the map's solid angle holds {percent:.1}% of its power (≥ {:.0}%): a sun SH cannot hold", 100.0 * AUTO_WAVELET_SHARE),
                    )
                } else {
                    (
                        None,
                        format!("auto: the brightest 0.1% of the map's solid angle holds {percent:.1}% of its power (< {:.0}%): smooth enough for SH", 100.0 * AUTO_WAVELET_SHARE),
                    )
                }
            }
        }
    }

    /// The SH order of the environment and the reason for it. `"auto"` keeps the bands a
    /// material can reflect: 2 for Lambertian surfaces (the clamped cosine keeps 99% of its
    /// energy in l ≤ 2, Ramamoorthi–Hanrahan 2001); otherwise the largest order any lobe needs
    /// ([`Brdf::lobe_width`], turned into an order by [`lobe_order`]).
    pub fn sh_order(&self) -> (u32, String) {
        match self.render.sh_order {
            ShOrder::Fixed(l) => (l, format!("sh_order = {l}")),
            ShOrder::Auto => self
                .materials
                .iter()
                .filter_map(|m| lobe_order(m.model.lobe_width()))
                .max_by_key(|(l, _)| *l)
                .unwrap_or((
                    2,
                    "auto: Lambertian transfer is 99% in bands l ≤ 2".to_string(),
                )),
        }
    }
}

/// The share of a map's power in its brightest 0.1% of solid angle from which `basis = "auto"`
/// takes the wavelet basis.
pub const AUTO_WAVELET_SHARE: f64 = 0.2;

/// The fraction of the sphere's solid angle `basis = "auto"` measures the map's power in.
pub const AUTO_SOLID_ANGLE: f64 = 0.001;

/// The SH order a lobe needs, or `None` for a diffuse one. A Phong lobe of exponent n attenuates
/// band l by about exp(−l²/2n): below 5% from l = ⌈√(2n ln 20)⌉ ≈ 2.45√n, kept in 2..=16.
pub fn lobe_order(lobe: LobeWidth) -> Option<(u32, String)> {
    let (n, what) = match lobe {
        LobeWidth::Diffuse => return None,
        LobeWidth::Order { order, why } => return Some((order, why)),
        LobeWidth::PhongEquivalent { exponent, what } => (exponent, what),
    };
    let l = ((2.0 * n * 20f64.ln()).sqrt().ceil().min(16.0) as u32).max(2);
    Some((
        l,
        format!(
            "auto: {what} attenuates band l by ≈ exp(−l²/2n), below 5% from l = {l} (capped at 16)"
        ),
    ))
}
