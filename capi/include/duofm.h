/*
 * duofm.h: the C interface of duofm (Deep Orientation-Aware Functional Maps).
 *
 * C99; usable from C++ (the declarations are extern "C"). Link with -lduofm (the shared
 * library libduofm.so) or with libduofm.a plus the system libraries the static library
 * needs on Linux: -lpthread -ldl -lm -lrt -lutil -lgcc_s (see capi/README.md).
 *
 * ---------------------------------------------------------------------------------------
 * Conventions (they hold for every function below unless its comment says otherwise)
 * ---------------------------------------------------------------------------------------
 *
 * Status. Every function returns an int: DUOFM_OK (0) or a negative DUOFM_ERR_* code.
 *   The exceptions are the _free functions (void), and duofm_last_error,
 *   duofm_status_name and duofm_version (they return strings).
 *
 * Message. A failed call stores a one-line message, readable with duofm_last_error()
 *   (a pointer owned by the library) or copied with duofm_error_message(). The message is
 *   per thread and lasts until the next duofm_* call on that thread; every call except
 *   the _free functions, duofm_last_error, duofm_error_message, duofm_status_name and
 *   duofm_version clears it first, so it is "" after a successful call. Messages name
 *   the file or the argument at fault, e.g. "bad.off: OFF parse error at line 3:
 *   expected a number".
 *
 * Handles. duofm_mesh, duofm_shape, duofm_model and duofm_match_result are opaque. A
 *   function that makes one takes `T **out`: on success *out is a new handle owned by
 *   the caller, who releases it with the matching _free function; on failure *out is
 *   set to NULL (when out itself is not NULL). Every _free function accepts NULL and
 *   does nothing then. A handle is never modified after it is made; freeing it twice,
 *   or using it after freeing it, is undefined behaviour. A handle does not refer to the
 *   buffers it was made from: they may be freed as soon as the call returns.
 *
 * Buffers. All arrays are caller-owned; the library never keeps a pointer to them after
 *   a call returns and never frees them. Lengths are counts of elements (doubles,
 *   uint32_t, floats, bytes), never bytes unless the element is a byte. Two styles:
 *   - count getters, then a copy: e.g. duofm_mesh_vertex_count(), then
 *     duofm_mesh_vertices(mesh, out, len) with len >= 3 * count;
 *   - the size query ("needed" functions): pass out = NULL and len = 0 and the call
 *     returns DUOFM_OK with *needed set to the length required; then call again with a
 *     buffer of at least that length. `needed` may be NULL.
 *   A buffer shorter than the result gives DUOFM_ERR_BUFFER_TOO_SMALL, writes nothing to
 *   it, and (for the "needed" functions) still sets *needed. A NULL buffer with a
 *   nonzero length, or a NULL buffer where the result is not empty, gives
 *   DUOFM_ERR_NULL. Strings are UTF-8 and NUL-terminated; their `needed` counts the NUL.
 *   Input arrays may be NULL only when their count is 0.
 *
 * Threads. Handles are immutable, so any number of threads may use the same handle at
 *   once through the const functions; only its _free must not run concurrently with
 *   another use. Error messages are per thread. The heavy calls (duofm_spectrum,
 *   duofm_features, duofm_match) use up to two threads of their own.
 *
 * Errors never abort the process: bad input gives a status and a message, and a Rust
 *   panic (a bug) is caught at the boundary and returned as DUOFM_ERR_PANIC.
 */
#ifndef DUOFM_H
#define DUOFM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------------------ */
/* Status codes and messages                                                            */
/* ------------------------------------------------------------------------------------ */

