//! Decoding a basis file's pixel blocks straight to where the reader wants each channel: the
//! weighted layers' channels into the basis array, every other channel into samples of its own.
//!
//! The blocks are read from the file in order and decompressed in rounds, in parallel (by
//! `exr`'s own codecs); a round is scattered while the next is decompressed, the basis one
//! layer per task and every other channel one per task. So the whole file is never held decoded
//! beside the basis: two rounds of blocks are at most, one decompressed and the next on its way
//! (`transient_bytes`), and the basis is written once, where it stays (its pages faulted in by
//! the tasks that fill it).
//!
//! Every block of every part's full-resolution level must come exactly once: `exr`'s image
//! reader placed each block where the block said and left a block that never came as zeros, so
//! a file with one block's position written over another's read without an error. Other levels
//! of a mip-mapped part are skipped. A part with a subsampled channel is refused (the block
//! layout `exr` reports does not cover it).

use exr::block::chunk::Chunk;
use exr::block::{BlockIndex, UncompressedBlock};
use exr::meta::attribute::{ChannelList, SampleType};
use exr::meta::header::Header;
use exr::meta::MetaData;
use exr::prelude::{f16, FlatSamples};
use rayon::prelude::*;
use std::collections::BTreeSet;

/// What decoding leaves besides the basis.
pub(super) struct Decoded {
    /// Per part, per channel: the samples of each channel not in the basis, the part's
    /// `width × height` in row order; `None` for the basis's channels.
    pub kept: Vec<Vec<Option<FlatSamples>>>,
    /// Per basis layer, the first value that is not finite, in the file's block order.
    pub non_finite: Vec<Option<f32>>,
}

/// Decompressed bytes gathered before a round is scattered: enough blocks for both cores,
/// and a bound on the memory a round holds beside the basis.
const ROUND_BYTES: usize = 8 << 20;

/// The memory decoding holds beside the basis and the kept channels, at most: a round
/// decompressed, being scattered, and the next one compressed and decompressed (a round ends
/// with the block that takes it past `ROUND_BYTES`).
pub(super) fn transient_bytes(headers: &[Header]) -> u128 {
    let block = headers
        .iter()
        .map(|h| h.max_block_byte_size())
        .max()
        .unwrap_or(0);
    3 * (ROUND_BYTES + block) as u128
}

