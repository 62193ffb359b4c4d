//! Atomic SVG + PNG output: both images rendered in memory, written to `*.tmp`, then renamed.

use std::ffi::OsString;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::error::PlotError;
use crate::font::ensure_font;
use crate::model::{Figure, Layout, Panels, Written};
use crate::render::draw_layout;

impl Figure {
    /// Write `stem.svg` and `stem.png` atomically (each drawn to `*.tmp`, then renamed).
    ///
    /// `stem` is used verbatim plus the extension (`fig9_λ0.27` → `fig9_λ0.27.svg`); missing
    /// parent directories are created. On error no final file is created or replaced and no
    /// `.tmp` file is left behind.
    pub fn write(&self, stem: impl AsRef<Path>) -> Result<Written, PlotError> {
        write_layout(
            stem.as_ref(),
            Layout {
                rows: 1,
                cols: 1,
                figures: std::slice::from_ref(self),
            },
        )
    }
}

impl Panels {
    /// Write `stem.svg` and `stem.png` atomically, like [`Figure::write`].
    pub fn write(&self, stem: impl AsRef<Path>) -> Result<Written, PlotError> {
        write_layout(
            stem.as_ref(),
            Layout {
                rows: self.rows,
                cols: self.cols,
                figures: &self.figures,
            },
        )
    }
}

/// `stem` with `.ext` appended verbatim (no `with_extension`, stems may contain dots).
pub(crate) fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s: OsString = stem.as_os_str().to_owned();
    s.push(ext);
    PathBuf::from(s)
}

/// Render the layout to an SVG document in memory.
fn render_svg(layout: &Layout<'_>, path: &Path) -> Result<String, PlotError> {
    let size = layout.size();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw_layout(&root, layout).map_err(|message| PlotError::Draw {
            path: path.to_owned(),
            message,
        })?;
    }
    Ok(svg)
}

/// Render the layout to a PNG file image in memory.
fn render_png(layout: &Layout<'_>, path: &Path) -> Result<Vec<u8>, PlotError> {
    let (w, h) = layout.size();
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_layout(&root, layout).map_err(|message| PlotError::Draw {
            path: path.to_owned(),
            message,
        })?;
    }
    crate::png::encode_rgb8(w, h, &rgb).map_err(|message| PlotError::Draw {
        path: path.to_owned(),
        message,
    })
}

fn write_tmp(tmp: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    let io = |source| PlotError::Io {
        path: tmp.to_owned(),
        source,
    };
    let mut file = fs::File::create(tmp).map_err(io)?;
    file.write_all(bytes).map_err(io)?;
    file.sync_all().map_err(io)?;
    Ok(())
}

/// Validate, render both formats in memory, write `*.tmp` files, then rename them into place.
fn write_layout(stem: &Path, layout: Layout<'_>) -> Result<Written, PlotError> {
    let svg_path = with_suffix(stem, ".svg");
    let png_path = with_suffix(stem, ".png");
    layout.validate().map_err(|error| PlotError::Data {
        path: stem.to_owned(),
        error,
    })?;
    if !ensure_font() {
        return Err(PlotError::Font { path: png_path });
    }
    let svg = render_svg(&layout, &svg_path)?;
    let png = render_png(&layout, &png_path)?;

    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(|source| PlotError::Io {
            path: dir.to_owned(),
            source,
        })?;
    }
    let svg_tmp = with_suffix(&svg_path, ".tmp");
    let png_tmp = with_suffix(&png_path, ".tmp");
    let result = write_tmp(&svg_tmp, svg.as_bytes())
        .and_then(|()| write_tmp(&png_tmp, &png))
        .and_then(|()| {
            fs::rename(&svg_tmp, &svg_path).map_err(|source| PlotError::Io {
                path: svg_path.clone(),
                source,
            })
        })
        .and_then(|()| {
            fs::rename(&png_tmp, &png_path).map_err(|source| PlotError::Io {
                path: png_path.clone(),
                source,
            })
        });
    if result.is_err() {
        // Best effort: never leave temporary files behind.
        let _ = fs::remove_file(&svg_tmp);
        let _ = fs::remove_file(&png_tmp);
    }
    result.map(|()| Written {
        svg: svg_path,
        png: png_path,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Axis, Series};

    #[test]
    fn png_output_decodes_and_shows_text() {
        let fig = Figure::new("Title text", Axis::linear("x", "m"), Axis::linear("y", "s"))
            .with_series(Series::line("a", vec![0.0, 1.0], vec![0.0, 1.0]));
        assert!(ensure_font());
        let layout = Layout {
            rows: 1,
            cols: 1,
            figures: std::slice::from_ref(&fig),
        };
        let png = render_png(&layout, Path::new("t.png")).unwrap();
        let (w, h, px) = crate::png::tests::decode(&png);
        assert_eq!((w, h), (1000, 700));
        assert_eq!(&px[..3], &[255, 255, 255], "white background");
        // The title band holds dark, anti-aliased glyph pixels drawn with the embedded font.
        let band = &px[..40 * w as usize * 3];
        assert!(band.chunks(3).any(|p| p.iter().all(|&c| c < 80)));
        assert!(
            band.chunks(3)
                .any(|p| p.iter().all(|&c| c > 100 && c < 200))
        );
    }

    #[test]
    fn suffix_keeps_dots_in_stems() {
        assert_eq!(
            with_suffix(Path::new("a/fig9_λ0.27"), ".svg"),
            PathBuf::from("a/fig9_λ0.27.svg")
        );
    }
}
