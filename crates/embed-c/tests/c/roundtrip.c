/* Reads a module image and a script of exchanges, drives the core through the C API, and prints every
 * word and marker it is asked to send. Used by tests/c_api.rs, which compares with the Rust core. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include "dyndiag.h"

static uint64_t *read_words(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long bytes = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint64_t *w = malloc((size_t)bytes);
    *n = (size_t)bytes / 8;
    if (fread(w, 8, *n, f) != *n) { fclose(f); free(w); return NULL; }
    fclose(f);
    return w;
}

int main(int argc, char **argv) {
    if (argc != 3) { fprintf(stderr, "usage: roundtrip IMAGE SCRIPT\n"); return 2; }
    size_t len = 0;
    uint64_t *image = read_words(argv[1], &len);
    if (!image) { fprintf(stderr, "cannot read image\n"); return 2; }
    int32_t err = 0;
    dd_core *core = dd_core_new(image, len, &err);
    free(image);
    if (!core) { fprintf(stderr, "dd_core_new: %s\n", dd_strerror(err)); return 3; }
    /* Bad calls are errors, not crashes. */
    if (dd_core_receive(core, 9999, NULL, NULL, 0) != DD_ERR_EXCHANGE) return 4;
    if (dd_core_send(NULL, 0, NULL, NULL, 0) != DD_ERR_NULL) return 4;
    uint64_t junk[2] = {1, 2};
    if (dd_core_new(junk, 2, &err) != NULL || err != DD_ERR_IMAGE) return 4;
    if (dd_core_new(NULL, 0, &err) != NULL || err != DD_ERR_NULL) return 4;
    uint64_t words[DD_MAX_SLOTS];
    uint8_t resets[DD_MAX_SLOTS];
    /* Overlapping output buffers are refused (tests/send_buffers.rs checks that nothing changes). */
    int64_t n0 = dd_core_outs(core) > 0 ? dd_core_out_slots(core, 0) : 0;
    if (n0 > 0 && dd_core_send(core, 0, words, (uint8_t *)words, (size_t)n0) != DD_ERR_OVERLAP) return 4;
    printf("ins %" PRId64 " outs %" PRId64 "\n", dd_core_ins(core), dd_core_outs(core));
    FILE *s = fopen(argv[2], "r");
    if (!s) return 2;
    char op;
    unsigned long e, n;
    while (fscanf(s, " %c %lu %lu", &op, &e, &n) == 3) {
        if (n > DD_MAX_SLOTS) return 5;
        if (op == 'r') {
            for (unsigned long k = 0; k < n; k++) {
                unsigned long long w; unsigned r;
                if (fscanf(s, " %llu %u", &w, &r) != 2) return 5;
                words[k] = (uint64_t)w; resets[k] = (uint8_t)r;
            }
            int32_t rc = dd_core_receive(core, e, words, resets, n);
            if (rc != DD_OK) { fprintf(stderr, "receive: %s\n", dd_strerror(rc)); return 6; }
        } else {
            int32_t rc = dd_core_send(core, e, words, resets, n);
            if (rc != DD_OK) { fprintf(stderr, "send: %s\n", dd_strerror(rc)); return 6; }
            printf("send %lu", e);
            for (unsigned long k = 0; k < n; k++) printf(" %llu:%u", (unsigned long long)words[k], resets[k]);
            printf("\n");
        }
    }
    fclose(s);
    dd_core_free(core);
    return 0;
}
