/*
 * fuzz.h - the entry point every fuzz target implements (libFuzzer's), so
 * the same targets build with clang -fsanitize=fuzzer or with driver.c.
 */
#ifndef MOCAP_FUZZ_H
#define MOCAP_FUZZ_H

#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#endif
