/*
 * spectrum.c: a mesh's operators and spectra through duofm's C interface, written as the
 * raw arrays of `duofm spectrum`'s .npz.
 *
 *   spectrum MESH OUTDIR [K KQ]      (K = 128, KQ = 20 by default, as `duofm spectrum`)
 *
 * Writes OUTDIR/NAME.bin for every array NAME of the .npz contract (README, "`duofm
 * operators` output"): the dense arrays, `faces` and `vertex_map` as int64, and each
 * sparse matrix as NAME_indptr, NAME_indices (int64), NAME_data (float64, or complex128
 * as (re, im) pairs) and NAME_shape (int64), all little-endian on x86-64, so that each
 * file can be compared byte for byte with the .npz member's data (scripts/ci/capi.sh).
 * Exits with status 2 and the library's message on error.
 */
#include "duofm.h"

#include <stdio.h>
#include <stdlib.h>

static const char *outdir;

/* Writes n elements of `size` bytes to OUTDIR/NAME.bin; returns 0 or 2. */
static int write_bin(const char *name, const void *data, size_t size, size_t n) {
    char path[4096];
    FILE *f;
    size_t wrote;
    if ((size_t)snprintf(path, sizeof path, "%s/%s.bin", outdir, name) >= sizeof path) {
        fprintf(stderr, "spectrum: path too long\n");
        return 2;
    }
    f = fopen(path, "wb");
    if (f == NULL) {
        fprintf(stderr, "spectrum: cannot write %s\n", path);
        return 2;
    }
    wrote = n == 0 ? 0 : fwrite(data, size, n, f);
    if (fclose(f) != 0 || wrote != n) {
        fprintf(stderr, "spectrum: cannot write %s\n", path);
        return 2;
    }
    return 0;
}

/* Prints the failed call and the library's message; returns 2. */
static int fail(const char *what, int status) {
    fprintf(stderr, "spectrum: %s failed (%s): %s\n", what, duofm_status_name(status),
            duofm_last_error());
    return 2;
}

/* Reports a failed allocation; returns 2. */
static int out_of_memory(void) {
    fprintf(stderr, "spectrum: out of memory\n");
    return 2;
}

/* One dense array through the size query; absent arrays (length 0) are not written. */
static int dense(const duofm_shape *s, int which, const char *name) {
    size_t n = 0;
    double *b;
    int rc, st = duofm_shape_array(s, which, NULL, 0, &n);
    if (st != DUOFM_OK) return fail("duofm_shape_array", st);
    if (n == 0) return 0;
    b = malloc(n * sizeof *b);
    if (b == NULL) return out_of_memory();
    st = duofm_shape_array(s, which, b, n, NULL);
    rc = st == DUOFM_OK ? write_bin(name, b, sizeof *b, n) : fail("duofm_shape_array", st);
    free(b);
    return rc;
}

/* uint32 indices widened to int64, as the .npz stores them. */
static int indices64(const char *name, const uint32_t *v, size_t n) {
    int64_t *w = malloc(n * sizeof *w + 8);
    size_t i;
    int rc;
    if (w == NULL) return out_of_memory();
    for (i = 0; i < n; i++) w[i] = (int64_t)v[i];
    rc = write_bin(name, w, sizeof *w, n);
    free(w);
    return rc;
}

/* One sparse matrix as its four CSR arrays. */
static int sparse(const duofm_shape *s, int which, const char *name) {
    size_t nrows = 0, ncols = 0, nnz = 0, nd;
    int cplx = 0, rc = 0, st;
    int64_t *indptr, *indices, shape[2];
    double *data;
    char part[64];
    st = duofm_shape_csr_size(s, which, &nrows, &ncols, &nnz, &cplx);
    if (st != DUOFM_OK) return fail("duofm_shape_csr_size", st);
    nd = cplx ? 2 * nnz : nnz;
    indptr = malloc((nrows + 1) * sizeof *indptr);
    indices = malloc(nnz * sizeof *indices + 8);
    data = malloc(nd * sizeof *data + 8);
    if (indptr == NULL || indices == NULL || data == NULL) {
        rc = out_of_memory();
    } else if ((st = duofm_shape_csr(s, which, indptr, nrows + 1, indices, nnz, data, nd)) !=
               DUOFM_OK) {
        rc = fail("duofm_shape_csr", st);
    } else {
        shape[0] = (int64_t)nrows;
        shape[1] = (int64_t)ncols;
        snprintf(part, sizeof part, "%s_indptr", name);
        rc = write_bin(part, indptr, sizeof *indptr, nrows + 1);
        snprintf(part, sizeof part, "%s_indices", name);
        if (rc == 0) rc = write_bin(part, indices, sizeof *indices, nnz);
        snprintf(part, sizeof part, "%s_data", name);
        if (rc == 0) rc = write_bin(part, data, sizeof *data, nd);
        snprintf(part, sizeof part, "%s_shape", name);
        if (rc == 0) rc = write_bin(part, shape, sizeof *shape, 2);
    }
    free(indptr);
    free(indices);
    free(data);
    return rc;
}

