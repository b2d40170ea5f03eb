//! Reader/writer unit tests on small inline files.

use super::*;
use crate::error::{Error, ParseErrorKind};

fn lim() -> ReadLimits {
    ReadLimits::default()
}

const QUAD_OFF: &[u8] =
    b"OFF\r\n# a comment\r\n4 1 4\r\n0 0 0\r\n1 0 0\r\n1 1 0 # trailing\r\n0 1 0\r\n4 0 1 2 3\r\n";

#[test]
fn off_with_crlf_comments_and_polygon() {
    let r = read_off(QUAD_OFF, &lim()).unwrap();
    assert_eq!(r.mesh.n_vertices(), 4);
    assert_eq!(r.mesh.faces(), &[[0, 1, 2], [0, 2, 3]]);
    assert_eq!((r.source_faces, r.polygons), (1, 1));
    let again = read_off(&write_off(&r.mesh), &lim()).unwrap();
    assert_eq!(again.mesh, r.mesh);
}

#[test]
fn off_counts_on_header_line_and_errors() {
    let r = read_off(b"OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", &lim()).unwrap();
    assert_eq!(r.mesh.n_faces(), 1);
    let e = read_off(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", &lim()).unwrap_err();
    assert!(matches!(e, Error::IndexOutOfRange { index: 7, .. }));
    let e = read_off(b"OFF\n3 1 0\n0 0 0\n1 0 0\n", &lim()).unwrap_err();
    assert!(matches!(
        e,
        Error::Parse {
            kind: ParseErrorKind::UnexpectedEof,
            ..
        }
    ));
    let e = read_off(b"OFF\n999999999 1 0\n0 0 0\n", &lim()).unwrap_err();
    assert!(matches!(
        e,
        Error::Parse { .. } | Error::LimitExceeded { .. }
    ));
    let e = read_off(b"OFF\n3 1 0\n0 0 nan\n1 0 0\n0 1 0\n3 0 1 2\n", &lim()).unwrap_err();
    assert_eq!(e, Error::NonFinite { vertex: 0 });
}

#[test]
fn obj_slashes_negative_indices_and_colors() {
    let src = b"# obj\nv 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 1 1 0 0 0 1\nv 0 1 0 1 1 1\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf -4//1 -2//1 -1//1\n";
    let r = read_obj(src, &lim()).unwrap();
    assert_eq!(r.mesh.faces(), &[[0, 1, 2], [0, 2, 3]]);
    let c = r.colors.clone().unwrap();
    assert_eq!(c[0], [255, 0, 0]);
    let out = write_obj(&r.mesh, Some(&c)).unwrap();
    let back = read_obj(&out, &lim()).unwrap();
    assert_eq!(back.mesh, r.mesh);
    assert_eq!(back.colors.unwrap(), c);
    assert!(read_obj(b"v 0 0 0\nf 1 2 3\n", &lim()).is_err());
    assert!(read_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", &lim()).is_err());
}

#[test]
fn ply_ascii_any_order_and_binary_round_trip() {
    let src = b"ply\nformat ascii 1.0\ncomment x\nelement vertex 3\nproperty float z\nproperty uchar red\nproperty float x\nproperty uchar green\nproperty float y\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_index\nend_header\n0 10 1 20 2 30\n0 10 3 20 4 30\n5 1 5 2 6 3\n3 0 1 2\n";
    let r = read_ply(src, &lim()).unwrap();
    assert_eq!(r.mesh.vertices()[0], [1.0, 2.0, 0.0]);
    assert_eq!(r.mesh.vertices()[2], [5.0, 6.0, 5.0]);
    assert_eq!(r.colors.as_ref().unwrap()[0], [10, 20, 30]);
    let bin = write_ply(&r.mesh, r.colors.as_deref()).unwrap();
    let back = read_ply(&bin, &lim()).unwrap();
    assert_eq!(back.mesh, r.mesh);
    assert_eq!(back.colors, r.colors);
    // Big endian with an extra element and property.
    let mut be = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nproperty short extra\nelement face 1\nproperty uchar flags\nproperty list uchar uint vertex_indices\nelement edge 1\nproperty int a\nend_header\n".to_vec();
    for p in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            be.extend_from_slice(&c.to_be_bytes());
        }
        be.extend_from_slice(&7i16.to_be_bytes());
    }
    be.push(9);
    be.push(3);
    for i in [0u32, 1, 2] {
        be.extend_from_slice(&i.to_be_bytes());
    }
    be.extend_from_slice(&5i32.to_be_bytes());
    let r = read_ply(&be, &lim()).unwrap();
    assert_eq!(r.mesh.faces(), &[[0, 1, 2]]);
    assert_eq!(r.mesh.vertices()[1], [1.0, 0.0, 0.0]);
    // Truncated binary data is an error, not a panic.
    assert!(read_ply(&be[..be.len() - 6], &lim()).is_err());
}

