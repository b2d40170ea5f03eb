/*
 * match.c: matches two mesh files with duofm's shipped model, as `duofm match` does.
 *
 *   match A.off B.off [MAP.txt]
 *
 * Writes one 0-based vertex index of B's file per vertex of A's file, one per line (the
 * format of `duofm match`'s MAP.txt), to MAP.txt or, without it or with "-", to stdout;
 * prints the map's health report on stderr. On any error it prints the library's message
 * and exits with status 2 (1 for a usage error).
 *
 * Build (only the header and the library):
 *   cc -std=c99 -Wall -Wextra -Werror -Icapi/include capi/examples/match.c \
 *      -Ltarget/release -lduofm -o match
 */
#include "duofm.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Prints the failed call and the library's message; returns the exit status. */
static int fail(const char *what, int status) {
    fprintf(stderr, "match: %s failed (%s): %s\n", what, duofm_status_name(status),
            duofm_last_error());
    return 2;
}

/* Reports a failed allocation; returns the exit status. */
static int out_of_memory(void) {
    fprintf(stderr, "match: out of memory\n");
    return 2;
}

/* Prints the report's one-line summary and its warnings on stderr. */
static int print_health(const duofm_match_result *result) {
    duofm_health h;
    size_t needed = 0, i;
    char *text;
    int s = duofm_match_health(result, &h);
    if (s != DUOFM_OK) return fail("duofm_match_health", s);
    s = duofm_match_summary(result, NULL, 0, &needed);
    if (s != DUOFM_OK) return fail("duofm_match_summary", s);
    text = malloc(needed);
    if (text == NULL) return out_of_memory();
    s = duofm_match_summary(result, text, needed, NULL);
    if (s == DUOFM_OK) {
        fprintf(stderr, "match: health: %s\n", text);
        fprintf(stderr, "match: orientation kept %.4f, mirrored %.4f, coverage %.4f, %s\n",
                h.orientation_kept, h.mirrored, h.coverage, h.flagged ? "flagged" : "ok");
    }
    free(text);
    if (s != DUOFM_OK) return fail("duofm_match_summary", s);
    for (i = 0; i < h.n_warnings; i++) {
        s = duofm_match_warning(result, i, NULL, 0, &needed);
        if (s != DUOFM_OK) return fail("duofm_match_warning", s);
        text = malloc(needed);
        if (text == NULL) return out_of_memory();
        s = duofm_match_warning(result, i, text, needed, NULL);
        if (s == DUOFM_OK) fprintf(stderr, "match: warning: %s\n", text);
        free(text);
        if (s != DUOFM_OK) return fail("duofm_match_warning", s);
    }
    return 0;
}

/* Writes the map, one index per line, to `path` ("-" or NULL: stdout). */
static int write_map(const duofm_match_result *result, const char *path) {
    size_t len = 0, i;
    uint32_t *map;
    FILE *f;
    int s = duofm_match_map_len(result, &len), rc = 0;
    if (s != DUOFM_OK) return fail("duofm_match_map_len", s);
    map = malloc(len * sizeof *map + 1); /* + 1: never malloc(0) */
    if (map == NULL) return out_of_memory();
    s = duofm_match_map(result, map, len);
    if (s != DUOFM_OK) {
        free(map);
        return fail("duofm_match_map", s);
    }
    f = (path == NULL || strcmp(path, "-") == 0) ? stdout : fopen(path, "w");
    if (f == NULL) {
        fprintf(stderr, "match: cannot write %s\n", path);
        free(map);
        return 2;
    }
    for (i = 0; i < len; i++) fprintf(f, "%lu\n", (unsigned long)map[i]);
    if (f != stdout && fclose(f) != 0) {
        fprintf(stderr, "match: cannot write %s\n", path);
        rc = 2;
    }
    free(map);
    return rc;
}

int main(int argc, char **argv) {
    duofm_mesh *a = NULL, *b = NULL;
    duofm_match_result *result = NULL;
    duofm_match_options options;
    size_t na = 0, nb = 0;
    int s, rc = 0;

    if (argc < 3 || argc > 4) {
        fprintf(stderr, "usage: %s A B [MAP.txt]  (libduofm %s)\n", argv[0],
                duofm_version());
        return 1;
    }
    if ((s = duofm_mesh_read(argv[1], &a)) != DUOFM_OK) {
        rc = fail("duofm_mesh_read", s);
    } else if ((s = duofm_mesh_read(argv[2], &b)) != DUOFM_OK) {
        rc = fail("duofm_mesh_read", s);
    } else if ((s = duofm_match_options_init(&options)) != DUOFM_OK) {
        rc = fail("duofm_match_options_init", s);
    } else if ((s = duofm_match(a, b, NULL, &options, &result)) != DUOFM_OK) {
        rc = fail("duofm_match", s);
    } else {
        duofm_mesh_vertex_count(a, &na);
        duofm_mesh_vertex_count(b, &nb);
        fprintf(stderr, "match: matched %s (%lu vertices) -> %s (%lu vertices)\n", argv[1],
                (unsigned long)na, argv[2], (unsigned long)nb);
        rc = write_map(result, argc == 4 ? argv[3] : NULL);
        if (rc == 0) rc = print_health(result);
    }
    duofm_match_free(result);
    duofm_mesh_free(b);
    duofm_mesh_free(a);
    return rc;
}