/** Return values of the duofm_* functions. */
typedef enum duofm_status {
    /** Success. */
    DUOFM_OK = 0,
    /** A required pointer argument is NULL. */
    DUOFM_ERR_NULL = -1,
    /** An argument is out of range or inconsistent: a face index >= the vertex count or a
        non-finite coordinate in duofm_mesh_from_arrays, an unknown enum value, an
        option out of range, an empty path. */
    DUOFM_ERR_INVALID = -2,
    /** A file could not be read (missing, unreadable, a directory). */
    DUOFM_ERR_IO = -3,
    /** A mesh file is not a mesh: garbage, empty, truncated, unknown format, an index out
        of range in the file. */
    DUOFM_ERR_PARSE = -4,
    /** A caller's buffer is shorter than the result (nothing was written to it). */
    DUOFM_ERR_BUFFER_TOO_SMALL = -5,
    /** The mesh cannot be used for the request: no triangle left after clean-up, zero
        area, fewer vertices than matching needs (50), no eigenpairs for features. */
    DUOFM_ERR_MESH = -6,
    /** The model is not a DiffusionNet this library can run (not safetensors, missing
        tensors), or its input width differs from WKS's (128). */
    DUOFM_ERR_MODEL = -7,
    /** A numerical step failed (eigensolver, factorisation, non-finite result). */
    DUOFM_ERR_COMPUTE = -8,
    /** A Rust panic was caught at the boundary: a bug in duofm, please report it. */
    DUOFM_ERR_PANIC = -99
} duofm_status;

/** This thread's last error message ("" after a successful call). Never NULL; owned by
    the library; valid until the next duofm_* call on this thread that clears or sets
    it (see "Message" above). Do not free it. */
const char *duofm_last_error(void);

/** Copies this thread's last error message into buf (len bytes) under the size query
    convention: buf = NULL, len = 0 sets *needed (the NUL included). Does not change
    the message. Returns DUOFM_OK, DUOFM_ERR_BUFFER_TOO_SMALL or DUOFM_ERR_NULL. */
int duofm_error_message(char *buf, size_t len, size_t *needed);

/** The C name of a status code, e.g. "DUOFM_ERR_PARSE"; "DUOFM_ERR_UNKNOWN" for any
    other value. A static string: never NULL, never freed. */
const char *duofm_status_name(int status);

/** The library's version, "MAJOR.MINOR.PATCH". A static string. */
const char *duofm_version(void);

/* ------------------------------------------------------------------------------------ */
/* Meshes                                                                               */
/* ------------------------------------------------------------------------------------ */

/** A triangle mesh: as read (file order, polygons fan-triangulated), and cleaned and
    normalised to unit area as `duofm match` prepares it (done when the handle is made,
    so a mesh that cannot be cleaned fails here). */
typedef struct duofm_mesh duofm_mesh;

/** Reads a mesh file: OFF, OBJ, PLY (ASCII or binary) or STL; the format comes from the
    extension, else from the content. `path` is a NUL-terminated path (any bytes on
    Unix). On success *out is a new mesh (free with duofm_mesh_free).
    Errors: DUOFM_ERR_NULL (path or out NULL), DUOFM_ERR_INVALID (empty path),
    DUOFM_ERR_IO, DUOFM_ERR_PARSE, DUOFM_ERR_MESH. */
int duofm_mesh_read(const char *path, duofm_mesh **out);

/** A mesh from caller arrays: V holds 3*nv doubles (x, y, z of each vertex), F holds
    3*nf 0-based vertex indices (three per triangle). Both are copied: the caller keeps
    ownership and may free them when the call returns. On success *out is a new mesh.
    Errors: DUOFM_ERR_NULL (V or F NULL with a nonzero count, out NULL),
    DUOFM_ERR_INVALID (an index >= nv, a non-finite coordinate, counts that overflow),
    DUOFM_ERR_MESH (no usable triangle). */
int duofm_mesh_from_arrays(const double *V, size_t nv, const uint32_t *F, size_t nf,
                           duofm_mesh **out);

/** Frees a mesh; NULL is accepted. */
void duofm_mesh_free(duofm_mesh *mesh);

/** *n = the number of vertices of the mesh as read. */
int duofm_mesh_vertex_count(const duofm_mesh *mesh, size_t *n);

/** *n = the number of triangles of the mesh as read. */
int duofm_mesh_face_count(const duofm_mesh *mesh, size_t *n);