/// Reads every block of `chunks` (whose headers are `meta`'s): basis layer `k` is the R, G, B
/// channels `layers[k].1` of part `layers[k].0`, placed at `basis[k × width × height × 3 ..]`,
/// its pixels in row order, R, G, B each; every other channel is kept apart. `width × height`
/// is every part's size that holds a basis layer. An error is a sentence on what is wrong with
/// the file.
pub(super) fn decode(
    chunks: impl Iterator<Item = exr::error::Result<Chunk>>,
    meta: &MetaData,
    layers: &[(usize, [usize; 3])],
    basis: &mut [f32],
    (width, height): (usize, usize),
) -> Result<Decoded, String> {
    let headers = &meta.headers;
    for (p, header) in headers.iter().enumerate() {
        if let Some(c) = header.channels.list.iter().find(|c| c.sampling.area() != 1) {
            return Err(format!(
                "part {p}: channel '{}' is subsampled {}×{}; every channel must have a sample per pixel",
                c.name,
                c.sampling.x(),
                c.sampling.y()
            ));
        }
    }
    assert_eq!(
        basis.len(),
        layers.len() * width * height * 3,
        "the basis's size"
    );
    let in_basis = |p: usize, c: usize| layers.iter().any(|&(q, rgb)| q == p && rgb.contains(&c));
    let mut kept: Vec<Vec<Option<FlatSamples>>> = headers
        .iter()
        .enumerate()
        .map(|(p, header)| {
            let area = header.layer_size.area();
            let channels = header.channels.list.iter().enumerate();
            channels
                .map(|(c, channel)| (!in_basis(p, c)).then(|| zeroed(channel.sample_type, area)))
                .collect()
        })
        .collect();
    // The blocks still to come: the full-resolution level's of every part.
    let mut expected: BTreeSet<(usize, usize, usize)> =
        exr::block::enumerate_ordered_header_block_indices(headers)
            .filter(|(_, b)| b.level == exr::math::Vec2(0, 0))
            .map(|(_, b)| key(&b))
            .collect();
    let mut non_finite = vec![None; layers.len()];
    let mut chunks = chunks.peekable();
    // The next round is decompressed while the one before is scattered.
    let mut blocks = decompress(next_round(&mut chunks, headers)?, meta)?;
    while !blocks.is_empty() || chunks.peek().is_some() {
        for block in &blocks {
            let (p, x, y) = key(&block.index);
            if !expected.remove(&(p, x, y)) {
                return Err(format!("part {p}: the block at ({x}, {y}) appears twice"));
            }
        }
        let round = next_round(&mut chunks, headers)?;
        let (next, ()) = rayon::join(
            || decompress(round, meta),
            || {
                scatter(&blocks, headers, (layers, width), basis, &mut non_finite);
                keep_all(&blocks, headers, &mut kept);
            },
        );
        blocks = next?;
    }
    // `exr` reads as many chunks as the headers declare, so with none twice none is missing;
    // kept as the statement of what a decoded file is.
    if let Some((p, x, y)) = expected.first() {
        return Err(format!(
            "part {p} has no block at ({x}, {y}): the file is cut short or its offsets are wrong"
        ));
    }
    Ok(Decoded { kept, non_finite })
}

/// The chunks of the next round, read in file order: `ROUND_BYTES` decompressed, or the rest.
fn next_round(
    chunks: &mut impl Iterator<Item = exr::error::Result<Chunk>>,
    headers: &[Header],
) -> Result<Vec<Chunk>, String> {
    let mut round = Vec::new();
    let mut bytes = 0;
    while bytes < ROUND_BYTES {
        let Some(chunk) = chunks.next() else { break };
        let chunk = chunk.map_err(|e| e.to_string())?;
        bytes += headers
            .get(chunk.layer_index)
            .map_or(0, Header::max_block_byte_size);
        round.push(chunk);
    }
    Ok(round)
}

/// The round's blocks decompressed in parallel, those of the full-resolution level only.
fn decompress(round: Vec<Chunk>, meta: &MetaData) -> Result<Vec<UncompressedBlock>, String> {
    let blocks = round
        .into_par_iter()
        .map(|chunk| UncompressedBlock::decompress_chunk(chunk, meta, false))
        .collect::<exr::error::Result<Vec<_>>>()
        .map_err(|e| e.to_string())?;
    Ok(blocks
        .into_iter()
        .filter(|b| b.index.level == exr::math::Vec2(0, 0))
        .collect())
}

/// Copies the blocks' lines into the basis, one layer (`layers`: its part and R, G, B
/// channels; `width` pixels a row) per task.
fn scatter(
    blocks: &[UncompressedBlock],
    headers: &[Header],
    (layers, width): (&[(usize, [usize; 3])], usize),
    basis: &mut [f32],
    non_finite: &mut [Option<f32>],
) {
    if layers.is_empty() {
        return;
    }
    basis
        .par_chunks_mut(basis.len() / layers.len())
        .zip(non_finite)
        .zip(layers)
        .for_each(|((layer, bad), &(part, channels))| {
            let list = &headers[part].channels;
            for block in blocks.iter().filter(|b| b.index.layer == part) {
                scatter_rgb(block, list, channels, width, layer, bad);
            }
        });
}

