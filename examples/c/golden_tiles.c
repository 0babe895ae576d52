/*
 * Checks the C API's tile coding against the golden vectors of the Rust tests
 * (tests/data/README.md): tile_hash.txt (our version-1 hash: `hash` and `tiles` rows)
 * and tiles3_coords.txt (tiles3.py's raw coordinates).
 *
 * Usage: golden_tiles <tests/data directory>
 * Prints the number of rows checked and exits 1 on the first difference.
 */
#include "td_transfer.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_ROW 256

static int failures = 0;

static void mismatch(const char *file, int line, const char *what) {
    char detail[TDT_MESSAGE_MAX];
    if (tdt_last_error_message(detail, sizeof detail, NULL) != TDT_STATUS_OK) {
        detail[0] = '\0';
    }
    fprintf(stderr, "%s:%d: %s (%s)\n", file, line, what, detail);
    ++failures;
}

/* Splits `line` into whitespace-separated tokens; returns their number. */
static size_t split(char *line, char **tokens, size_t cap) {
    size_t n = 0;
    for (char *t = strtok(line, " \t\r\n"); t != NULL && n < cap; t = strtok(NULL, " \t\r\n")) {
        tokens[n++] = t;
    }
    return n;
}

static FILE *open_data(const char *dir, const char *name) {
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(1);
    }
    return f;
}

static long check_hash_file(const char *dir) {
    FILE *f = open_data(dir, "tile_hash.txt");
    char line[8192];
    char *tok[MAX_ROW];
    long rows = 0;
    int lineno = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        ++lineno;
        if (line[0] == '#') {
            continue;
        }
        size_t n = split(line, tok, MAX_ROW);
        if (n == 0) {
            continue;
        }
        size_t k = 1;
        uint32_t bits = (uint32_t)strtoul(tok[k++], NULL, 10);
        if (strcmp(tok[0], "hash") == 0) {
            size_t nc = strtoul(tok[k++], NULL, 10);
            int64_t coords[64];
            for (size_t i = 0; i < nc; ++i) {
                coords[i] = strtoll(tok[k++], NULL, 10);
            }
            ++k; /* ':' */
            uint32_t want = (uint32_t)strtoul(tok[k], NULL, 10), got = 0;
            if (tdt_tile_index(bits, coords, nc, &got) != TDT_STATUS_OK || got != want) {
                mismatch("tile_hash.txt", lineno, "hash differs");
            }
        } else if (strcmp(tok[0], "tiles") == 0) {
            uint32_t tilings = (uint32_t)strtoul(tok[k++], NULL, 10);
            size_t nf = strtoul(tok[k++], NULL, 10);
            double floats[32];
            for (size_t i = 0; i < nf; ++i) {
                floats[i] = strtod(tok[k++], NULL);
            }
            size_t ni = strtoul(tok[k++], NULL, 10);
            int64_t ints[32];
            for (size_t i = 0; i < ni; ++i) {
                ints[i] = strtoll(tok[k++], NULL, 10);
            }
            ++k; /* ':' */
            uint32_t got[MAX_ROW];
            if (tdt_tiles_hashed(bits, tilings, floats, nf, ints, ni, got, tilings) !=
                TDT_STATUS_OK) {
                mismatch("tile_hash.txt", lineno, "tiles failed");
                continue;
            }
            for (uint32_t t = 0; t < tilings; ++t) {
                if (got[t] != (uint32_t)strtoul(tok[k + t], NULL, 10)) {
                    mismatch("tile_hash.txt", lineno, "tile index differs");
                    break;
                }
            }
        } else {
            continue;
        }
        ++rows;
    }
    fclose(f);
    return rows;
}

static long check_coords_file(const char *dir) {
    FILE *f = open_data(dir, "tiles3_coords.txt");
    char line[8192];
    char *tok[MAX_ROW];
    long rows = 0;
    int lineno = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        ++lineno;
        if (line[0] == '#') {
            continue;
        }
        size_t n = split(line, tok, MAX_ROW);
        if (n == 0) {
            continue;
        }
        size_t k = 0;
        uint32_t tilings = (uint32_t)strtoul(tok[k++], NULL, 10);
        size_t nf = strtoul(tok[k++], NULL, 10);
        double floats[32];
        for (size_t i = 0; i < nf; ++i) {
            floats[i] = strtod(tok[k++], NULL);
        }
        size_t ni = strtoul(tok[k++], NULL, 10);
        int64_t ints[32];
        for (size_t i = 0; i < ni; ++i) {
            ints[i] = strtoll(tok[k++], NULL, 10);
        }
        ++k; /* ':' */
        for (uint32_t t = 0; t < tilings && k + t < n; ++t) {
            int64_t got[TDT_MAX_COORDINATES];
            size_t len = 0;
            if (tdt_tiling_coordinates(tilings, t, floats, nf, ints, ni, got, TDT_MAX_COORDINATES,
                                       &len) != TDT_STATUS_OK) {
                mismatch("tiles3_coords.txt", lineno, "coordinates failed");
                break;
            }
            /* tok[k + t] is "c0,c1,...". */
            char *cursor = tok[k + t];
            size_t i = 0;
            int same = 1;
            while (*cursor != '\0') {
                char *end = NULL;
                long long c = strtoll(cursor, &end, 10);
                if (i >= len || got[i] != c) {
                    same = 0;
                }
                ++i;
                cursor = (*end == ',') ? end + 1 : end;
            }
            if (!same || i != len) {
                mismatch("tiles3_coords.txt", lineno, "coordinates differ");
                break;
            }
        }
        ++rows;
    }
    fclose(f);
    return rows;
}

int main(int argc, char **argv) {
    const char *dir = argc > 1 ? argv[1] : "tests/data";
    long hashed = check_hash_file(dir);
    long coords = check_coords_file(dir);
    printf("golden tiles: %ld tile_hash.txt rows, %ld tiles3_coords.txt rows, %d differences\n",
           hashed, coords, failures);
    return failures == 0 && hashed > 0 && coords > 0 ? 0 : 1;
}
