//! STL files, the triangle meshes CAD programs and LIGGGHTS users bring: read, binary or
//! ASCII, and written (ASCII or binary) for the shipped meshes and the tests. The reader keeps
//! the file's own units and its vertex order; the file's facet normals are not read (a mesh
//! wall is touched on either side, [`super::mesh`]).
//!
//! Binary: an 80-byte header, a little-endian u32 triangle count, then per triangle 12 f32
//! (normal, three vertices) and a u16. A file whose length is 84 + 50 x count is binary even
//! when its header begins with `solid` (some exporters write that); otherwise a file beginning
//! with `solid` is read as ASCII: `facet normal .. outer loop vertex .. x3 endloop endfacet`,
//! one or more solids.

use std::path::Path;

/// A triangle's three corners, in the file's units and order.
pub type Triangle = [[f64; 3]; 3];

/// The triangles of the STL file at `path`.
pub fn read(path: &Path) -> Result<Vec<Triangle>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse(&bytes)
}

/// The triangles of an STL file's bytes.
pub fn parse(bytes: &[u8]) -> Result<Vec<Triangle>, String> {
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if count.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
            return Ok(parse_binary(bytes, count));
        }
    }
    // What a binary file of this header would be, for the messages.
    let binary = (bytes.len() >= 84).then(|| {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        format!(
            "as binary STL its header counts {count} triangles, {} bytes, but the file has {} (cut short?)",
            84 + 50 * count,
            bytes.len()
        )
    });
    let head = bytes.iter().skip_while(|b| b.is_ascii_whitespace());
    if head.take(5).copied().eq(*b"solid") {
        let text = std::str::from_utf8(bytes).map_err(|e| {
            format!(
                "begins with `solid` but is not text ({e}); {}",
                binary.clone().unwrap_or_default()
            )
        })?;
        return parse_ascii(text);
    }
    Err(format!(
        "not an STL file: neither text beginning with `solid` nor binary{}",
        binary.map(|b| format!(": {b}")).unwrap_or_else(|| format!(
            " ({} bytes, under the 84 of a binary header)",
            bytes.len()
        ))
    ))
}

/// A binary file of `count` triangles (its length checked).
fn parse_binary(bytes: &[u8], count: usize) -> Vec<Triangle> {
    let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    (0..count)
        .map(|t| {
            // After the normal (12 bytes): three vertices of three f32.
            let o = 84 + 50 * t + 12;
            let v = |k: usize| {
                let p = o + 12 * k;
                [f(p) as f64, f(p + 4) as f64, f(p + 8) as f64]
            };
            [v(0), v(1), v(2)]
        })
        .collect()
}

/// An ASCII file, line by line: `solid [name]`, then per facet `facet normal nx ny nz`,
/// `outer loop`, three `vertex x y z`, `endloop`, `endfacet`, and `endsolid [name]`; one or
/// more solids. An error names the line.
fn parse_ascii(text: &str) -> Result<Vec<Triangle>, String> {
    let mut out = Vec::new();
    // What the next line must begin with: the keyword expected and, within a facet, the
    // vertices read so far.
    #[derive(PartialEq)]
    enum At {
        Solid,
        Facet,
        Outer,
        Vertex(usize),
        EndLoop,
        EndFacet,
    }
    let mut at = At::Solid;
    let mut tri = [[0.0; 3]; 3];
    let mut last = 0;
    for (l, s) in text.lines().enumerate() {
        let line = l + 1;
        let mut w = s.split_whitespace();
        let Some(key) = w.next() else { continue };
        last = line;
        let key = key.to_ascii_lowercase();
        let want = match at {
            At::Solid => "solid",
            At::Facet => "facet` or `endsolid",
            At::Outer => "outer loop",
            At::Vertex(_) => "vertex",
            At::EndLoop => "endloop",
            At::EndFacet => "endfacet",
        };
        let coords = |w: &mut std::str::SplitWhitespace| -> Result<[f64; 3], String> {
            let mut c = [0.0; 3];
            for x in c.iter_mut() {
                let s = w
                    .next()
                    .ok_or(format!("line {line}: three coordinates expected"))?;
                *x = s
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("line {line}: `{s}` is not a coordinate"))?;
            }
            Ok(c)
        };
        at = match (&at, key.as_str()) {
            (At::Solid, "solid") => At::Facet,
            (At::Facet, "endsolid") => At::Solid,
            (At::Facet, "facet") => {
                // (The normal's numbers are not read: some exporters write nan for slivers.)
                if !w.next().is_some_and(|n| n.eq_ignore_ascii_case("normal")) {
                    return Err(format!("line {line}: `facet normal nx ny nz` expected"));
                }
                At::Outer
            }
            (At::Outer, "outer") => At::Vertex(0),
            (At::Vertex(k), "vertex") => {
                tri[*k] = coords(&mut w)?;
                if *k == 2 {
                    At::EndLoop
                } else {
                    At::Vertex(k + 1)
                }
            }
            (At::EndLoop, "endloop") => At::EndFacet,
            (At::EndFacet, "endfacet") => {
                out.push(tri);
                At::Facet
            }
            _ => return Err(format!("line {line}: `{key}` where `{want}` was expected")),
        };
    }
    if at != At::Solid {
        return Err(format!(
            "line {last}: the file ends inside a solid (no `endsolid`)"
        ));
    }
    if out.is_empty() {
        return Err("the file holds no facet".into());
    }
    Ok(out)
}

