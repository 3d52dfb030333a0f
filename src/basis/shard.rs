//! Sharded renders: shard `i` of `n` renders the tiles whose index (row-major over the 16×16
//! tiles) is `i` modulo `n`. Tiles, not terms: every term of a pixel shares its camera paths
//! and hits, so a split by terms would trace every path `n` times, while a split by tiles
//! does no work twice; taking every `n`-th tile spreads the costly parts of an image (a
//! glossy object, a translucent one) over all shards. Each pixel depends only on (scene,
//! seed, pixel), so the merged shards equal a single render bit for bit.
//!
//! The shard may come from the scheduler: a Kubernetes Indexed Job sets
//! `JOB_COMPLETION_INDEX` (0-based; the count is the Job's `completions`, which the pod does
//! not see, so it is given as `auto/N`); a Slurm job array sets `SLURM_ARRAY_TASK_ID`,
//! `SLURM_ARRAY_TASK_MIN` and `SLURM_ARRAY_TASK_COUNT` (the index is ID − MIN, so
//! `--array=1-8` works as well as `0-7`).

use std::fmt;

/// One share of a render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

/// Side of the square tiles an image is rendered in (rayon's unit of work, and a shard's).
pub const TILE: u32 = 16;

/// The number of the tile that holds pixel (x, y) of an image `width` pixels wide: row-major
/// over the tiles, as they are rendered.
#[inline]
pub fn tile_of(x: u32, y: u32, width: u32) -> usize {
    ((y / TILE) * width.div_ceil(TILE) + x / TILE) as usize
}

/// The most shards a render may be split into.
pub const MAX_SHARDS: u32 = 1 << 20;

impl Shard {
    /// The whole render.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Whether tile number `tile` (row-major) is this shard's.
    #[inline]
    pub fn owns(&self, tile: usize) -> bool {
        tile % self.count as usize == self.index as usize
    }

    /// `i/n` with 0 ≤ i < n ≤ [`MAX_SHARDS`].
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("'{text}' is not i/n (e.g. 0/4)"))?;
        let number = |s: &str, what: &str| {
            s.trim()
                .parse::<u32>()
                .map_err(|_| format!("the {what} '{s}' in '{text}' is not a whole number"))
        };
        Self::new(number(i, "index")?, number(n, "count")?)
    }

    /// Shard `index` of `count`, checked.
    pub fn new(index: u32, count: u32) -> Result<Shard, String> {
        if count == 0 || count > MAX_SHARDS {
            return Err(format!(
                "the shard count must be 1 to {MAX_SHARDS}, not {count}"
            ));
        }
        if index >= count {
            return Err(format!(
                "shard index {index} is not below the count {count} (indices are 0-based)"
            ));
        }
        Ok(Shard { index, count })
    }

    /// The shard `spec` names: `i/n`, or `auto` / `auto/N` for the scheduler's own index
    /// (see the module documentation), read through `var`.
    pub fn resolve(spec: &str, var: &dyn Fn(&str) -> Option<String>) -> Result<Shard, String> {
        let Some(rest) = spec.strip_prefix("auto") else {
            return Self::parse(spec);
        };
        let given_count = match rest.strip_prefix('/') {
            Some(n) => Some(
                n.parse::<u32>()
                    .map_err(|_| format!("the count '{n}' in '{spec}' is not a whole number"))?,
            ),
            None if rest.is_empty() => None,
            None => return Err(format!("'{spec}' is not i/n, auto or auto/N")),
        };
        let read = |name: &str| -> Result<Option<u32>, String> {
            var(name)
                .map(|v| {
                    v.trim().parse::<u32>().map_err(|_| {
                        format!("the environment variable {name}='{v}' is not a whole number")
                    })
                })
                .transpose()
        };
        if let Some(id) = read("SLURM_ARRAY_TASK_ID")? {
            let min = read("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let index = id.checked_sub(min).ok_or_else(|| {
                format!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}")
            })?;
            let count = match (read("SLURM_ARRAY_TASK_COUNT")?, given_count) {
                (Some(c), Some(n)) if c != n => {
                    return Err(format!(
                        "'{spec}' says {n} shards but SLURM_ARRAY_TASK_COUNT is {c}"
                    ))
                }
                (Some(c), _) | (None, Some(c)) => c,
                (None, None) => {
                    return Err(
                        "SLURM_ARRAY_TASK_COUNT is not set: give the count as auto/N".into(),
                    )
                }
            };
            return Self::new(index, count)
                .map_err(|e| format!("from SLURM_ARRAY_TASK_ID/COUNT: {e}"));
        }
        if let Some(index) = read("JOB_COMPLETION_INDEX")? {
            let count = given_count.ok_or(
                "JOB_COMPLETION_INDEX is set but a Kubernetes pod does not see the Job's completions: give the count as auto/N",
            )?;
            return Self::new(index, count).map_err(|e| format!("from JOB_COMPLETION_INDEX: {e}"));
        }
        Err(format!(
            "'{spec}' needs a scheduler's index: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set"
        ))
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| map.get(k).cloned()
    }

    #[test]
    fn explicit_shards_parse_and_are_checked() {
        assert_eq!(Shard::parse("2/7"), Ok(Shard { index: 2, count: 7 }));
        for bad in ["7/7", "1/0", "a/3", "3", "-1/3", "1/2000000"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_shards_split_the_tiles_exactly() {
        for n in [1, 2, 3, 7] {
            for tile in 0..100 {
                let owners = (0..n)
                    .filter(|&i| Shard::new(i, n).unwrap().owns(tile))
                    .count();
                assert_eq!(owners, 1);
            }
        }
    }

    #[test]
    fn slurm_arrays_give_index_and_count() {
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ]);
        assert_eq!(
            Shard::resolve("auto", &slurm),
            Ok(Shard { index: 4, count: 8 })
        );
        assert_eq!(
            Shard::resolve("auto/8", &slurm),
            Ok(Shard { index: 4, count: 8 })
        );
        assert!(Shard::resolve("auto/4", &slurm)
            .unwrap_err()
            .contains("SLURM_ARRAY_TASK_COUNT is 8"));
        let zero_based = env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]);
        assert_eq!(
            Shard::resolve("auto", &zero_based),
            Ok(Shard { index: 0, count: 3 })
        );
        let bad = env(&[
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]);
        assert!(Shard::resolve("auto", &bad)
            .unwrap_err()
            .contains("SLURM_ARRAY_TASK_ID='x'"));
    }

    #[test]
    fn kubernetes_indexed_jobs_need_the_count() {
        let k8s = env(&[("JOB_COMPLETION_INDEX", "3")]);
        assert_eq!(
            Shard::resolve("auto/4", &k8s),
            Ok(Shard { index: 3, count: 4 })
        );
        assert!(Shard::resolve("auto", &k8s).unwrap_err().contains("auto/N"));
        assert!(Shard::resolve("auto/3", &k8s)
            .unwrap_err()
            .contains("not below"));
        assert!(Shard::resolve("auto/4", &env(&[]))
            .unwrap_err()
            .contains("neither"));
        // An explicit shard ignores the environment.
        assert_eq!(
            Shard::resolve("1/2", &k8s),
            Ok(Shard { index: 1, count: 2 })
        );
    }
}
