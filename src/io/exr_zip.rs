//! Writing an OpenEXR image whose ZIP blocks are deflated fast, on every core.
//!
//! The `exr` crate deflates a ZIP block at level 4 (miniz), on a pool of its own. On a basis
//! that is most of the time `relight render` spends outside the render: the 81-term city basis
//! (84 MB of samples) took 0.82 s to encode, about as long as its 64-spp render. Deflate level 1
//! takes a quarter of the time for files 4–13% larger (`docs/performance.md`, "Writing files").
//!
//! What is written is still ZIP as OpenEXR defines it, so any reader decodes it: each block's
//! little-endian bytes split into the even- and the odd-indexed ones, each byte replaced by its
//! difference to the one before plus 128 (mod 256), then a zlib stream; a block that does not
//! shrink is stored raw, as OpenEXR and `exr` store it. The blocks are made by `exr`'s own
//! layer writers and written by its own chunk writer, in its order; only the deflating is ours.
//! Any other compression, and every block on a big-endian target (where the samples would have
//! to be swapped first), goes through `exr`'s own compressor.

use exr::block::chunk::{Chunk, CompressedBlock, CompressedScanLineBlock};
use exr::block::writer::ChunksWriter;
use exr::block::{BlockIndex, UncompressedBlock};
use exr::error::UnitResult;
use exr::image::write::layers::{LayersWriter, WritableLayers};
use exr::image::Image;
use exr::meta::header::Header;
use exr::meta::BlockDescription;
use exr::prelude::Compression;
use rayon::prelude::*;
use std::io::{Seek, Write};

/// The deflate level: miniz's fastest that compresses (level 0 only stores).
const LEVEL: u8 = 1;

/// Blocks extracted and deflated per parallel round: enough to keep every core busy, few
/// enough that the uncompressed copies of one round stay small next to the image.
const ROUND: usize = 64;

/// Writes `image` to `w` as `image.write().to_buffered(w)` does, with its ZIP blocks deflated
/// at level 1 (`LEVEL`), in parallel.
pub fn write_image<'i, L>(image: &'i Image<L>, w: impl Write + Seek) -> UnitResult
where
    L: WritableLayers<'i>,
{
    let headers = image.layer_data.infer_headers(&image.attributes);
    let layers = image.layer_data.create_writer(&headers);
    exr::block::write(w, headers, true, move |meta, chunks| {
        let order: Vec<(usize, BlockIndex)> =
            exr::block::enumerate_ordered_header_block_indices(&meta.headers).collect();
        for round in order.chunks(ROUND) {
            let compressed: Vec<exr::error::Result<(usize, Chunk)>> = round
                .par_iter()
                .map(|&(index_in_header, index)| {
                    let block = UncompressedBlock {
                        index,
                        data: layers.extract_uncompressed_block(&meta.headers, index),
                    };
                    Ok((index_in_header, compress(block, &meta.headers)?))
                })
                .collect();
            for result in compressed {
                let (index_in_header, chunk) = result?;
                chunks.write_chunk(index_in_header, chunk)?;
            }
        }
        Ok(())
    })
}

/// `block` as a chunk of the file: a ZIP scan-line block deflated here, anything else by
/// `exr` itself.
fn compress(block: UncompressedBlock, headers: &[Header]) -> exr::error::Result<Chunk> {
    let header = &headers[block.index.layer];
    let zip = matches!(header.compression, Compression::ZIP1 | Compression::ZIP16);
    let scan_lines = matches!(header.blocks, BlockDescription::ScanLines);
    if !(zip && scan_lines && cfg!(target_endian = "little")) {
        return block.compress_to_chunk(headers);
    }
    let y = block.index.pixel_position.y() as i64 + header.own_attributes.layer_position.y() as i64;
    let y_coordinate = i32::try_from(y)
        .map_err(|_| exr::error::Error::Invalid("block position past the i32 range".into()))?;
    let deflated = deflate(&block.data);
    // As OpenEXR: a block that does not shrink is stored as it is (little-endian already).
    let compressed_pixels_le = if deflated.len() < block.data.len() {
        deflated
    } else {
        block.data
    };
    Ok(Chunk {
        layer_index: block.index.layer,
        compressed_block: CompressedBlock::ScanLine(CompressedScanLineBlock {
            y_coordinate,
            compressed_pixels_le,
        }),
    })
}

/// OpenEXR's ZIP stream of the little-endian bytes `data`: [`predict`], then zlib.
fn deflate(data: &[u8]) -> Vec<u8> {
    miniz_oxide::deflate::compress_to_vec_zlib(&predict(data), LEVEL)
}

/// OpenEXR's ZIP predictor: the even-indexed bytes, then the odd-indexed ones, each replaced
/// by its difference to the byte before it plus 128, mod 256 (the first kept as it is).
fn predict(data: &[u8]) -> Vec<u8> {
    let mut split: Vec<u8> = data
        .iter()
        .step_by(2)
        .chain(data.iter().skip(1).step_by(2))
        .copied()
        .collect();
    let mut previous = split.first().copied().unwrap_or(0);
    for byte in split.iter_mut().skip(1) {
        let current = *byte;
        *byte = current.wrapping_sub(previous).wrapping_add(128);
        previous = current;
    }
    split
}

#[cfg(test)]
mod tests {
    use super::*;
    use exr::prelude::*;

