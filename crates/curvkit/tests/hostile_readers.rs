//! Hostile inputs of issue 16 for the readers, each regenerated here: a bound checked before
//! allocating or looping, a clear short error, or a result equal to the benign path's.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use curvkit::io::mesh_formats::read_mesh;
use curvkit::io::point_formats::read_point_cloud;
use curvkit::io::stl::{WeldTolerance, parse_stl};
use curvkit::io::vtk::{MAX_VTK_VALUES, parse_image_data};
use curvkit::io::{LevelSetReadOptions, npy, ply, read_level_set};
use curvkit::surface::level_set::{DenseGrid3, MIN_SPACING, SparseGrid3};
use curvkit::surface::mesh::weld_vertices;
use curvkit::{Error, Vec3};

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("curvkit-hostile-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A `.vti` of one zlib-compressed appended array `phi` of type `ty`, cut into blocks of
/// `block_size` bytes, over extent `0..n-1` per axis of `dims`.
fn compressed_vti(dims: [usize; 3], ty: &str, data: &[u8], block_size: usize) -> Vec<u8> {
    let blocks: Vec<&[u8]> = data.chunks(block_size).collect();
    let last = data.len() % block_size;
    compressed_vti_from_blocks(dims, ty, &blocks_of(&blocks), block_size, last)
}

/// zlib blocks of `blocks` at the best compression, as a hostile file's maker would choose.
fn blocks_of(blocks: &[&[u8]]) -> Vec<Vec<u8>> {
    blocks
        .iter()
        .map(|b| {
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
            z.write_all(b).unwrap();
            z.finish().unwrap()
        })
        .collect()
}

fn compressed_vti_from_blocks(
    dims: [usize; 3],
    ty: &str,
    blocks: &[Vec<u8>],
    block_size: usize,
    last_size: usize,
) -> Vec<u8> {
    let [x, y, z] = dims.map(|n| n - 1);
    let mut out = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n\
         <ImageData WholeExtent=\"0 {x} 0 {y} 0 {z}\" Origin=\"0 0 0\" Spacing=\"1 1 1\">\n\
         <Piece Extent=\"0 {x} 0 {y} 0 {z}\"><PointData Scalars=\"phi\">\n\
         <DataArray type=\"{ty}\" Name=\"phi\" format=\"appended\" offset=\"0\"/>\n\
         </PointData></Piece></ImageData>\n<AppendedData encoding=\"raw\">\n_"
    )
    .into_bytes();
    let mut words = vec![blocks.len() as u64, block_size as u64, last_size as u64];
    words.extend(blocks.iter().map(|b| b.len() as u64));
    for w in words {
        out.extend_from_slice(&w.to_le_bytes());
    }
    for b in blocks {
        out.extend_from_slice(b);
    }
    out.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    out
}

#[test]
fn compressed_int8_vti_beyond_the_value_cap_is_refused_before_decoding() {
    // 700³ Int8 zeros: 343 MB inflated, 2.7 GB as f64, from a file of about 1 MB. One block
    // compressed once and repeated keeps the test cheap.
    let dims = [700usize, 700, 700];
    let total: usize = dims.iter().product();
    assert!(total > MAX_VTK_VALUES);
    let block_size = 1 << 15;
    let one = blocks_of(&[&vec![0u8; block_size]]).remove(0);
    let count = total.div_ceil(block_size);
    let blocks = vec![one.clone(); count];
    let last = total - (count - 1) * block_size;
    let mut blocks = blocks;
    *blocks.last_mut().unwrap() = blocks_of(&[&vec![0u8; last]]).remove(0);
    let bytes = compressed_vti_from_blocks(dims, "Int8", &blocks, block_size, last);
    assert!(bytes.len() < 2 << 20, "{}", bytes.len());
    let e = parse_image_data(&bytes).unwrap_err();
    let message = e.to_string();
    assert!(matches!(e, Error::Unsupported(_)), "{message}");
    assert!(
        message.contains("343000000 values") && message.contains("GiB as f64"),
        "{message}"
    );
}