/** Copies the vertices as read into out (len >= 3 * vertex_count doubles, x y z per
    vertex). */
int duofm_mesh_vertices(const duofm_mesh *mesh, double *out, size_t len);

/** Copies the triangles as read into out (len >= 3 * face_count indices, 0-based). */
int duofm_mesh_faces(const duofm_mesh *mesh, uint32_t *out, size_t len);

/* ------------------------------------------------------------------------------------ */
/* Operators and spectra (the arrays of `duofm operators` / `duofm spectrum`'s .npz)    */
/* ------------------------------------------------------------------------------------ */

/** A mesh's precomputation: the cleaned (and, unless asked otherwise, unit-area) mesh,
    its operators and its eigenpairs. n below is its vertex count after clean-up
    (duofm_shape_counts), which may be less than the file's. */
typedef struct duofm_shape duofm_shape;

/** The dense arrays of a shape, all doubles, row-major (the .npz names in quotes). */
typedef enum duofm_array {
    DUOFM_ARRAY_VERTICES = 0,               /**< "vertices", n x 3 */
    DUOFM_ARRAY_MASS = 1,                   /**< "mass", n: lumped mass + 1e-8 * mean */
    DUOFM_ARRAY_MASS_VORONOI = 2,           /**< "mass_voronoi", n */
    DUOFM_ARRAY_FRAMES = 3,                 /**< "frames", n x 3 x 3: rows X, Y, N */
    DUOFM_ARRAY_NORMALIZATION_CENTROID = 4, /**< "normalization_centroid", 3 (0 if not
                                                 normalised) */
    DUOFM_ARRAY_NORMALIZATION_SCALE = 5,    /**< "normalization_scale", 1 (0 if not
                                                 normalised) */
    DUOFM_ARRAY_EVALS = 6,                  /**< "evals", k, ascending */
    DUOFM_ARRAY_EVECS = 7,                  /**< "evecs", n x k */
    DUOFM_ARRAY_CEVALS = 8,                 /**< "cevals", kq */
    DUOFM_ARRAY_CEVECS = 9                  /**< "cevecs", n x kq complex: 2 * n * kq
                                                 doubles, (re, im) pairs */
} duofm_array;

/** The sparse matrices of a shape (SciPy CSR, sorted indices in each row). */
typedef enum duofm_matrix {
    DUOFM_MATRIX_L = 0,     /**< "L": cotan Laplacian, n x n, real */
    DUOFM_MATRIX_GRADX = 1, /**< "gradX", n x n, real */
    DUOFM_MATRIX_GRADY = 2, /**< "gradY", n x n, real */
    DUOFM_MATRIX_LCONN = 3, /**< "Lconn": connection Laplacian, n x n, complex */
    DUOFM_MATRIX_GRADC = 4  /**< "gradC": complex gradient, n x n, complex */
} duofm_matrix;

/** The operators of a mesh (`duofm operators MESH`; no eigenpairs: k = kq = 0).
    normalize: nonzero to use the unit-area mesh (the CLI's default), 0 for
    `--no-normalize`. On success *out is a new shape (free with duofm_shape_free).
    Errors: DUOFM_ERR_NULL, DUOFM_ERR_MESH, DUOFM_ERR_COMPUTE. */
int duofm_operators(const duofm_mesh *mesh, int normalize, duofm_shape **out);

/** The operators and the k smallest Laplacian and kq connection-Laplacian eigenpairs
    (`duofm spectrum --k K --kq KQ`; the CLI's defaults are 128 and 20; each is capped
    at n). Errors: as duofm_operators. */
int duofm_spectrum(const duofm_mesh *mesh, size_t k, size_t kq, int normalize,
                   duofm_shape **out);

/** Frees a shape; NULL is accepted. */
void duofm_shape_free(duofm_shape *shape);

/** The sizes of a shape: vertices n, triangles, eigenpairs k and kq. Each output may be
    NULL (then it is not written). */
