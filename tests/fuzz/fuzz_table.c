/* libFuzzer harness: the table entry of tests/fuzz/entries.h.
 * Built and run by `make fuzz` (mk/hardening.mk). */
#include "entries.h"
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    fuzz_table_one(data, size);
    return 0;
}