/* Writes every array of the shape. */
static int write_shape(const duofm_shape *s) {
    static const struct {
        int which;
        const char *name;
    } arrays[] = {
        {DUOFM_ARRAY_VERTICES, "vertices"},
        {DUOFM_ARRAY_MASS, "mass"},
        {DUOFM_ARRAY_MASS_VORONOI, "mass_voronoi"},
        {DUOFM_ARRAY_FRAMES, "frames"},
        {DUOFM_ARRAY_NORMALIZATION_CENTROID, "normalization_centroid"},
        {DUOFM_ARRAY_NORMALIZATION_SCALE, "normalization_scale"},
        {DUOFM_ARRAY_EVALS, "evals"},
        {DUOFM_ARRAY_EVECS, "evecs"},
        {DUOFM_ARRAY_CEVALS, "cevals"},
        {DUOFM_ARRAY_CEVECS, "cevecs"},
    };
    static const struct {
        int which;
        const char *name;
    } matrices[] = {
        {DUOFM_MATRIX_L, "L"},         {DUOFM_MATRIX_GRADX, "gradX"},
        {DUOFM_MATRIX_GRADY, "gradY"}, {DUOFM_MATRIX_LCONN, "Lconn"},
        {DUOFM_MATRIX_GRADC, "gradC"},
    };
    size_t n = 0, nf = 0, i;
    uint32_t *idx;
    int rc = 0, st = duofm_shape_counts(s, &n, &nf, NULL, NULL);
    if (st != DUOFM_OK) return fail("duofm_shape_counts", st);
    for (i = 0; rc == 0 && i < sizeof arrays / sizeof arrays[0]; i++)
        rc = dense(s, arrays[i].which, arrays[i].name);
    for (i = 0; rc == 0 && i < sizeof matrices / sizeof matrices[0]; i++)
        rc = sparse(s, matrices[i].which, matrices[i].name);
    if (rc != 0) return rc;
    idx = malloc((3 * nf > n ? 3 * nf : n) * sizeof *idx + 4);
    if (idx == NULL) return out_of_memory();
    if ((st = duofm_shape_faces(s, idx, 3 * nf)) != DUOFM_OK) {
        rc = fail("duofm_shape_faces", st);
    } else if ((rc = indices64("faces", idx, 3 * nf)) == 0) {
        st = duofm_shape_vertex_map(s, idx, n);
        rc = st == DUOFM_OK ? indices64("vertex_map", idx, n)
                            : fail("duofm_shape_vertex_map", st);
    }
    free(idx);
    return rc;
}

int main(int argc, char **argv) {
    duofm_mesh *mesh = NULL;
    duofm_shape *shape = NULL;
    size_t k = 128, kq = 20;
    int rc, s;
    if (argc != 3 && argc != 5) {
        fprintf(stderr, "usage: %s MESH OUTDIR [K KQ]  (libduofm %s)\n", argv[0],
                duofm_version());
        return 1;
    }
    outdir = argv[2];
    if (argc == 5) {
        k = (size_t)strtoul(argv[3], NULL, 10);
        kq = (size_t)strtoul(argv[4], NULL, 10);
    }
    if ((s = duofm_mesh_read(argv[1], &mesh)) != DUOFM_OK) {
        rc = fail("duofm_mesh_read", s);
    } else if ((s = duofm_spectrum(mesh, k, kq, 1, &shape)) != DUOFM_OK) {
        rc = fail("duofm_spectrum", s);
    } else {
        rc = write_shape(shape);
    }
    duofm_shape_free(shape);
    duofm_mesh_free(mesh);
    return rc;
}