/// Copies the blocks' lines of every kept channel into its samples, one channel per task.
fn keep_all(
    blocks: &[UncompressedBlock],
    headers: &[Header],
    kept: &mut [Vec<Option<FlatSamples>>],
) {
    kept.par_iter_mut()
        .enumerate()
        .flat_map(|(part, channels)| {
            channels
                .par_iter_mut()
                .enumerate()
                .filter_map(move |(c, s)| s.as_mut().map(|s| (part, c, s)))
        })
        .for_each(|(part, channel, samples)| {
            let (list, width) = (&headers[part].channels, headers[part].layer_size.width());
            for block in blocks.iter().filter(|b| b.index.layer == part) {
                for line in block.lines(list).filter(|l| l.location.channel == channel) {
                    let at = line.location;
                    let start = at.position.y() * width + at.position.x();
                    keep(line.value, samples, start..start + at.sample_count);
                }
            }
        });
}

/// A block's part and position, which no two blocks of one level share.
fn key(index: &BlockIndex) -> (usize, usize, usize) {
    (
        index.layer,
        index.pixel_position.x(),
        index.pixel_position.y(),
    )
}

fn zeroed(sample_type: SampleType, len: usize) -> FlatSamples {
    match sample_type {
        SampleType::F16 => FlatSamples::F16(vec![f16::ZERO; len]),
        SampleType::F32 => FlatSamples::F32(vec![0.0; len]),
        SampleType::U32 => FlatSamples::U32(vec![0; len]),
    }
}

/// Copies the lines of `block` that belong to one basis layer (R, G, B from `channels` of
/// `list`) into `layer`, `width` pixels a row; the first value that is not finite goes to
/// `bad`, unless one is there.
fn scatter_rgb(
    block: &UncompressedBlock,
    list: &ChannelList,
    channels: [usize; 3],
    width: usize,
    layer: &mut [f32],
    bad: &mut Option<f32>,
) {
    for line in block.lines(list) {
        let at = line.location;
        let Some(component) = channels.iter().position(|&c| c == at.channel) else {
            continue;
        };
        let start = (at.position.y() * width + at.position.x()) * 3;
        let pixels = layer[start..start + at.sample_count * 3].chunks_exact_mut(3);
        let sample_type = list.list[at.channel].sample_type;
        let mut put = |pixel: &mut [f32], v: f32| {
            pixel[component] = v;
            if !v.is_finite() && bad.is_none() {
                *bad = Some(v);
            }
        };
        match sample_type {
            SampleType::F32 => {
                for (pixel, b) in pixels.zip(line.value.chunks_exact(4)) {
                    put(pixel, f32::from_ne_bytes(b.try_into().expect("4 bytes")));
                }
            }
            SampleType::F16 => {
                for (pixel, b) in pixels.zip(line.value.chunks_exact(2)) {
                    put(
                        pixel,
                        f16::from_ne_bytes(b.try_into().expect("2 bytes")).to_f32(),
                    );
                }
            }
            SampleType::U32 => {
                for (pixel, b) in pixels.zip(line.value.chunks_exact(4)) {
                    put(
                        pixel,
                        u32::from_ne_bytes(b.try_into().expect("4 bytes")) as f32,
                    );
                }
            }
        }
    }
}

/// Copies one line's bytes (native-endian samples of the channel's type) into `samples[range]`.
fn keep(bytes: &[u8], samples: &mut FlatSamples, range: std::ops::Range<usize>) {
    match samples {
        FlatSamples::F32(v) => {
            for (s, b) in v[range].iter_mut().zip(bytes.chunks_exact(4)) {
                *s = f32::from_ne_bytes(b.try_into().expect("4 bytes"));
            }
        }
        FlatSamples::F16(v) => {
            for (s, b) in v[range].iter_mut().zip(bytes.chunks_exact(2)) {
                *s = f16::from_ne_bytes(b.try_into().expect("2 bytes"));
            }
        }
        FlatSamples::U32(v) => {
            for (s, b) in v[range].iter_mut().zip(bytes.chunks_exact(4)) {
                *s = u32::from_ne_bytes(b.try_into().expect("4 bytes"));
            }
        }
    }
}
