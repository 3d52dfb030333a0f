//! Term identities. A term is one basis image; its layer name is derived here and only here.

use super::Rig;

/// One basis term.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TermId {
    /// The light with this index in the rig (and the scene), at unit intensity and white colour.
    Light(usize),
    /// The ambient term: ambient radiance [1, 1, 1], no shadows (the albedo on a Lambertian surface).
    Ambient,
    /// The environment's SH band (l, m): the image under environment radiance `Y_lm` in every channel.
    Sh { l: u32, m: i32 },
}

impl TermId {
    /// The EXR layer name: `light.<name>`, `ambient` or `sh.<l>.<m>`; `light_names[i]` names light i.
    pub fn layer_name<S: AsRef<str>>(&self, light_names: &[S]) -> String {
        match *self {
            TermId::Light(i) => format!("light.{}", light_names[i].as_ref()),
            TermId::Ambient => "ambient".to_string(),
            TermId::Sh { l, m } => format!("sh.{l}.{m}"),
        }
    }

    /// The term a layer name denotes, if the rig knows it.
    pub fn from_layer_name(name: &str, rig: &Rig) -> Option<TermId> {
        if name == "ambient" {
            return rig.ambient.is_some().then_some(TermId::Ambient);
        }
        if let Some(lm) = name.strip_prefix("sh.") {
            let (l, m) = lm.split_once('.')?;
            let (l, m) = (l.parse::<u32>().ok()?, m.parse::<i32>().ok()?);
            return (m.unsigned_abs() <= l).then_some(TermId::Sh { l, m });
        }
        let light = name.strip_prefix("light.")?;
        rig.light_index(light).map(TermId::Light)
    }

    /// The SH coefficient index l² + l + m of an SH term.
    pub fn sh_index(&self) -> Option<usize> {
        match *self {
            TermId::Sh { l, m } => Some(((l * l + l) as i64 + m as i64) as usize),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sh_layer_names_round_trip() {
        let rig = Rig {
            lights: vec![],
            ambient: None,
            environment: None,
        };
        for (l, m) in [(0, 0), (2, -1), (10, 10), (3, -3)] {
            let id = TermId::Sh { l, m };
            let name = id.layer_name::<&str>(&[]);
            assert_eq!(TermId::from_layer_name(&name, &rig), Some(id), "{name}");
        }
        assert_eq!(
            TermId::Sh { l: 2, m: -1 }.layer_name::<&str>(&[]),
            "sh.2.-1"
        );
        assert_eq!(TermId::Sh { l: 2, m: -1 }.sh_index(), Some(5));
        assert_eq!(TermId::from_layer_name("sh.1.2", &rig), None, "|m| > l");
    }
}
