/*
 * dyndiag.h — C API of the module-side core of the parallel model.
 *
 * A software module links this library and, at start-up, creates a core from its module image (an
 * array of uint64_t produced by dyndiag from the synthesised model; see `dyndiag_live::plan`). Then,
 * on every exchange:
 *   - when a message arrives on in-edge `e`, pass its test words (one per slot) and reset markers to
 *     dd_core_receive;
 *   - when sending on out-edge `e`, get the words and markers to attach from dd_core_send.
 * Each call costs O(slots * d) word operations and allocates nothing. Edges are numbered locally:
 * in-edges 0..dd_core_ins()-1 and out-edges 0..dd_core_outs()-1, in the image's order.
 *
 * All functions return DD_OK (0) or a negative error code; they never abort on bad arguments.
 */
#ifndef DYNDIAG_H
#define DYNDIAG_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct dd_core dd_core;

enum {
    DD_OK = 0,
    DD_ERR_NULL = -1,        /* a null pointer where one is not allowed */
    DD_ERR_IMAGE = -2,       /* not a module image / unsupported version */
    DD_ERR_TRUNCATED = -3,   /* the image is shorter or longer than it says */
    DD_ERR_DIMENSIONS = -4,  /* dimensions out of range */
    DD_ERR_LINK = -5,        /* a slot names a link that does not exist */
    DD_ERR_EXCHANGE = -6,    /* edge index out of range */
    DD_ERR_LENGTH = -7       /* wrong number of words */
};

/* Create a core from a module image (the words are copied). On error returns NULL and, if `error` is
 * not NULL, stores the error code there. */
dd_core *dd_core_new(const uint64_t *image, size_t len, int32_t *error);

/* Free a core (NULL is allowed). */
void dd_core_free(dd_core *core);

/* Numbers of in-edges and out-edges, and slots of one of them (negative error code if out of range). */
int64_t dd_core_ins(const dd_core *core);
int64_t dd_core_outs(const dd_core *core);
int64_t dd_core_in_slots(const dd_core *core, size_t in_edge);
int64_t dd_core_out_slots(const dd_core *core, size_t out_edge);

/* A message arrived on `in_edge` with `n` test words and reset markers (0 or 1 each). */
int32_t dd_core_receive(dd_core *core, size_t in_edge, const uint64_t *words, const uint8_t *resets, size_t n);

/* The `n` test words and reset markers to attach to a message on `out_edge`. */
int32_t dd_core_send(dd_core *core, size_t out_edge, uint64_t *words, uint8_t *resets, size_t n);

/* Zero every link state. */
int32_t dd_core_clear(dd_core *core);

/* A short English description of an error code. */
const char *dd_strerror(int32_t code);

#ifdef __cplusplus
}
#endif

#endif /* DYNDIAG_H */
