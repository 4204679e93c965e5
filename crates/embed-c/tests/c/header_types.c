/* Compiled (syntax and types only, freestanding) by tests/c_header.rs for 32- and 64-bit targets, as
 * C99, C11 and C17 and as C++11: the header must compile cleanly everywhere, and its prototypes must
 * have the types the Rust functions have (i64, i32, u64, u8, usize) whatever the target's `int` and
 * `long`.
 * DD_POINTER_BYTES is the target's pointer size, passed by the test so that a compiler ignoring -m32
 * cannot pass unnoticed. */
#include "dyndiag.h"

#if defined(__cplusplus)
#define CHECK(cond, name) static_assert(cond, #name)
#elif defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L
#define CHECK(cond, name) _Static_assert(cond, #name)
#else
#define CHECK(cond, name) typedef char check_##name[(cond) ? 1 : -1]
#endif

#ifndef DD_POINTER_BYTES
#error "DD_POINTER_BYTES (the target's pointer size) must be defined"
#endif

/* The widths the Rust side has on every target. */
CHECK(sizeof(int64_t) == 8, int64_is_i64);
CHECK(sizeof(uint64_t) == 8, uint64_is_u64);
CHECK(sizeof(int32_t) == 4, int32_is_i32);
CHECK(sizeof(uint8_t) == 1, uint8_is_u8);
CHECK(sizeof(void *) == DD_POINTER_BYTES, target_is_the_one_asked_for);
/* Rust's usize is pointer-sized; size_t stands for it. */
CHECK(sizeof(size_t) == sizeof(void *), size_t_is_usize);

/* The error codes and the slot limit fit the types that carry them. */
CHECK(DD_OK == 0, ok_is_zero);
CHECK(DD_ERR_NULL < 0 && DD_ERR_IMAGE < 0 && DD_ERR_TRUNCATED < 0 && DD_ERR_DIMENSIONS < 0, errors_negative);
CHECK(DD_ERR_LINK < 0 && DD_ERR_EXCHANGE < 0 && DD_ERR_LENGTH < 0 && DD_ERR_OVERLAP < 0, more_errors_negative);
CHECK(DD_MAX_SLOTS > 0 && DD_MAX_SLOTS <= 65535, max_slots_fits);

/* Every prototype, as a pointer of the exact type the Rust signature implies: a mismatch is an
 * incompatible-pointer warning, an error under -Werror. */
dd_core *(*const check_new)(const uint64_t *, size_t, int32_t *) = dd_core_new;
void (*const check_free)(dd_core *) = dd_core_free;
int64_t (*const check_ins)(const dd_core *) = dd_core_ins;
int64_t (*const check_outs)(const dd_core *) = dd_core_outs;
int64_t (*const check_in_slots)(const dd_core *, size_t) = dd_core_in_slots;
int64_t (*const check_out_slots)(const dd_core *, size_t) = dd_core_out_slots;
int32_t (*const check_receive)(dd_core *, size_t, const uint64_t *, const uint8_t *, size_t) = dd_core_receive;
int32_t (*const check_send)(dd_core *, size_t, uint64_t *, uint8_t *, size_t) = dd_core_send;
int32_t (*const check_clear)(dd_core *) = dd_core_clear;
const char *(*const check_strerror)(int32_t) = dd_strerror;
