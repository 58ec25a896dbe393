/* A UCI component's resource file, resources/component.res (fmus/runtime.py describes it; the pythonfmu
 * kind reads the same file): little-endian, b"UCIRES01", uint64 count, then per record (each at a multiple
 * of 8 bytes) char name[32], uint32 type (1 float64, 2 int64, 3 UTF-8 text), uint32 ndim, uint64 shape[4],
 * uint64 nbytes, data, zero padding. */
#ifndef UCI_RESOURCE_H
#define UCI_RESOURCE_H

#include <stddef.h>
#include <stdint.h>

#include "uci_prefix.h"

#define UCI_MSG 512 /* every message buffer (char msg[UCI_MSG]) */

typedef struct {
    char name[32];
    uint32_t type; /* 1 float64, 2 int64, 3 text */
    uint32_t ndim;
    uint64_t shape[4];
    uint64_t nbytes;
    const unsigned char *data;
} UciRecord;

typedef struct {
    unsigned char *buf;
    size_t size;
    UciRecord *records;
    uint32_t count;
} UciResource;

/* 0: read (the path is UTF-8); otherwise msg says why */
int uci_resource_load(UciResource *res, const char *path, char *msg);
void uci_resource_free(UciResource *res);

const UciRecord *uci_find(const UciResource *res, const char *name); /* NULL: no such record */
uint64_t uci_count_of(const UciRecord *r);                           /* the number of values */
/* a float64 record of want values (0: any), or NULL and msg */
const double *uci_f64(const UciResource *res, const char *name, uint64_t want, char *msg);
/* a text record as a new NUL-terminated string (free it), or NULL and msg */
char *uci_text(const UciResource *res, const char *name, char *msg);
/* a "\n"-joined list into *count strings; the list itself is the storage (free(out[0]), free(out)) */
char **uci_split(char *s, int *count);
int uci_index_of(char **names, int n, const char *name); /* -1: absent */

#endif
