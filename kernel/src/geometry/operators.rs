//! All per-shape operators in one value, computed once and named as in the `.npz` files
//! that `duofm operators` writes.

use super::{
    complex_gradient, connection_laplacian, cotan_laplacian, diffusionnet_gradients, mass_lumped,
    mass_voronoi, polar_coordinates, tangent_frames, vertex_normals, COTAN_DENOM_EPS,
};
use crate::error::{Error, Result};
use crate::mesh::TriMesh;
use crate::sparse::Csr;
use alloc::vec::Vec;
use num_complex::Complex64;

/// The operators DUO-FM needs for one shape (all `#V`-sized, f64).
#[derive(Clone, Debug)]
pub struct ShapeOperators {
    /// `mass`: DiffusionNet's lumped barycentric mass (`+1e-8·mean`).
    pub mass: Vec<f64>,
    /// `mass_voronoi`: libigl's Voronoi mass, used with the connection Laplacian.
    pub mass_voronoi: Vec<f64>,
    /// `frames`: per-vertex rows `X`, `Y`, `N`.
    pub frames: Vec<[[f64; 3]; 3]>,
    /// `L`: cotan Laplacian (weak form, PSD).
    pub laplacian: Csr<f64>,
    /// `gradX`: DiffusionNet gradient, X component.
    pub grad_x: Csr<f64>,
    /// `gradY`: DiffusionNet gradient, Y component.
    pub grad_y: Csr<f64>,
    /// `Lconn`: vector-heat connection Laplacian (complex Hermitian PSD).
    pub connection_laplacian: Csr<Complex64>,
    /// `gradC`: complex 1-ring gradient, in the frames of `Lconn`.
    pub grad_complex: Csr<Complex64>,
}

impl ShapeOperators {
    /// Computes every operator for a (cleaned) mesh.
    ///
    /// Fails with [`Error::EmptyMesh`] for a mesh without faces and with
    /// [`Error::NonFiniteResult`] if any operator comes out NaN or infinite (which a mesh
    /// that went through [`crate::mesh::clean`] does not produce).
    pub fn compute(mesh: &TriMesh) -> Result<Self> {
        let (laplacian, mass) = Self::laplacian_and_mass(mesh)?;
        Self::compute_from(mesh, laplacian, mass)
    }

    /// The cotan Laplacian `L` and the lumped mass alone (all the Laplacian spectrum needs),
    /// exactly as [`compute`](Self::compute) makes them, so that the spectrum can start
    /// while the other operators are computed elsewhere ([`compute_from`](Self::compute_from)).
    ///
    /// Errors: as [`compute`](Self::compute), for these two operators.
    pub fn laplacian_and_mass(mesh: &TriMesh) -> Result<(Csr<f64>, Vec<f64>)> {
        if mesh.n_faces() == 0 {
            return Err(Error::EmptyMesh);
        }
        let laplacian = cotan_laplacian(mesh, COTAN_DENOM_EPS);
        let mass = mass_lumped(mesh);
        Ok((laplacian, mass))
    }

    /// [`compute`](Self::compute) given the `(L, mass)` of
    /// [`laplacian_and_mass`](Self::laplacian_and_mass) for the same mesh.
    ///
    /// Errors: as [`compute`](Self::compute).
    pub fn compute_from(mesh: &TriMesh, laplacian: Csr<f64>, mass: Vec<f64>) -> Result<Self> {
        if mesh.n_faces() == 0 {
            return Err(Error::EmptyMesh);
        }
        if laplacian.nrows() != mesh.n_vertices() || mass.len() != mesh.n_vertices() {
            return Err(Error::ShapeMismatch {
                what: "Laplacian and mass for this mesh",
                expected: mesh.n_vertices(),
                got: mass.len(),
            });
        }
        let mass_voronoi = mass_voronoi(mesh);
        let normals = vertex_normals(mesh);
        let frames = tangent_frames(&normals);
        let (grad_x, grad_y) = diffusionnet_gradients(mesh.vertices(), &frames, &laplacian);
        let polar = polar_coordinates(mesh, None);
        let connection_laplacian = connection_laplacian(mesh, &polar);
        let grad_complex = complex_gradient(mesh, &polar);
        let finite = |what: &'static str, ok: bool| {
            if ok {
                Ok(())
            } else {
                Err(Error::NonFiniteResult { what })
            }
        };
        finite("L", laplacian.all_finite())?;
        finite("mass", mass.iter().all(|x| x.is_finite()))?;
        finite("mass_voronoi", mass_voronoi.iter().all(|x| x.is_finite()))?;
        finite(
            "frames",
            frames.iter().flatten().flatten().all(|x| x.is_finite()),
        )?;
        finite("gradX", grad_x.all_finite())?;
        finite("gradY", grad_y.all_finite())?;
        finite("Lconn", connection_laplacian.all_finite())?;
        finite("gradC", grad_complex.all_finite())?;
        Ok(ShapeOperators {
            mass,
            mass_voronoi,
            frames,
            laplacian,
            grad_x,
            grad_y,
            connection_laplacian,
            grad_complex,
        })
    }
}
