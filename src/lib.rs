//! `relight`: a linear light-transport relighting engine.
//!
//! Light is linear, so the engine renders one basis image per light term once, then produces
//! the image for any intensities and colours as a weighted sum of the basis images.
//!
//! ```text
//! scene.toml ─▶ Scene ─▶ Plan ─▶ render_basis ─▶ BasisSet ◀─▶ basis.exr
//! lighting.toml ─▶ Lighting ─▶ Rig ─▶ weights ─▶ BasisSet::relight_into ─▶ Image ─▶ .exr/.png
//! ```
//!
//! Crate map: [`scene`] (parse and validate), [`geometry`] (shapes, camera, BVH), [`material`]
//! (BRDFs), [`light`] (sources), [`render`] (plan, estimators, basis and direct renderers),
//! [`basis`] (the basis set and its EXR file), [`relight`] (rigs, lighting files, the kernel),
//! [`io`] (image files; the only place that clamps or tonemaps), [`demo`] (the built-in scene).
//!
//! ```
//! use relight::{render_basis, BasisSet, Image, NoProgress, Plan, Scene};
//! let scene = Scene::from_toml(relight::demo::SCENE, "demo.toml", ".")?;
//! # let mut scene = scene; scene.render.width = 16; scene.render.height = 12; scene.render.spp = 1;
//! let plan = Plan::new(&scene);
//! let basis = render_basis(&scene, &plan, &NoProgress)?;
//! let mut image = Image::new(basis.meta.width, basis.meta.height);
//! let mut rig = basis.rig.clone();
//! for intensity in [0.0, 10.0, 20.0] {
//!     rig.lights[0].intensity = intensity; // sweep the key light: no allocation per frame
//!     basis.relight_into(&rig.weights(&basis.terms), &mut image)?;
//! }
//! # Ok::<(), relight::Error>(())
//! ```

pub mod basis;
pub mod cpu;
pub mod demo;
pub mod environment;
pub mod error;
pub mod geometry;
pub mod image;
pub mod io;
pub mod light;
pub mod lighting;
pub mod material;
pub mod relight;
pub mod render;
pub mod scene;
pub mod sh;
pub mod trade;
#[cfg(feature = "view")]
pub mod view;

pub use basis::{BasisSet, Precision};
pub use error::{Error, Result};
pub use image::Image;
pub use lighting::{Rig, TermId};
pub use relight::Relighter;
pub use render::{render_basis, render_direct, NoProgress, Plan, Progress};
pub use scene::{Lighting, Scene};