    /// The predictor on a small case worked by hand: bytes 10 20 30 40 50 split into 10 30 50
    /// and 20 40, then differences + 128: 10, 30−10+128 = 148, 148, 20−50+128 = 98, 148.
    #[test]
    fn the_predictor_splits_and_differences_as_openexr() {
        assert_eq!(predict(&[10, 20, 30, 40, 50]), vec![10, 148, 148, 98, 148]);
        // Wrapping: 0 after 255 is 0 − 255 + 128 = −127 ≡ 129.
        assert_eq!(predict(&[255, 0, 0]), vec![255, 129, 128]);
        assert_eq!(predict(&[]), Vec::<u8>::new());
    }

    /// Layers of every sample type the basis writes (f32, f16, u32), with smooth, noisy,
    /// constant and extreme values, a height that is not a multiple of the 16-line block, ZIP
    /// and ZIPS (one line per block), a layer of noise whose blocks do not shrink (so stored
    /// raw) and an RLE layer (`exr`'s own path). Read back by `exr`'s reader, an independent
    /// decoder of the format, every sample is the one written, bit for bit; so is every sample
    /// of `exr`'s own writer's file, the reference.
    #[test]
    fn a_written_image_reads_back_bit_for_bit() {
        let (width, height) = (37usize, 45usize);
        let n = width * height;
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut noise = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state as u32
        };
        let smooth: Vec<f32> = (0..n).map(|i| (i as f32 * 0.01).sin()).collect();
        let noisy: Vec<f32> = (0..n)
            .map(|_| f32::from_bits(noise() & 0x7f7f_ffff))
            .collect();
        let extreme: Vec<f32> = (0..n)
            .map(|i| [f32::MAX, f32::MIN_POSITIVE, -0.0, 1e-45][i % 4])
            .collect();
        let halves: Vec<f16> = (0..n).map(|i| f16::from_f32(i as f32 * 0.25)).collect();
        let counts: Vec<u32> = (0..n).map(|_| noise() % 7).collect();
        // The noise layer's first block (16 lines of one f32 channel) does not shrink, so its
        // blocks take the raw branch.
        let first: Vec<u8> = noisy[..16 * width]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        assert!(deflate(&first).len() >= first.len());
        let f32s = |v: &Vec<f32>| FlatSamples::F32(v.clone());
        // Per layer: its name, its compression and its channels.
        type Written<'n> = Vec<(&'n str, Compression, Vec<(&'n str, FlatSamples)>)>;
        let written: Written = vec![
            (
                "zip",
                Compression::ZIP16,
                vec![
                    ("a", f32s(&smooth)),
                    ("c", f32s(&extreme)),
                    ("d", FlatSamples::F16(halves.clone())),
                ],
            ),
            ("noise", Compression::ZIP16, vec![("b", f32s(&noisy))]),
            (
                "zips",
                Compression::ZIP1,
                vec![("n", FlatSamples::U32(counts)), ("z", f32s(&vec![0.0; n]))],
            ),
            (
                "rle",
                Compression::RLE,
                vec![("h", FlatSamples::F16(halves))],
            ),
        ];
        let bits = |samples: &FlatSamples| -> Vec<u32> {
            match samples {
                FlatSamples::F32(v) => v.iter().map(|x| x.to_bits()).collect(),
                FlatSamples::F16(v) => v.iter().map(|x| x.to_bits() as u32).collect(),
                FlatSamples::U32(v) => v.clone(),
            }
        };
        let expected: Vec<(String, Vec<u32>)> = written
            .iter()
            .flat_map(|(layer, _, channels)| {
                channels
                    .iter()
                    .map(move |(c, samples)| (format!("{layer}.{c}"), bits(samples)))
            })
            .collect();
        let layers: Vec<_> = written
            .into_iter()
            .map(|(name, compression, channels)| {
                let channels = channels
                    .into_iter()
                    .map(|(c, samples)| AnyChannel::new(Text::from(c), samples))
                    .collect();
                Layer::new(
                    (width, height),
                    LayerAttributes::named(Text::from(name)),
                    Encoding {
                        compression,
                        blocks: Blocks::ScanLines,
                        line_order: LineOrder::Increasing,
                    },
                    AnyChannels::sort(SmallVec::from_vec(channels)),
                )
            })
            .collect();
        let image = Image::from_layers(
            ImageAttributes::new(IntegerBounds::from_dimensions((width, height))),
            layers,
        );
        let mut ours = std::io::Cursor::new(Vec::new());
        write_image(&image, &mut ours).unwrap();
        let mut theirs = std::io::Cursor::new(Vec::new());
        image.write().to_buffered(&mut theirs).unwrap();
        let read = |bytes: Vec<u8>| -> Vec<(String, Vec<u32>)> {
            let image = read()
                .no_deep_data()
                .largest_resolution_level()
                .all_channels()
                .all_layers()
                .all_attributes()
                .from_buffered(std::io::Cursor::new(bytes))
                .unwrap();
            image
                .layer_data
                .iter()
                .flat_map(|layer| {
                    let name = layer.attributes.layer_name.as_ref().unwrap().to_string();
                    layer
                        .channel_data
                        .list
                        .iter()
                        .map(move |c| (format!("{name}.{}", c.name), bits(&c.sample_data)))
                })
                .collect()
        };
        assert_eq!(read(theirs.into_inner()), expected);
        assert_eq!(read(ours.into_inner()), expected);
    }
}