int duofm_shape_counts(const duofm_shape *shape, size_t *n_vertices, size_t *n_faces,
                       size_t *k, size_t *kq);

/** Copies the dense array `which` (a duofm_array) into out (len doubles), under the size
    query convention: out = NULL, len = 0 sets *needed. An array the shape does not have
    (the eigenpairs of duofm_operators, the normalisation of an unnormalised shape) has
    length 0. Errors: DUOFM_ERR_NULL, DUOFM_ERR_INVALID (unknown `which`),
    DUOFM_ERR_BUFFER_TOO_SMALL. */
int duofm_shape_array(const duofm_shape *shape, int which, double *out, size_t len,
                      size_t *needed);

/** Copies the cleaned mesh's triangles ("faces") into out: len >= 3 * n_faces. */
int duofm_shape_faces(const duofm_shape *shape, uint32_t *out, size_t len);

/** Copies "vertex_map" (for each cleaned vertex, its index in the mesh as read) into
    out: len >= n. */
int duofm_shape_vertex_map(const duofm_shape *shape, uint32_t *out, size_t len);

/** The size of the sparse matrix `which` (a duofm_matrix): rows, columns, stored entries
    (nnz) and whether its values are complex (1) or real (0). Each output may be NULL. */
int duofm_shape_csr_size(const duofm_shape *shape, int which, size_t *nrows,
                         size_t *ncols, size_t *nnz, int *is_complex);

/** Copies the sparse matrix `which` as CSR into three caller buffers: indptr
    (indptr_len >= nrows + 1), indices (indices_len >= nnz) and data (data_len >= nnz
    doubles for a real matrix, 2 * nnz for a complex one, (re, im) pairs). Row i's
    entries are indices[indptr[i] .. indptr[i+1]) with values data[...]. Every length is
    checked before anything is written. Errors: DUOFM_ERR_NULL, DUOFM_ERR_INVALID,
    DUOFM_ERR_BUFFER_TOO_SMALL. */
int duofm_shape_csr(const duofm_shape *shape, int which, int64_t *indptr,
                    size_t indptr_len, int64_t *indices, size_t indices_len,
                    double *data, size_t data_len);

/* ------------------------------------------------------------------------------------ */
/* Models and features                                                                  */
/* ------------------------------------------------------------------------------------ */

/** DiffusionNet weights. Functions taking a `const duofm_model *` accept NULL for the
    model shipped with duofm (compiled into the library; loaded for that call). */
typedef struct duofm_model duofm_model;

/** Loads a model: `path` a .safetensors file with PyTorch DiffusionNet's state_dict
    names, or NULL for the shipped model. On success *out is a new model (free with
    duofm_model_free). Errors: DUOFM_ERR_NULL (out), DUOFM_ERR_IO, DUOFM_ERR_MODEL. */
int duofm_model_load(const char *path, duofm_model **out);

/** A model from the bytes of a .safetensors file (len bytes, copied: the caller keeps
    its buffer). Errors: DUOFM_ERR_NULL, DUOFM_ERR_MODEL. */
int duofm_model_from_memory(const uint8_t *bytes, size_t len, duofm_model **out);

/** Frees a model; NULL is accepted. */
void duofm_model_free(duofm_model *model);

/** The network's input width (c_in, 128 for WKS) and output width (c_out). Each output
    may be NULL. */
int duofm_model_channels(const duofm_model *model, size_t *c_in, size_t *c_out);

/** The network's output on a shape made by duofm_spectrum with k > 0 (`duofm
    features`): n x c_out floats, row-major, under the size query convention (the query
    computes nothing). model NULL: the shipped model. Errors: DUOFM_ERR_NULL,
    DUOFM_ERR_MESH (no eigenpairs), DUOFM_ERR_MODEL, DUOFM_ERR_BUFFER_TOO_SMALL,
    DUOFM_ERR_COMPUTE. */
int duofm_features(const duofm_model *model, const duofm_shape *shape, float *out,
                   size_t len, size_t *needed);

