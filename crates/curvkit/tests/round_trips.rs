//! Property tests of representation and file round trips: sparse ↔ dense level-set grids, PLY
//! write → read of meshes and curvature fields, VTK ImageData write → read in every encoding
//! (`vtk_io.rs` checks one fixed image; these vary dimensions, extents, values and options).

use curvkit::io::ply::{self, PlyData, PlyFormat};
use curvkit::io::vtk::{
    Compressor, DataArray, Encoding, HeaderType, ImageData, VtkWriteOptions, read_image_data,
    write_image_data,
};
use curvkit::surface::level_set::{DenseGrid3, SparseGrid3, TILE};
use curvkit::{CurvatureField, Quality, ScalarField, Vec3};
use proptest::prelude::*;

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e3..1e3f64,
        (-300i32..300, -1.0..1.0f64).prop_map(|(e, m)| m * 10f64.powi(e)),
        Just(0.0),
        Just(-0.0),
    ]
}

fn dense_grid() -> impl Strategy<Value = DenseGrid3> {
    (3usize..20, 3usize..12, 3usize..10).prop_flat_map(|(nx, ny, nz)| {
        proptest::collection::vec(-3.0..3.0f64, nx * ny * nz).prop_map(move |values| {
            DenseGrid3::new([nx, ny, nz], Vec3::new(0.5, -1.0, 2.0), 0.25, values).unwrap()
        })
    })
}

