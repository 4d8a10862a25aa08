//! Writing a canvas as PNG: indexed (a palette of at most 256 colours) where the picture has
//! so few colours, as silo panels with hard-edged beans do, else 8-bit RGB; best compression
//! either way, to keep figures small.

use super::draw::Canvas;
use std::collections::HashMap;
use std::path::Path;

/// The PNG bytes of a canvas.
pub fn encode(c: &Canvas) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, c.size.0, c.size.1);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::High);
    let data = match palette(&c.rgb) {
        Some((pal, idx)) => {
            enc.set_color(png::ColorType::Indexed);
            enc.set_palette(pal);
            idx
        }
        None => {
            enc.set_color(png::ColorType::Rgb);
            c.rgb.clone()
        }
    };
    let mut w = enc.write_header().map_err(|e| e.to_string())?;
    w.write_image_data(&data).map_err(|e| e.to_string())?;
    w.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

/// Writes a canvas to `path` as PNG, making its folder; returns the file's size (bytes).
pub fn write(c: &Canvas, path: &Path) -> Result<usize, String> {
    let bytes = encode(c).map_err(|e| format!("cannot encode {}: {e}", path.display()))?;
    if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
    }
    std::fs::write(path, &bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(bytes.len())
}

/// The palette (RGB triples) and per-pixel indices, or None past 256 colours.
fn palette(rgb: &[u8]) -> Option<(Vec<u8>, Vec<u8>)> {
    let mut index: HashMap<[u8; 3], u8> = HashMap::new();
    let mut pal = Vec::new();
    let mut idx = Vec::with_capacity(rgb.len() / 3);
    for px in rgb.chunks_exact(3) {
        let key = [px[0], px[1], px[2]];
        let i = match index.get(&key) {
            Some(&i) => i,
            None => {
                if index.len() == 256 {
                    return None;
                }
                let i = index.len() as u8;
                index.insert(key, i);
                pal.extend_from_slice(&key);
                i
            }
        };
        idx.push(i);
    }
    Some((pal, idx))
}
