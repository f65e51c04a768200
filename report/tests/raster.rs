//! The PNG copies of the report's figures: size, opacity and text set in
//! the embedded font (without a font resvg draws no glyphs at all).

fn decode(png: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut reader = png::Decoder::new(std::io::Cursor::new(png))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Dark pixels (all channels below 128) in the given pixel rectangle.
fn dark(w: u32, rgb: &[u8], x: std::ops::Range<u32>, y: std::ops::Range<u32>) -> usize {
    y.flat_map(|r| x.clone().map(move |c| (r * w + c) as usize * 3))
        .filter(|&i| rgb[i..i + 3].iter().all(|&v| v < 128))
        .count()
}

#[test]
fn text_is_drawn_with_the_embedded_font_on_white() {
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="60" font-family="sans-serif" font-size="20"><text x="10" y="30">AIM 6.1</text></svg>"#;
    let (w, h, rgb) = decode(&report::raster::png(svg).unwrap());
    assert_eq!((w, h), (300, 90), "1.5x the SVG size");
    // Glyphs where the text is, white elsewhere.
    let ink = dark(w, &rgb, 15..150, 15..50);
    assert!(ink > 200, "{ink} dark pixels in the text");
    assert_eq!(dark(w, &rgb, 200..300, 60..90), 0, "background");
    assert!(rgb[..3].iter().all(|&v| v == 255), "white, not transparent");
    // The same SVG without text has no ink.
    let blank = r#"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="60"></svg>"#;
    let (w, _, rgb) = decode(&report::raster::png(blank).unwrap());
    assert_eq!(dark(w, &rgb, 0..300, 0..90), 0);
}

#[test]
fn an_unreadable_svg_is_an_error_not_a_panic() {
    let e = report::raster::png("<svg").unwrap_err();
    assert!(matches!(e, report::raster::RasterError::Svg(_)), "{e:?}");
    assert!(e.to_string().contains("SVG not readable"), "{e}");
}
