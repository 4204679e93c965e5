/* Whether the compiler can target the width asked for (tests/c_header.rs): only the freestanding
 * headers dyndiag.h includes. */
#include <stddef.h>
#include <stdint.h>
typedef size_t probe_size;
typedef uint64_t probe_word;