fn encodings() -> impl Strategy<Value = VtkWriteOptions> {
    (
        prop_oneof![
            Just(Encoding::Ascii),
            Just(Encoding::Base64),
            Just(Encoding::Appended)
        ],
        prop_oneof![
            Just(Compressor::None),
            Just(Compressor::Zlib),
            Just(Compressor::Lz4)
        ],
        prop_oneof![Just(HeaderType::UInt32), Just(HeaderType::UInt64)],
    )
        .prop_map(|(encoding, compression, header_type)| VtkWriteOptions {
            encoding,
            compression,
            header_type,
            float32: false,
            ..VtkWriteOptions::default()
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Dense → sparse keeps exactly the points inside the band (as f32, the sparse storage),
    /// and sparse → dense gives those values back and ±background with the right side at
    /// every other point of a stored tile.
    #[test]
    fn sparse_and_dense_grids_round_trip(dense in dense_grid(), band in 0.3..2.5f64) {
        let sparse = SparseGrid3::from_dense(&dense, band).unwrap();
        let [nx, ny, nz] = dense.dims();
        let mut active = 0;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let v = dense.values()[dense.index([i, j, k]).unwrap()];
                    let probe = sparse.probe([i as i64, j as i64, k as i64]);
                    if v.abs() < band {
                        active += 1;
                        prop_assert_eq!(probe, Some(v as f32 as f64));
                    } else {
                        prop_assert_eq!(probe, None);
                    }
                }
            }
        }
        prop_assert_eq!(sparse.active_count(), active);
        if active == 0 {
            prop_assert!(sparse.to_dense().is_err());
            return Ok(());
        }
        let back = sparse.to_dense().unwrap();
        let (lo, _) = sparse.index_bounds().unwrap();
        prop_assert_eq!(back.spacing(), dense.spacing());
        prop_assert_eq!(back.origin(), dense.origin() + Vec3::new(lo[0] as f64, lo[1] as f64, lo[2] as f64) * dense.spacing());
        let stored = |i: usize, j: usize, k: usize| {
            let t = [i, j, k].map(|c| (c / TILE) as i32);
            sparse.tile_coords().contains(&t)
        };
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if !stored(i, j, k) {
                        continue;
                    }
                    let v = dense.values()[dense.index([i, j, k]).unwrap()];
                    let at = [i as i64 - lo[0], j as i64 - lo[1], k as i64 - lo[2]].map(|c| c as usize);
                    let w = back.values()[back.index(at).unwrap()];
                    let expected = if v.abs() < band {
                        v as f32 as f64
                    } else if v < 0.0 {
                        -band
                    } else {
                        band
                    };
                    prop_assert_eq!(w, expected);
                }
            }
        }
    }

    /// Meshes survive PLY write → read in all three encodings, bit for bit.
    #[test]
    fn ply_meshes_round_trip(
        positions in proptest::collection::vec((finite(), finite(), finite()), 3..60),
        picks in proptest::collection::vec((any::<prop::sample::Index>(), any::<prop::sample::Index>(), any::<prop::sample::Index>()), 0..80),
        format in prop_oneof![Just(PlyFormat::Ascii), Just(PlyFormat::BinaryLittleEndian), Just(PlyFormat::BinaryBigEndian)],
    ) {
        let positions: Vec<Vec3> = positions.into_iter().map(|(x, y, z)| Vec3::new(x, y, z)).collect();
        let n = positions.len();
        let faces: Vec<[u32; 3]> = picks.iter().map(|(a, b, c)| [a, b, c].map(|i| i.index(n) as u32)).collect();
        let data = PlyData { positions: positions.clone(), faces: faces.clone(), ..PlyData::default() };
        let back = ply::parse_ply(&ply::encode_ply(&data, format).unwrap()).unwrap();
        prop_assert_eq!(back.positions, positions);
        prop_assert_eq!(back.faces, faces);
        prop_assert!(back.normals.is_none());
    }

    /// A curvature field's columns come back from PLY under their point-data names.
    #[test]
    fn ply_curvature_fields_round_trip(
        samples in proptest::collection::vec((finite(), finite(), finite(), finite(), any::<u8>()), 1..50),
        format in prop_oneof![Just(PlyFormat::Ascii), Just(PlyFormat::BinaryLittleEndian), Just(PlyFormat::BinaryBigEndian)],
    ) {
        let n = samples.len();
        let mut field = CurvatureField::with_capacity(3, n, "test");
        for (i, &(a, b, c, d, q)) in samples.iter().enumerate() {
            field.positions.push(Vec3::new(a, b, i as f64));
            field.normals.push(Vec3::new(0.0, c, 1.0).normalize());
            field.mean.push(a);
            field.gaussian.push(b);
            field.principal_first.push(c);
            field.principal_second.push(d);
            field.quality.push(Quality::from_bits_truncate(u32::from(q)));
        }
        field.extra.push(ScalarField { name: "Extra".into(), values: samples.iter().map(|s| s.3).collect() });
        let data = PlyData::from_field(&field);
        let back = ply::parse_ply(&ply::encode_ply(&data, format).unwrap()).unwrap();
        prop_assert_eq!(&back.positions, &field.positions);
        prop_assert_eq!(back.normals.as_ref(), Some(&field.normals));
        for (name, values) in [
            ("MeanCurvature", &field.mean),
            ("GaussianCurvature", &field.gaussian),
            ("PrincipalCurvature1", &field.principal_first),
            ("PrincipalCurvature2", &field.principal_second),
            ("Extra", &field.extra[0].values),
        ] {
            prop_assert_eq!(back.property(name), Some(values.as_slice()), "{}", name);
        }
        let quality: Vec<f64> = field.quality.iter().map(|q| f64::from(q.bits())).collect();
        prop_assert_eq!(back.property("Quality"), Some(quality.as_slice()));
    }

    /// ImageData of any extent, values and array shapes reads back as written, in every
    /// encoding, compression and header width.
    #[test]
    fn image_data_round_trips(
        dims in (1usize..9, 1usize..7, 1usize..5),
        start in (-50i64..50, -50i64..50, -50i64..50),
        components in 1usize..4,
        seed in proptest::collection::vec(finite(), 1..16),
        options in encodings(),
    ) {
        let (nx, ny, nz) = dims;
        let n = nx * ny * nz;
        let values = |c: usize| -> Vec<f64> { (0..n * c).map(|i| seed[i % seed.len()] * (1 + i / seed.len()) as f64).collect() };
        let image = ImageData {
            extent: [start.0, start.0 + nx as i64 - 1, start.1, start.1 + ny as i64 - 1, start.2, start.2 + nz as i64 - 1],
            origin: Vec3::new(0.25, -3.0, 1e-3),
            spacing: [0.5, 0.5, 0.5],
            point_data: vec![
                DataArray { name: "phi".into(), components: 1, values: values(1) },
                DataArray { name: "v <&>".into(), components, values: values(components) },
            ],
            active_scalars: Some("phi".into()),
        };
        let dir = std::env::temp_dir().join(format!("curvkit-round-trips-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{:?}-{}.vti", options.encoding, n));
        write_image_data(&path, &image, &options).unwrap();
        let back = read_image_data(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        prop_assert_eq!(back, image);
    }
}
