//! Help texts and messages built from the library's format table ([`curvkit::io::FORMATS`]), so
//! that the extensions the command lists are exactly those it accepts.

use curvkit::io::{FORMATS, Format, Representation, extension_list, extensions};

/// `.a, .b, .c`: the extensions of the formats `keep` selects, in table order.
pub fn list(keep: impl Fn(&Format) -> bool) -> String {
    extension_list(&extensions(keep))
}

/// Formats that read as `representation`.
pub fn reads_as(representation: Representation) -> impl Fn(&Format) -> bool {
    move |f| f.representation() == Some(representation)
}

/// Formats with a reader.
pub fn readable(f: &Format) -> bool {
    f.reader.is_some()
}

/// Formats a curvature field can be written in.
pub fn field_writable(f: &Format) -> bool {
    f.writers.field.is_some()
}

/// Formats a point cloud with normals can be written in.
pub fn points_writable(f: &Format) -> bool {
    f.writers.points.is_some()
}

/// Formats a triangle mesh (vertices and faces only) can be written in.
pub fn mesh_writable(f: &Format) -> bool {
    f.writers.mesh.is_some()
}

/// Formats a level-set grid can be written in.
pub fn level_set_writable(f: &Format) -> bool {
    f.writers.level_set.is_some()
}

/// The point-cloud formats as an input's help names them: text formats, then PLY vertices.
fn point_cloud_inputs() -> String {
    format!(
        "{}; {} vertices with --points",
        list(reads_as(Representation::PointCloud)),
        list(reads_as(Representation::MeshOrPoints))
    )
}

/// Help of `curvkit curvature`'s INPUT.
pub fn curvature_input_help() -> String {
    format!(
        "Input surface: a level-set grid ({}), a triangle mesh ({}) or a point cloud ({}).",
        list(reads_as(Representation::LevelSet)),
        list(|f| f.reader.and_then(|r| r.mesh()).is_some()),
        point_cloud_inputs()
    )
}

/// Help of `curvkit normals`' INPUT.
pub fn normals_input_help() -> String {
    format!("Input point cloud ({}).", point_cloud_inputs())
}

/// Help of `curvkit curvature -o`.
pub fn curvature_output_help() -> String {
    format!(
        "Output file ({}): one point per surface sample with every curvature field (VTK point \
         data, PLY vertex properties), and the triangles for mesh input.",
        list(field_writable)
    )
}

/// One-line description of `curvkit normals`.
pub fn normals_about() -> String {
    format!(
        "Estimate oriented normals of a point cloud and write them ({}).",
        list(points_writable)
    )
}

/// Help of `curvkit normals -o`.
pub fn normals_output_help() -> String {
    format!(
        "Output ({}): the points with their normals, plus SurfaceVariation where the format \
         holds per-point fields (not text) and Quality in VTK files.",
        list(points_writable)
    )
}

/// One-line description of `curvkit shape`.
pub fn shape_about() -> String {
    format!(
        "Write an analytic shape as a level-set grid ({}), to test estimators against exact \
         curvature; the shapes with sharp features also as a mesh ({}) or points ({}).",
        list(level_set_writable),
        list(mesh_writable),
        list(points_writable)
    )
}

/// Help of `curvkit shape -o`; `array` is the name given to the level-set array.
pub fn shape_output_help(array: &str) -> String {
    let named: Vec<String> = FORMATS
        .iter()
        .filter(|f| level_set_writable(f))
        .map(|f| format!(".{} ({})", f.extensions[0], f.name))
        .collect();
    format!(
        "Output file: {}; the array is named `{array}` where the format names arrays. The \
         shapes with sharp features also write meshes ({}) and point clouds ({}); see --as.",
        named.join(" or "),
        list(mesh_writable),
        list(points_writable)
    )
}

