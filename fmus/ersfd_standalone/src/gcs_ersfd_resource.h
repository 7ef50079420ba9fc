/* The reader of the standalone damper's resource files, shared by the surrogates (gcs_ersfd_library.c:
 * surrogates.txt, .gcsur files) and the packed elastic rings (gcs_ersfd_ring_library.c: rings.txt, .gcsring
 * files): the index walk, the header and meta block, the two arrays of doubles and the CRC-32 that closes a
 * file. Both formats are laid out alike (all little-endian):
 *
 *   0    char[8]   magic
 *   8    uint32    file format version
 *   12   uint32    n_meta
 *   16   uint64    n_a (doubles of the first array)
 *   24   uint64    n_b (doubles of the second array)
 *   32   char[16]  film
 *   48   char[16]  feed_holes
 *   ...  (the rest of the header: GcsFormat.header bytes in all)
 *        double[n_meta]  the meta block
 *        double[n_a], double[n_b]
 *        uint32    CRC-32 (zlib) of every byte before it
 *
 * It calls nothing of the damper: messages go into the caller's buffer, memory comes from the GcsHost given.
 */
#ifndef GCS_ERSFD_RESOURCE_H
#define GCS_ERSFD_RESOURCE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "gcs_ersfd_damper.h"

#define GCS_NAME_MAX 128
#define GCS_PATH_MAX 4096
#define GCS_RES_META_MAX 19   /* the longest meta block (.gcsring) */
#define GCS_RES_HEADER_MAX 144 /* the longest header (.gcsur) */
#define GCS_MAX_CANDIDATES 4096 /* files read from an index at most */

/* One file format, with the words of its messages. */
typedef struct {
    const char* magic;     /* 8 bytes with the terminating NUL */
    unsigned version;
    unsigned n_meta;
    size_t header;         /* bytes before the meta block */
    const char* index;     /* the index file of the resources folder */
    const char* kind;      /* "surrogate": "cannot open the surrogate index ..." */
    const char* file_kind; /* ".gcsur surrogate file": "resource x is not a .gcsur surrogate file (bad magic)" */
    const char* format;    /* "file format": "resource x has file format 2 with ..." */
    uint64_t min_a, min_b; /* the shortest arrays a file may declare */
} GcsFormat;

/* A file's identity, from its header and meta block. */
typedef struct {
    char name[GCS_NAME_MAX];
    double meta[GCS_RES_META_MAX];
    char film[16];
    char feed_holes[16];
    uint64_t n_a, n_b;
} GcsResFile;

/* The walk over an index: gcs_res_open, gcs_res_next until it returns 0 or -1, gcs_res_close. */
typedef struct {
    const GcsFormat* fmt;
    const char* dir;
    FILE* idx;
    char* msg;
    size_t cap;
    int n;              /* files read so far */
    GcsResFile closest; /* of those, the closest to the request (gcs_res_closer) */
    int n_closest;      /* its differences; -1: none */
} GcsResIndex;

/* 0 with the reason in msg when the index cannot be opened. */
int gcs_res_open(GcsResIndex* it, const GcsFormat* fmt, const char* dir, char* msg, size_t cap);
/* The next file the index lists, its header read: 1; 0 at the end (or after GCS_MAX_CANDIDATES files); -1
 * with the reason in msg when it cannot be opened or read. */
int gcs_res_next(GcsResIndex* it, GcsResFile* file);
void gcs_res_close(GcsResIndex* it);

/* Keep file as the walk's closest if it differs in fewer ways (n) from the request than the closest so far;
 * 1 when it matches (n == 0: the walk can stop). */
int gcs_res_closer(GcsResIndex* it, const GcsResFile* file, int n);

/* Read the arrays of file (opened again, its header read again), checked against the sizes its header
 * declared and the CRC-32: 1, or 0 with the reason in msg. *a and *b are set as soon as allocated (from
 * host); the caller frees them, on failure as well. */
int gcs_res_load(const GcsFormat* fmt, const char* dir, const GcsResFile* file, const GcsHost* host, double** a,
                 double** b, char* msg, size_t cap);

/* dir/name */
void gcs_res_path(const char* dir, const char* name, char* out, size_t cap);
/* CRC-32 (the zlib/PNG polynomial, as Python's zlib.crc32), continued from crc. */
uint32_t gcs_res_crc32(uint32_t crc, const unsigned char* p, size_t n);
uint32_t gcs_res_le_u32(const unsigned char* p);
uint64_t gcs_res_le_u64(const unsigned char* p);
double gcs_res_le_double(const unsigned char* p);

#endif
