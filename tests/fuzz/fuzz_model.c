/* libFuzzer harness: the model entry of tests/fuzz/entries.h.
 * Built and run by `make fuzz` (mk/hardening.mk). */
#include "entries.h"
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    fuzz_model_one(data, size);
    return 0;
}