/// The "Input formats, by extension" block of `curvkit curvature --help`: one entry per readable
/// format, its extensions, what it reads as and the table's description, wrapped like the
/// hand-written parts of the help.
pub fn input_formats_block() -> String {
    let mut block = String::from("Input formats, by extension:\n");
    for format in FORMATS.iter().filter(|f| readable(f)) {
        let what = match format.representation() {
            Some(Representation::LevelSet) => "level-set grid",
            Some(Representation::TriangleMesh) => "triangle mesh",
            Some(Representation::PointCloud) => "point cloud",
            Some(Representation::MeshOrPoints) => "triangle mesh, or a point cloud with --points",
            None => continue,
        };
        let extensions: Vec<String> = format.extensions.iter().map(|e| format!(".{e}")).collect();
        let head = format!("  {}  ", extensions.join(" "));
        let text = format!("{what}: {}.", format.description);
        block.push_str(&wrap(&head, &text));
    }
    block
}

/// The "Quality bits" block of `curvkit curvature --help`, from the library's tables of bits:
/// each name with its value, whether it makes the sample invalid (its values zeroed and left out
/// of the statistics) or is a warning, and what it means.
pub fn quality_bits_block() -> String {
    let mut block =
        String::from("Quality bits (point data Quality, the sum of the set values; 0 = good):\n");
    for ((bit, name), (_, meaning)) in curvkit::Quality::NAMES
        .iter()
        .zip(curvkit::Quality::MEANINGS)
    {
        let kind = if curvkit::Quality::INVALID.contains(*bit) {
            "invalid (values zeroed, left out of the statistics)"
        } else {
            "warning (values kept)"
        };
        let head = format!("  {:<26} {:>5}  ", name, bit.bits());
        block.push_str(&wrap(&head, &format!("{kind}: {meaning}.")));
    }
    block
}

/// Widest line of the generated help, as the hand-wrapped parts are.
const WIDTH: usize = 96;
/// Indent of a wrapped entry's further lines.
const INDENT: &str = "        ";

/// `text` after `head`, broken at spaces into lines of at most [`WIDTH`] characters (a longer
/// word stays whole), further lines indented by [`INDENT`].
fn wrap(head: &str, text: &str) -> String {
    let mut out = String::new();
    let mut line = head.to_string();
    let mut empty = true;
    for word in text.split_whitespace() {
        if !empty && line.chars().count() + 1 + word.chars().count() > WIDTH {
            out.push_str(line.trim_end());
            out.push('\n');
            line = INDENT.to_string();
            empty = true;
        }
        if !empty {
            line.push(' ');
        }
        line.push_str(word);
        empty = false;
    }
    out.push_str(line.trim_end());
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_formats_block_lists_every_readable_extension_within_the_width() {
        let block = input_formats_block();
        for ext in extensions(readable) {
            assert!(block.contains(&format!(".{ext}")), "{block}");
        }
        assert!(block.lines().all(|l| l.chars().count() <= WIDTH), "{block}");
    }

    #[test]
    fn the_quality_block_explains_every_bit_within_the_width() {
        let block = quality_bits_block();
        let flat = block.split_whitespace().collect::<Vec<_>>().join(" ");
        for ((bit, name), (_, meaning)) in curvkit::Quality::NAMES
            .iter()
            .zip(curvkit::Quality::MEANINGS)
        {
            assert!(flat.contains(&format!("{name} {} ", bit.bits())), "{block}");
            assert!(flat.contains(meaning), "{name}: {block}");
        }
        assert!(block.lines().all(|l| l.chars().count() <= WIDTH), "{block}");
    }

    #[test]
    fn wrapping_breaks_at_spaces_and_indents() {
        let text = "word ".repeat(40);
        let wrapped = wrap("  .x  ", &text);
        let lines: Vec<&str> = wrapped.lines().collect();
        assert!(lines.len() > 1 && lines[0].starts_with("  .x  word"));
        assert!(lines[1..].iter().all(|l| l.starts_with(INDENT)));
        assert_eq!(wrapped.split_whitespace().count(), 41);
    }
}
