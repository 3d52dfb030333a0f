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
    /// What fluorescent surfaces re-emit of the light of term `of` in other channels: channel c
    /// of the image is the response to `of`'s light in channel (c + shift) mod 3 alone (shift 1
    /// or 2; `material/channels.rs`). Its weight is `of`'s, channels shifted the same way.
    Cross { of: Source, shift: u8 },
}

/// A term whose light fluorescence can move between channels: the `of` of a [`TermId::Cross`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    Light(usize),
    Ambient,
    Sh { l: u32, m: i32 },
}

impl Source {
    /// The term of this source's own light.
    pub fn term(self) -> TermId {
        match self {
            Source::Light(i) => TermId::Light(i),
            Source::Ambient => TermId::Ambient,
            Source::Sh { l, m } => TermId::Sh { l, m },
        }
    }
}

impl TermId {
    /// The EXR layer name: `light.<name>`, `ambient`, `sh.<l>.<m>`, or `cross<s>.` before one
    /// of those; `light_names[i]` names light i.
    pub fn layer_name<S: AsRef<str>>(&self, light_names: &[S]) -> String {
        match *self {
            TermId::Light(i) => format!("light.{}", light_names[i].as_ref()),
            TermId::Ambient => "ambient".to_string(),
            TermId::Sh { l, m } => format!("sh.{l}.{m}"),
            TermId::Cross { of, shift } => {
                format!("cross{shift}.{}", of.term().layer_name(light_names))
            }
        }
    }

    /// The source a term's own light is: `None` for a cross term.
    pub fn source(&self) -> Option<Source> {
        match *self {
            TermId::Light(i) => Some(Source::Light(i)),
            TermId::Ambient => Some(Source::Ambient),
            TermId::Sh { l, m } => Some(Source::Sh { l, m }),
            TermId::Cross { .. } => None,
        }
    }

    /// The term whose light this term carries (itself, or a cross term's `of`) and the channel
    /// shift of its weight (0 for a term of its own light).
    pub fn of(&self) -> (TermId, usize) {
        match *self {
            TermId::Cross { of, shift } => (of.term(), shift as usize),
            t => (t, 0),
        }
    }

    /// The term a layer name denotes, if the rig knows it.
    pub fn from_layer_name(name: &str, rig: &Rig) -> Option<TermId> {
        for shift in 1..3u8 {
            if let Some(rest) = name.strip_prefix(&format!("cross{shift}.")) {
                let of = TermId::from_layer_name(rest, rig)?.source()?;
                return Some(TermId::Cross { of, shift });
            }
        }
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

    /// The SH coefficient index l² + l + m of an SH term (not of an SH term's cross term).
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
        let cross = TermId::Cross {
            of: Source::Sh { l: 3, m: -2 },
            shift: 2,
        };
        assert_eq!(cross.layer_name::<&str>(&[]), "cross2.sh.3.-2");
        assert_eq!(TermId::from_layer_name("cross2.sh.3.-2", &rig), Some(cross));
        assert_eq!(cross.of(), (TermId::Sh { l: 3, m: -2 }, 2));
        for bad in ["cross3.sh.1.0", "cross1.cross1.sh.1.0", "cross1.ambient"] {
            assert_eq!(TermId::from_layer_name(bad, &rig), None, "{bad}");
        }
    }
}