/* ------------------------------------------------------------------------------------ */
/* Matching                                                                             */
/* ------------------------------------------------------------------------------------ */

/** What `duofm match`'s flags set. Initialise with duofm_match_options_init, then change
    fields. */
typedef struct duofm_match_options {
    /** Nonzero: refine a healthy map with ZoomOut (0: `--no-zoomout`). Default 1. */
    int zoomout;
    /** Meshes with more than 10x this many vertices are simplified to it, matched and
        the map lifted back (`--working-vertices`). Default 5000; 0: never simplify;
        values 1..49 are DUOFM_ERR_INVALID. */
    size_t working_vertices;
} duofm_match_options;

/** The health report's figures (no ground truth needed; docs/guide.md explains them).
    Shares are in [0, 1]. */
typedef struct duofm_health {
    double orientation_kept; /**< area share of source triangles keeping orientation */
    double mirrored;         /**< estimated mirrored share of the surface */
    double collapsed;        /**< area share of source triangles collapsed */
    double coverage;         /**< share of the target's area the map reaches */
    double stretch_median;   /**< median edge stretch */
    double jumps;            /**< share of source edges torn apart */
    double loss_c;           /**< ||C C^T - I||^2 of the functional map */
    double loss_lap;         /**< ||C L1 - L2 C||^2 of the functional map */
    int flagged;             /**< 1 when a figure is out of bounds (JSON "ok": false) */
    size_t n_warnings;       /**< number of warnings (duofm_match_warning) */
} duofm_health;

/** The result of duofm_match: the map and its health report. (Not `duofm_match`: that
    name is the function's.) */
typedef struct duofm_match_result duofm_match_result;

/** Fills *options with the defaults (zoomout 1, working_vertices 5000). */
int duofm_match_options_init(duofm_match_options *options);

/** Matches mesh a to mesh b as `duofm match A B` does: the same map, bit for bit.
    model: NULL for the shipped model. options: NULL for the defaults. On success
    *out is a new result (free with duofm_match_free). Errors: DUOFM_ERR_NULL,
    DUOFM_ERR_INVALID (options), DUOFM_ERR_MESH, DUOFM_ERR_MODEL, DUOFM_ERR_COMPUTE. */
int duofm_match(const duofm_mesh *a, const duofm_mesh *b, const duofm_model *model,
                const duofm_match_options *options, duofm_match_result **out);

/** Frees a result; NULL is accepted. */
void duofm_match_free(duofm_match_result *result);

/** *len = the map's length: the number of vertices of a as read. */
int duofm_match_map_len(const duofm_match_result *result, size_t *len);

/** Copies the map into out (len >= map_len): out[i] is the 0-based vertex of b's file
    matched to vertex i of a's file (the lines of `duofm match`'s MAP.txt). */
int duofm_match_map(const duofm_match_result *result, uint32_t *out, size_t len);

/** Fills *out with the health report's figures. */
int duofm_match_health(const duofm_match_result *result, duofm_health *out);

/** The health report as JSON, the content of `duofm match`'s MAP.txt.health.json
    without its final newline (fields: ok, orientation_kept, mirrored, collapsed,
    coverage, stretch_median, jumps, loss_c, loss_lap, warnings), under the size query
    convention (*needed counts the NUL). */
int duofm_match_health_json(const duofm_match_result *result, char *buf, size_t len,
                            size_t *needed);

/** The report in one line ("orientation kept 99.9 %, mirrored 0.0 %, ..."), the CLI's
    `duofm: health:` line, under the size query convention. */
int duofm_match_summary(const duofm_match_result *result, char *buf, size_t len,
                        size_t *needed);

/** Warning i (0 <= i < n_warnings), one sentence, under the size query convention.
    Errors: DUOFM_ERR_INVALID when i is out of range. */
int duofm_match_warning(const duofm_match_result *result, size_t i, char *buf,
                        size_t len, size_t *needed);

#ifdef __cplusplus
}
#endif

#endif /* DUOFM_H */