/// The triangles as an ASCII STL solid named `name`, each facet with its normal (from its
/// vertex order, right-handed).
pub fn write_ascii(name: &str, tris: &[Triangle]) -> String {
    let mut s = format!("solid {name}\n");
    for t in tris {
        let n = normal(t);
        s.push_str(&format!(
            "  facet normal {:e} {:e} {:e}\n    outer loop\n",
            n[0], n[1], n[2]
        ));
        for v in t {
            s.push_str(&format!("      vertex {:e} {:e} {:e}\n", v[0], v[1], v[2]));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str(&format!("endsolid {name}\n"));
    s
}

/// The triangles as a binary STL file (coordinates rounded to f32).
pub fn write_binary(tris: &[Triangle]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b[..15].copy_from_slice(b"siloflow binary");
    b.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        let n = normal(t);
        for c in n.iter().chain(t.iter().flatten()) {
            b.extend((*c as f32).to_le_bytes());
        }
        b.extend([0u8; 2]);
    }
    b
}

/// The unit normal of a triangle from its vertex order (zero for a triangle without area).
fn normal(t: &Triangle) -> [f64; 3] {
    let (a, b, c) = (t[0], t[1], t[2]);
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 {
        n.map(|c| c / len)
    } else {
        [0.0; 3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two() -> Vec<Triangle> {
        vec![
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[1.0, 0.0, 0.0], [1.0, 1.0, 0.5], [0.0, 1.0, 0.0]],
        ]
    }

    #[test]
    fn ascii_and_binary_read_back() {
        let t = two();
        assert_eq!(parse(write_ascii("plate", &t).as_bytes()).unwrap(), t);
        // (The coordinates are exact in f32.)
        assert_eq!(parse(&write_binary(&t)).unwrap(), t);
        // A binary file whose header begins with "solid", as some exporters write.
        let mut b = write_binary(&t);
        b[..6].copy_from_slice(b"solid ");
        assert_eq!(parse(&b).unwrap(), t);
        // Two solids, names of several words, upper case.
        let two_solids = format!(
            "{}{}",
            write_ascii("part one", &t[..1]),
            write_ascii("two", &t[1..]).to_uppercase()
        );
        assert_eq!(parse(two_solids.as_bytes()).unwrap(), t);
    }

    #[test]
    fn bad_files_name_the_line() {
        let good = write_ascii("p", &two());
        let bad = good.replacen("vertex 1e0", "vertex one", 1);
        let e = parse(bad.as_bytes()).unwrap_err();
        assert!(e.contains("line 5") && e.contains("`one`"), "{e}");
        // Cut after a whole line, inside the second facet.
        let cut: String = good.lines().take(10).map(|l| format!("{l}\n")).collect();
        let e = parse(cut.as_bytes()).unwrap_err();
        assert!(e.contains("ends inside"), "{e}");
        let e = parse(b"hello").unwrap_err();
        assert!(e.contains("not an STL file"), "{e}");
        // A binary file cut short says so, with its header's count.
        let b = write_binary(&two());
        let e = parse(&b[..b.len() - 7]).unwrap_err();
        assert!(
            e.contains("counts 2 triangles, 184 bytes") && e.contains("177"),
            "{e}"
        );
        // A facet normal of nan (a sliver's, as some exporters write) is not read.
        let nan = good.replacen("facet normal 0e0 0e0 1e0", "facet normal nan nan nan", 1);
        assert_eq!(parse(nan.as_bytes()).unwrap(), two());
        let e = parse(b"solid empty\nendsolid empty\n").unwrap_err();
        assert!(e.contains("no facet"), "{e}");
    }
}
