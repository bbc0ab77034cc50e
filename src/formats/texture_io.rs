//! Texture images in: PNG and JPEG.
