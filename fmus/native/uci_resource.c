/* The component resource file (uci_resource.h). */
#include "uci_resource.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint64_t rd_u64(const unsigned char *p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

static uint32_t rd_u32(const unsigned char *p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* The resource path is UTF-8 (a decoded file URI): Windows' fopen reads it in the ANSI code page, so there
   it goes through UTF-16 and _wfopen (a folder with a non-ASCII name). */
#ifdef _WIN32
#include <windows.h>
static FILE *open_utf8(const char *path) {
    int n = MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path, -1, NULL, 0);
    if (n <= 0) return NULL;
    wchar_t *w = (wchar_t *)malloc(sizeof(wchar_t) * (size_t)n);
    if (!w) return NULL;
    FILE *fh = MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path, -1, w, n) > 0 ? _wfopen(w, L"rb") : NULL;
    free(w);
    return fh;
}
#else
static FILE *open_utf8(const char *path) { return fopen(path, "rb"); }
#endif

int uci_resource_load(UciResource *res, const char *path, char *msg) {
    memset(res, 0, sizeof(*res));
    FILE *fh = open_utf8(path);
    if (!fh) {
        snprintf(msg, UCI_MSG, "cannot open the component resource %s", path);
        return 1;
    }
    fseek(fh, 0, SEEK_END);
    long size = ftell(fh);
    fseek(fh, 0, SEEK_SET);
    res->buf = (unsigned char *)malloc(size > 0 ? (size_t)size : 1);
    if (!res->buf || size < 16 || fread(res->buf, 1, (size_t)size, fh) != (size_t)size) {
        fclose(fh);
        snprintf(msg, UCI_MSG, "cannot read the component resource %s", path);
        return 1;
    }
    fclose(fh);
    res->size = (size_t)size;
    if (memcmp(res->buf, "UCIRES01", 8) != 0) {
        snprintf(msg, UCI_MSG, "%s is not a UCI component resource (bad magic)", path);
        return 1;
    }
    uint64_t count = rd_u64(res->buf + 8);
    if (count > 100000) {
        snprintf(msg, UCI_MSG, "%s: implausible record count", path);
        return 1;
    }
    res->records = (UciRecord *)calloc(count ? count : 1, sizeof(UciRecord));
    if (!res->records) {
        snprintf(msg, UCI_MSG, "out of memory reading %s", path);
        return 1;
    }
    res->count = (uint32_t)count;
    size_t pos = 16;
    for (uint64_t k = 0; k < count; k++) {
        if (pos + 80 > res->size) {
            snprintf(msg, UCI_MSG, "%s is truncated", path);
            return 1;
        }
        UciRecord *r = &res->records[k];
        memcpy(r->name, res->buf + pos, 32);
        r->name[31] = 0;
        r->type = rd_u32(res->buf + pos + 32);
        r->ndim = rd_u32(res->buf + pos + 36);
        for (int d = 0; d < 4; d++) r->shape[d] = rd_u64(res->buf + pos + 40 + 8 * d);
        r->nbytes = rd_u64(res->buf + pos + 72);
        pos += 80;
        if (r->nbytes > res->size - pos) {
            snprintf(msg, UCI_MSG, "%s is truncated (record %s)", path, r->name);
            return 1;
        }
        r->data = res->buf + pos;
        pos += (size_t)((r->nbytes + 7) / 8 * 8);
    }
    return 0;
}

void uci_resource_free(UciResource *res) {
    free(res->records);
    free(res->buf);
    memset(res, 0, sizeof(*res));
}

const UciRecord *uci_find(const UciResource *res, const char *name) {
    for (uint32_t k = 0; k < res->count; k++)
        if (strcmp(res->records[k].name, name) == 0) return &res->records[k];
    return NULL;
}

uint64_t uci_count_of(const UciRecord *r) {
    uint64_t n = 1;
    for (uint32_t d = 0; d < r->ndim; d++) n *= r->shape[d];
    return n;
}

const double *uci_f64(const UciResource *res, const char *name, uint64_t want, char *msg) {
    const UciRecord *r = uci_find(res, name);
    if (!r || r->type != 1 || (want && uci_count_of(r) != want)) {
        snprintf(msg, UCI_MSG, "component resource: record %s missing or of the wrong size", name);
        return NULL;
    }
    return (const double *)r->data;
}

char *uci_text(const UciResource *res, const char *name, char *msg) {
    const UciRecord *r = uci_find(res, name);
    if (!r || r->type != 3) {
        snprintf(msg, UCI_MSG, "component resource: text record %s missing", name);
        return NULL;
    }
    char *s = (char *)malloc(r->nbytes + 1);
    if (!s) return snprintf(msg, UCI_MSG, "out of memory"), NULL;
    memcpy(s, r->data, r->nbytes);
    s[r->nbytes] = 0;
    return s;
}

/* split a "\n"-joined list into count strings (the list itself is kept as the storage) */
char **uci_split(char *s, int *count) {
    int n = (*s) ? 1 : 0;
    for (char *p = s; *p; p++) n += *p == '\n';
    char **out = (char **)calloc(n ? n : 1, sizeof(char *));
    int k = 0;
    if (!out) return NULL;
    out[0] = s; /* also for no names: freed with out[0] */
    if (n) {
        k++;
        for (char *p = s; *p; p++)
            if (*p == '\n') {
                *p = 0;
                out[k++] = p + 1;
            }
    }
    *count = n;
    return out;
}

int uci_index_of(char **names, int n, const char *name) {
    for (int k = 0; k < n; k++)
        if (strcmp(names[k], name) == 0) return k;
    return -1;
}
