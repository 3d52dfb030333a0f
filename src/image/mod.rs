//! A linear RGB f32 image, `data[[y, x, c]]`, row 0 at the top; and the buffers that images
//! (output images and basis images alike) are allocated in (`buffer.rs`: huge pages).

pub mod buffer;
pub mod texture;

use ndarray::Array3;

#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub data: Array3<f32>,
}

impl Image {
    /// A black image, in huge pages ([`buffer`]: a relight streams into it).
    pub fn new(width: u32, height: u32) -> Self {
        let shape = (height as usize, width as usize, 3);
        Image {
            data: Array3::from_shape_vec(shape, buffer::zeroed(shape.0 * shape.1 * 3))
                .expect("height × width × 3 values"),
        }
    }

    pub fn width(&self) -> u32 {
        self.data.dim().1 as u32
    }

    pub fn height(&self) -> u32 {
        self.data.dim().0 as u32
    }

    /// Pixel (x, y) as [r, g, b].
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 3] {
        let (x, y) = (x as usize, y as usize);
        [
            self.data[[y, x, 0]],
            self.data[[y, x, 1]],
            self.data[[y, x, 2]],
        ]
    }

    /// The interleaved RGB values, row by row.
    pub fn as_slice(&self) -> &[f32] {
        self.data
            .as_slice()
            .expect("Image is created in standard layout")
    }

    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        self.data
            .as_slice_mut()
            .expect("Image is created in standard layout")
    }
}
