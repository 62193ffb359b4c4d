//! PNG encoding of the rendered RGB buffer, by the `png` crate (image-rs), a well-kept encoder
//! in place of the hand-written one this crate had (its build cost is in
//! `docs/performance.md`). plotters' own PNG path picks the format from the file extension, so
//! it cannot write to `stem.png.tmp`: figures are rendered into memory and encoded here.

/// The eight bytes every PNG file starts with (PNG specification, §5.2).
pub const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

/// Encodes an 8-bit RGB image (`width × height × 3` bytes, rows top to bottom).
pub(crate) fn encode_rgb8(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(rgb.len() / 4 + 1024);
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(rgb).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

#[cfg(test)]
pub(crate) mod tests {
    /// Decodes an 8-bit RGB PNG: (width, height, pixels).
    pub(crate) fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
        let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
        let mut reader = decoder.read_info().expect("a PNG");
        let mut px = vec![0; reader.output_buffer_size().expect("a size")];
        let info = reader.next_frame(&mut px).expect("a frame");
        assert_eq!(info.color_type, png::ColorType::Rgb);
        px.truncate(info.buffer_size());
        (info.width, info.height, px)
    }

    /// What is encoded decodes to the same pixels (a gradient, every row filtered alike).
    #[test]
    fn an_image_round_trips() {
        let (w, h) = (37u32, 11u32);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
        let bytes = super::encode_rgb8(w, h, &rgb).unwrap();
        assert_eq!(&bytes[..8], &super::PNG_SIGNATURE);
        assert_eq!(decode(&bytes), (w, h, rgb));
    }
}