#[test]
fn compressed_arrays_decode_exactly_through_the_block_buffer_and_the_byte_fallback() {
    let dims = [5usize, 4, 3];
    let n: usize = dims.iter().product();
    let int8: Vec<u8> = (0..n).map(|i| (i as i8).wrapping_mul(37) as u8).collect();
    let expected: Vec<f64> = int8.iter().map(|&b| f64::from(b as i8)).collect();
    for block_size in [7usize, 16, 1 << 15] {
        let image = parse_image_data(&compressed_vti(dims, "Int8", &int8, block_size)).unwrap();
        assert_eq!(
            image.point_data[0].values, expected,
            "block size {block_size}"
        );
    }
    // Int16 values cut by a 5-byte block size take the inflate-all-then-convert path.
    let int16: Vec<i16> = (0..n as i16).map(|i| i * -301).collect();
    let bytes: Vec<u8> = int16.iter().flat_map(|v| v.to_le_bytes()).collect();
    for block_size in [5usize, 8] {
        let image = parse_image_data(&compressed_vti(dims, "Int16", &bytes, block_size)).unwrap();
        let back: Vec<f64> = int16.iter().map(|&v| f64::from(v)).collect();
        assert_eq!(image.point_data[0].values, back, "block size {block_size}");
    }
    let grid = parse_image_data(&compressed_vti(dims, "Int8", &int8, 16))
        .unwrap()
        .into_dense_grid3(None)
        .unwrap();
    assert_eq!(grid.values(), expected.as_slice());
}

#[test]
fn vti_extent_whose_point_count_overflows_is_an_error() {
    let big = 1i64 << 40;
    let xml = format!(
        "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 {big} 0 {big} 0 {big}\">\
         <Piece><PointData><DataArray type=\"Float64\" Name=\"phi\">0</DataArray></PointData>\
         </Piece></ImageData></VTKFile>"
    );
    let message = parse_image_data(xml.as_bytes()).unwrap_err().to_string();
    assert!(
        message.contains("more than memory can address"),
        "{message}"
    );
}

fn npy_bytes(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
    let header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}\n");
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    out
}

#[test]
fn npy_zero_axis_beside_huge_axes_is_an_error_not_a_hang() {
    let max = u64::MAX;
    let forged = npy_bytes("<f8", &format!("(0, {max}, {max})"), &[]);
    let message = npy::parse_npy(&forged).unwrap_err().to_string();
    assert!(message.contains("more elements than memory"), "{message}");
    let empty = npy::parse_npy(&npy_bytes("<f8", "(0, 4, 4)", &[])).unwrap();
    let e = empty
        .to_dense_grid3(Vec3::zeros(), 1.0, npy::AxisOrder::Xyz)
        .unwrap_err();
    assert!(matches!(e, Error::Empty(_)), "{e}");
}

#[test]
fn ply_counts_beyond_what_the_body_holds_are_refused_before_looping() {
    let max = u64::MAX;
    let ascii = format!(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
         property float z\nelement junk {max}\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
    );
    let message = ply::parse_ply(ascii.as_bytes()).unwrap_err().to_string();
    assert!(
        message.contains("declares") && message.contains("lines"),
        "{message}"
    );
    let binary = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n\
         property float y\nproperty float z\nelement face 1000000000\n\
         property list uchar int vertex_indices\nend_header\n";
    let mut bytes = binary.as_bytes().to_vec();
    bytes.extend_from_slice(&[0u8; 12]);
    bytes.extend_from_slice(&[3, 0, 0, 0, 0]);
    let message = ply::parse_ply(&bytes).unwrap_err().to_string();
    assert!(message.contains("cannot hold them"), "{message}");
}

#[test]
fn ply_header_longer_than_the_limit_says_so() {
    let mut header = String::from("ply\nformat ascii 1.0\n");
    while header.len() <= 1 << 20 {
        header.push_str("comment padding padding padding padding padding padding\n");
    }
    header.push_str("element vertex 0\nend_header\n");
    let message = ply::parse_ply(header.as_bytes()).unwrap_err().to_string();
    assert!(message.contains("longer than the 1 MiB"), "{message}");
}

#[test]
fn vti_with_200k_attributes_is_refused_quickly() {
    let attributes: String = (0..200_000).map(|i| format!(" a{i}=\"{i}\"")).collect();
    let xml = format!("<VTKFile type=\"ImageData\"{attributes}></VTKFile>");
    let message = parse_image_data(xml.as_bytes()).unwrap_err().to_string();
    assert!(message.contains("more than 256 attributes"), "{message}");
}

