//! Term identities. A term is one basis image; its layer name is derived here and only here.

use crate::relight::Rig;

/// One basis term.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TermId {
    /// The light with this index in the rig (and the scene), at unit intensity and white colour.
    Light(usize),
    /// The ambient term: ambient radiance [1, 1, 1], no shadows (the albedo on a Lambertian surface).
    Ambient,
}

impl TermId {
    /// The EXR layer name: `light.<name>` or `ambient`.
    pub fn layer_name(&self, rig: &Rig) -> String {
        match *self {
            TermId::Light(i) => format!("light.{}", rig.lights[i].name),
            TermId::Ambient => "ambient".to_string(),
        }
    }

    /// The term a layer name denotes, if the rig knows it.
    pub fn from_layer_name(name: &str, rig: &Rig) -> Option<TermId> {
        if name == "ambient" {
            return rig.ambient.is_some().then_some(TermId::Ambient);
        }
        let light = name.strip_prefix("light.")?;
        rig.lights
            .iter()
            .position(|l| l.name == light)
            .map(TermId::Light)
    }
}