#[test]
fn stl_ascii_and_binary_weld() {
    let ascii = b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    let r = read_stl(ascii, &lim()).unwrap();
    assert_eq!(r.mesh.n_vertices(), 4);
    assert_eq!(r.mesh.faces(), &[[0, 1, 2], [1, 3, 2]]);
    let mut bin = alloc::vec![0u8; 80];
    bin.extend_from_slice(&2u32.to_le_bytes());
    for tri in [
        [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
    ] {
        bin.extend_from_slice(&[0u8; 12]);
        for p in tri {
            for c in p {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        bin.extend_from_slice(&[0u8; 2]);
    }
    assert_eq!(MeshFormat::sniff(&bin), Some(MeshFormat::Stl));
    let b = read_stl(&bin, &lim()).unwrap();
    assert_eq!(b.mesh, r.mesh);
    assert!(read_stl(&bin[..bin.len() - 1], &lim()).is_err());
}

#[test]
fn limits_are_enforced() {
    let small = ReadLimits {
        max_vertices: 2,
        ..ReadLimits::default()
    };
    assert!(matches!(
        read_off(QUAD_OFF, &small),
        Err(Error::LimitExceeded { .. })
    ));
    let tiny_poly = ReadLimits {
        max_polygon: 3,
        ..ReadLimits::default()
    };
    assert!(matches!(
        read_off(QUAD_OFF, &tiny_poly),
        Err(Error::LimitExceeded { .. })
    ));
}

#[test]
fn sniffing() {
    assert_eq!(MeshFormat::sniff(QUAD_OFF), Some(MeshFormat::Off));
    assert_eq!(
        MeshFormat::sniff(b"ply\nformat ascii 1.0\n"),
        Some(MeshFormat::Ply)
    );
    assert_eq!(MeshFormat::sniff(b"# c\nv 1 2 3\n"), Some(MeshFormat::Obj));
    assert_eq!(MeshFormat::sniff(b"\x00\x01garbage"), None);
    assert_eq!(MeshFormat::from_extension("A.PLY"), Some(MeshFormat::Ply));
    assert_eq!(
        read_mesh(b"garbage", None, &lim()),
        Err(Error::UnknownFormat)
    );
}

/// Regression (found by `cargo fuzz run read_mesh`): a first line made only of NUL or
/// vertical-tab bytes passed the blank-line filter but had no token.
#[test]
fn separator_only_lines_are_errors_not_panics() {
    for src in [&b"\0\n"[..], b"\x0b\x0b\n3 1 0\n", b"\0OFF\n"] {
        assert!(read_off(src, &lim()).is_err());
        let _ = read_obj(src, &lim());
        let _ = read_ply(src, &lim());
        let _ = read_stl(src, &lim());
    }
}

#[test]
fn npy_fortran_order_is_reordered() {
    // np.asfortranarray(np.arange(6.).reshape(2, 3)) stores 0 3 1 4 2 5.
    let dict = "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }";
    let mut h = dict.to_string();
    while !(10 + h.len() + 1).is_multiple_of(64) {
        h.push(' ');
    }
    h.push('\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend_from_slice(&(h.len() as u16).to_le_bytes());
    b.extend_from_slice(h.as_bytes());
    for v in [0.0f64, 3.0, 1.0, 4.0, 2.0, 5.0] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    let a = crate::io::npy::NpyArray::from_bytes(&b).unwrap();
    assert_eq!(a.to_f64().unwrap(), vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
}