fn binary_stl(corners: &[[f32; 3]]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out.extend_from_slice(&((corners.len() / 3) as u32).to_le_bytes());
    for tri in corners.chunks(3) {
        out.extend_from_slice(&[0u8; 12]);
        for c in tri {
            for v in c {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

/// ASCII STL (whose coordinates parse as f64) of `n` triangles whose corners all lie within a
/// few hundred f64 ulps of (1, 1, 1).
fn tiny_ascii_stl(n: usize) -> Vec<u8> {
    let ulp = f64::EPSILON;
    let at = |i: usize, j: usize| {
        [
            1.0 + (i % 300) as f64 * ulp,
            1.0 + (j % 300) as f64 * ulp,
            1.0,
        ]
    };
    let mut out = String::from("solid tiny\n");
    for t in 0..n {
        let (i, j) = (t / 2 % 300, t / 600);
        let corners = if t % 2 == 0 {
            [at(i, j), at(i + 1, j), at(i, j + 1)]
        } else {
            [at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]
        };
        out.push_str("facet normal 0 0 1\nouter loop\n");
        for [x, y, z] in corners {
            out.push_str(&format!("vertex {x:e} {y:e} {z:e}\n"));
        }
        out.push_str("endloop\nendfacet\n");
    }
    out.push_str("endsolid tiny\n");
    out.into_bytes()
}

#[test]
fn welding_below_the_coordinate_resolution_is_exact_and_linear() {
    // Before, every corner fell into one saturated hash cell: quadratic (20k triangles took
    // 3.8 s), minutes at this size.
    let bytes = tiny_ascii_stl(100_000);
    let exact = parse_stl(&bytes, WeldTolerance::Exact).unwrap();
    assert!(
        exact.positions.len() < exact.corners / 2,
        "{}",
        exact.positions.len()
    );
    for weld in [
        WeldTolerance::default(),
        WeldTolerance::Absolute(1e-300),
        WeldTolerance::Relative(1e-300),
    ] {
        let welded = parse_stl(&bytes, weld).unwrap();
        assert_eq!(welded, exact, "{weld:?}");
    }
    // A tolerance the coordinates resolve still merges near-duplicates.
    let p = vec![Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0 + 1e-9, 2.0, 3.0)];
    let (welded, _) = weld_vertices(&p, &[], 1e-6).unwrap();
    assert_eq!(welded.len(), 1);
}

#[test]
fn non_finite_coordinates_name_the_facet_or_vertex() {
    let mut corners = vec![[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    corners.extend([
        [0.0f32, 0.0, 1.0],
        [f32::INFINITY, 0.0, 0.0],
        [0.0, 1.0, 1.0],
    ]);
    let message = parse_stl(&binary_stl(&corners), WeldTolerance::default())
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("corner 2 of facet 2") && !message.contains("weld_tolerance"),
        "{message}"
    );
    let dir = temp_dir("nonfinite");
    let files = [
        (
            "m.obj",
            "v 0 0 0\nv 1 0 0\nv inf 1 0\nf 1 2 3\n".to_string(),
        ),
        (
            "m.off",
            "OFF\n3 1 0\n0 0 0\n1 0 0\n0 NaN 0\n3 0 1 2\n".to_string(),
        ),
        (
            "m.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
             end_header\n0 0 0\n1 0 0\n0 1 -inf\n3 0 1 2\n"
                .to_string(),
        ),
    ];
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let message = read_mesh(&path, WeldTolerance::default())
            .and_then(|m| m.into_mesh())
            .unwrap_err()
            .to_string();
        assert!(message.contains("vertex 2"), "{name}: {message}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every message is one line of at most this many bytes, whatever the input.
const SHORT_LINE: usize = 300;

fn assert_short(name: &str, message: &str) {
    assert!(
        message.len() <= SHORT_LINE && !message.contains(['\n', '\r', '\0']),
        "{name}: {} bytes: {:?}",
        message.len(),
        &message[..message.len().min(400)]
    );
}

fn read_any(path: &Path) -> String {
    let ext = path.extension().unwrap().to_str().unwrap();
    let options = LevelSetReadOptions {
        npy_spacing: Some(1.0),
        ..LevelSetReadOptions::default()
    };
    let result = match ext {
        "vti" | "npy" => read_level_set(path, &options).map(drop),
        "xyz" | "csv" | "pts" => read_point_cloud(path).map(drop),
        _ => read_mesh(path, WeldTolerance::default()).and_then(|m| m.into_mesh().map(drop)),
    };
    result.unwrap_err().to_string()
}

#[test]
fn ten_megabytes_of_nul_bytes_give_a_short_message_in_every_reader() {
    let dir = temp_dir("nul");
    let nul = vec![0u8; 10 << 20];
    let mut junk = b"solid x\n".to_vec();
    junk.extend_from_slice(&nul);
    for name in [
        "n.xyz", "n.csv", "n.pts", "n.obj", "n.off", "n.ply", "n.stl", "n.vti", "n.npy",
    ] {
        let path = dir.join(name);
        std::fs::write(&path, &nul).unwrap();
        assert_short(name, &read_any(&path));
    }
    // Long tokens inside an otherwise well-formed file are cut too.
    let long = "x".repeat(1 << 20);
    let cases = [
        ("t.obj", format!("v 0 0 0\nf 1 {long} 2\n")),
        ("t.off", format!("{long}\n")),
        ("t.xyz", format!("0 0 0\n1 {long} 2\n")),
        (
            "t.ply",
            format!("ply\nformat ascii 1.0\n{long}\nend_header\n"),
        ),
        ("t.vti", format!("<VTKFile type=\"{long}\"></VTKFile>")),
        ("t.stl", String::from_utf8(junk.clone()).unwrap()),
    ];
    for (name, text) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        assert_short(name, &read_any(&path));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn text_files_under_the_wrong_extension_say_what_they_are_not() {
    let dir = temp_dir("renamed");
    let prose = "Dear reader,\nthis is a letter, not a mesh.\n";
    for (name, expected) in [
        ("letter.obj", "not an OBJ file"),
        ("letter.off", "not an OFF file"),
        ("letter.xyz", "neither numbers nor a header"),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, prose).unwrap();
        let message = read_any(&path);
        assert!(
            message.contains(expected) && message.contains("`Dear reader,`"),
            "{name}: {message}"
        );
        assert!(message.contains("line 1"), "{name}: {message}");
    }
    let path = dir.join("late.xyz");
    std::fs::write(&path, "0 0 0\n1 0 0\n1 1 zero\n").unwrap();
    let message = read_any(&path);
    assert!(
        message.contains("`zero`") && message.contains("line 3"),
        "{message}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn vti_with_cell_data_only_says_so() {
    let xml = "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 3 0 3 0 3\">\
               <Piece><PointData/><CellData><DataArray type=\"Float64\" Name=\"phi\">\
               1 2 3</DataArray></CellData></Piece></ImageData></VTKFile>";
    let message = parse_image_data(xml.as_bytes()).unwrap_err().to_string();
    assert!(
        message.contains("cell data `phi`") && message.contains("needs point data"),
        "{message}"
    );
}

#[test]
fn subnormal_and_extreme_spacings_are_refused_by_every_grid_path() {
    for spacing in [1e-310, MIN_SPACING / 2.0, 1e200] {
        let e =
            DenseGrid3::from_fn([4, 4, 4], Vec3::zeros(), spacing, |p| p.norm() - 1.0).unwrap_err();
        assert!(e.to_string().contains("spacing"), "{e}");
        let sparse = SparseGrid3::from_fn(Vec3::zeros(), spacing, 1.0, vec![[0, 0, 0]], |_| {
            curvkit::surface::level_set::BandValue::Active(0.5)
        });
        assert!(sparse.is_err(), "{spacing}");
    }
    let dir = temp_dir("spacing");
    let vti = dir.join("s.vti");
    let values = vec!["0.5"; 64].join(" ");
    std::fs::write(
        &vti,
        format!(
            "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 3 0 3 0 3\" \
             Spacing=\"1e-310 1e-310 1e-310\"><Piece><PointData><DataArray type=\"Float64\" \
             Name=\"phi\">{values}</DataArray></PointData></Piece></ImageData></VTKFile>"
        ),
    )
    .unwrap();
    let message = read_level_set(&vti, &LevelSetReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(message.contains("spacing"), "{message}");
    let npy_path = dir.join("s.npy");
    let data: Vec<u8> = (0..64).flat_map(|_| 0.5f64.to_le_bytes()).collect();
    std::fs::write(&npy_path, npy_bytes("<f8", "(4, 4, 4)", &data)).unwrap();
    let options = LevelSetReadOptions {
        npy_spacing: Some(1e-310),
        ..LevelSetReadOptions::default()
    };
    let e = read_level_set(&npy_path, &options).unwrap_err();
    assert!(e.to_string().contains("npy_spacing"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
