/* The reader of the standalone damper's resource files (gcs_ersfd_resource.h). */
#include "gcs_ersfd_resource.h"

#include <string.h>

/* ------------------------------------------------------------------ bytes */
/* The CRC-32 table is built on the stack (no global state). */
uint32_t gcs_res_crc32(uint32_t crc, const unsigned char* p, size_t n) {
    uint32_t table[256];
    size_t i;
    int k;
    for (i = 0; i < 256; ++i) {
        uint32_t c = (uint32_t)i;
        for (k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[i] = c;
    }
    crc = ~crc;
    for (i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

uint64_t gcs_res_le_u64(const unsigned char* p) {
    uint64_t v = 0;
    int i;
    for (i = 7; i >= 0; --i) v = (v << 8) | p[i];
    return v;
}

uint32_t gcs_res_le_u32(const unsigned char* p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

double gcs_res_le_double(const unsigned char* p) {
    uint64_t u = gcs_res_le_u64(p);
    double v;
    memcpy(&v, &u, sizeof v);
    return v;
}

void gcs_res_path(const char* dir, const char* name, char* out, size_t cap) {
    const size_t n = strlen(dir);
    const int slash = n > 0 && (dir[n - 1] == '/' || dir[n - 1] == '\\');
    snprintf(out, cap, "%s%s%s", dir, slash ? "" : "/", name);
}

/* ------------------------------------------------------------------ one file */
/* Read a file's header and meta block into c (c->name set by the caller): 1, or 0 with msg. */
static int read_header(const GcsFormat* fmt, FILE* f, GcsResFile* c, uint32_t* checksum, char* msg, size_t cap) {
    unsigned char head[GCS_RES_HEADER_MAX], meta[8 * GCS_RES_META_MAX];
    const size_t n_meta = 8 * (size_t)fmt->n_meta;
    unsigned i;
    if (fread(head, 1, fmt->header, f) != fmt->header || memcmp(head, fmt->magic, 8) != 0) {
        snprintf(msg, cap, "resource %s is not a %s (bad magic)", c->name, fmt->file_kind);
        return 0;
    }
    if (gcs_res_le_u32(head + 8) != fmt->version || gcs_res_le_u32(head + 12) != fmt->n_meta) {
        snprintf(msg, cap,
                 "resource %s has %s %u with %u meta values; this binary reads format %u with %d "
                 "(rebuild the FMU: gearcosim build-fmus --force)",
                 c->name, fmt->format, (unsigned)gcs_res_le_u32(head + 8), (unsigned)gcs_res_le_u32(head + 12),
                 fmt->version, (int)fmt->n_meta);
        return 0;
    }
    if (fread(meta, 1, n_meta, f) != n_meta) {
        snprintf(msg, cap, "resource %s is truncated (meta block)", c->name);
        return 0;
    }
    c->n_a = gcs_res_le_u64(head + 16);
    c->n_b = gcs_res_le_u64(head + 24);
    memcpy(c->film, head + 32, 16);
    c->film[15] = '\0';
    memcpy(c->feed_holes, head + 48, 16);
    c->feed_holes[15] = '\0';
    for (i = 0; i < fmt->n_meta; ++i) c->meta[i] = gcs_res_le_double(meta + 8 * i);
    *checksum = gcs_res_crc32(gcs_res_crc32(0u, head, fmt->header), meta, n_meta);
    return 1;
}

/* Read n little-endian doubles into dst, updating the checksum. */
static int read_doubles(FILE* f, double* dst, uint64_t n, uint32_t* checksum) {
    unsigned char buf[8 * 512];
    uint64_t done = 0;
    while (done < n) {
        const size_t chunk = (size_t)((n - done) < 512 ? (n - done) : 512);
        size_t i;
        if (fread(buf, 8, chunk, f) != chunk) return 0;
        *checksum = gcs_res_crc32(*checksum, buf, 8 * chunk);
        for (i = 0; i < chunk; ++i) dst[done + i] = gcs_res_le_double(buf + 8 * i);
        done += chunk;
    }
    return 1;
}

int gcs_res_load(const GcsFormat* fmt, const char* dir, const GcsResFile* c, const GcsHost* host, double** a,
                 double** b, char* msg, size_t cap) {
    char path[GCS_PATH_MAX + GCS_NAME_MAX];
    unsigned char tail[4];
    uint32_t checksum;
    GcsResFile again;
    FILE* f;
    int ok = 0;
    gcs_res_path(dir, c->name, path, sizeof path);
    f = fopen(path, "rb");
    if (!f) {
        snprintf(msg, cap, "cannot open the resource file %.2048s", path);
        return 0;
    }
    memcpy(again.name, c->name, sizeof again.name);
    if (!read_header(fmt, f, &again, &checksum, msg, cap)) goto done;
    if (c->n_a < fmt->min_a || c->n_a > 100000000u || c->n_b < fmt->min_b || c->n_b > 100000000u) {
        snprintf(msg, cap, "resource %s declares array sizes out of range", c->name);
        goto done;
    }
    *a = (double*)host->alloc(host->env, (size_t)c->n_a, sizeof(double));
    *b = (double*)host->alloc(host->env, (size_t)c->n_b, sizeof(double));
    if (!*a || !*b) {
        snprintf(msg, cap, "out of memory loading %s", c->name);
        goto done;
    }
    if (!read_doubles(f, *a, c->n_a, &checksum) || !read_doubles(f, *b, c->n_b, &checksum) ||
        fread(tail, 1, 4, f) != 4) {
        snprintf(msg, cap, "resource %s is truncated", c->name);
        goto done;
    }
    if (gcs_res_le_u32(tail) != checksum) {
        snprintf(msg, cap, "resource %s is corrupt (checksum mismatch)", c->name);
        goto done;
    }
    ok = 1;
done:
    fclose(f);
    return ok;
}

/* ------------------------------------------------------------------ the index */
int gcs_res_open(GcsResIndex* it, const GcsFormat* fmt, const char* dir, char* msg, size_t cap) {
    char path[GCS_PATH_MAX + GCS_NAME_MAX];
    it->fmt = fmt;
    it->dir = dir;
    it->msg = msg;
    it->cap = cap;
    it->n = 0;
    it->n_closest = -1;
    gcs_res_path(dir, fmt->index, path, sizeof path);
    it->idx = fopen(path, "r");
    if (it->idx) return 1;
    snprintf(msg, cap, "cannot open the %s index %.2048s (is the FMU's resources folder there?)", fmt->kind, path);
    return 0;
}

int gcs_res_next(GcsResIndex* it, GcsResFile* file) {
    char path[GCS_PATH_MAX + GCS_NAME_MAX], line[GCS_NAME_MAX + 2];
    while (it->n < GCS_MAX_CANDIDATES && fgets(line, sizeof line, it->idx)) {
        char* s = line;
        size_t n;
        FILE* f;
        uint32_t checksum;
        int ok;
        while (*s == ' ' || *s == '\t') ++s;
        n = strlen(s);
        while (n && (s[n - 1] == '\n' || s[n - 1] == '\r' || s[n - 1] == ' ')) s[--n] = '\0';
        if (!n || s[0] == '#') continue; /* '#' starts a comment */
        n = strlen(s) < GCS_NAME_MAX ? strlen(s) : GCS_NAME_MAX - 1;
        memcpy(file->name, s, n);
        file->name[n] = '\0';
        gcs_res_path(it->dir, s, path, sizeof path);
        f = fopen(path, "rb");
        if (!f) {
            snprintf(it->msg, it->cap, "the %s index lists %.2048s, which cannot be opened", it->fmt->kind, path);
            return -1;
        }
        ok = read_header(it->fmt, f, file, &checksum, it->msg, it->cap);
        fclose(f);
        if (!ok) return -1;
        ++it->n;
        return 1;
    }
    return 0;
}

int gcs_res_closer(GcsResIndex* it, const GcsResFile* file, int n) {
    if (it->n_closest < 0 || n < it->n_closest) {
        it->closest = *file;
        it->n_closest = n;
    }
    return n == 0;
}

void gcs_res_close(GcsResIndex* it) {
    if (it->idx) fclose(it->idx);
    it->idx = NULL;
}
