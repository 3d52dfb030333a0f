//! `relight info`: the plan of a scene file, or the contents of a basis file.

use anyhow::Result;
use relight::{BasisSet, Plan, Scene};
use std::path::Path;

pub fn run(path: &Path) -> Result<()> {
    let is_scene = path.extension().is_some_and(|e| e == "toml") || relight::scene::is_gltf(path);
    if is_scene {
        let scene = Scene::load(path)?;
        let r = &scene.render;
        println!(
            "scene {}: {}×{}, {} spp, seed {}, sampler {:?}, view rays {}",
            scene.name,
            r.width,
            r.height,
            r.spp,
            r.seed,
            r.sampler,
            scene.view_rays()
        );
        for note in &scene.notes {
            println!("{note}");
        }
        let plan = Plan::new(&scene);
        println!("{plan}");
        if let Some(bytes) = relight::render::wavelet_bytes(&scene, &plan) {
            println!(
                "wavelet transport memory bound: {} while rendering (16 bytes per kept coefficient per pixel)",
                relight::io::size(bytes)
            );
        }
        return Ok(());
    }
    // The hint goes after the error so the line still starts with the path (`error: PATH: …`).
    let basis = BasisSet::load(path).map_err(|e| {
        anyhow::anyhow!("{e} (info reads a basis .exr, a scene .toml or a glTF .gltf/.glb)")
    })?;
    let m = &basis.meta;
    println!(
        "basis {}: {}×{}, {} spp, seed {}, {} terms",
        path.display(),
        m.width,
        m.height,
        m.spp,
        m.seed,
        basis.terms.len()
    );
    if let Some(shard) = m.shard {
        println!(
            "shard {shard} of a sharded render: only every {}th tile is rendered (`relight merge` joins the parts)",
            shard.count
        );
    }
    if let Some(mixing) = &basis.mixing {
        println!(
            "compressed: rank {} of {} terms ({} component images pc.0…pc.{}), truncation error {:.3e}",
            mixing.rank,
            mixing.terms(),
            mixing.rank,
            mixing.rank - 1,
            mixing.truncation_error()
        );
    }
    if let Some(w) = &basis.wavelet {
        let s = w.settings;
        let pixels = (m.width * m.height).max(1) as f64;
        println!(
            "wavelet environment: 6×{0}×{0} cube ({1} Haar coefficients), {2} stored ({3:.1} per pixel, cut at threshold {4}, at most {5}), {6} in memory",
            s.size,
            6 * s.size * s.size,
            w.len(),
            w.len() as f64 / pixels,
            s.threshold,
            s.kept,
            relight::io::size(w.bytes(relight::Precision::F32) as u128)
        );
    }
    if let Some(line) = fluorescence_line(&basis) {
        println!("{line}");
    }
    for (name, w) in basis.layer_names().iter().zip(basis.default_weights()) {
        println!("  {name:<24} default weight [{}, {}, {}]", w[0], w[1], w[2]);
    }
    Ok(())
}

/// Which terms' light fluorescence moves between channels (they have `cross1.`/`cross2.`
/// terms) and which not (their cross terms were exactly zero and dropped); `None` for a basis
/// without cross terms.
fn fluorescence_line(basis: &BasisSet) -> Option<String> {
    use relight::TermId;
    let names = basis.rig.light_names();
    let crossed: Vec<TermId> = basis
        .terms
        .iter()
        .filter(|t| matches!(t, TermId::Cross { .. }))
        .map(|t| t.of().0)
        .collect();
    if crossed.is_empty() {
        return None;
    }
    let (with, without): (Vec<TermId>, Vec<TermId>) = basis
        .terms
        .iter()
        .filter(|t| t.source().is_some())
        .partition(|t| crossed.contains(t));
    // SH bands are counted, not listed (there may be 81).
    let list = |terms: &[TermId]| {
        let mut names: Vec<String> = terms
            .iter()
            .filter(|t| !matches!(t, TermId::Sh { .. }))
            .map(|t| t.layer_name(&names))
            .collect();
        let sh = terms
            .iter()
            .filter(|t| matches!(t, TermId::Sh { .. }))
            .count();
        if sh > 0 {
            names.push(format!("{sh} SH terms"));
        }
        names.join(", ")
    };
    let mut line = format!("fluorescence: cross-channel terms for {}", list(&with));
    if !without.is_empty() {
        line += &format!(
            "; none for {} (their light reaches no fluorescent surface the camera sees)",
            list(&without)
        );
    }
    Some(line)
}
