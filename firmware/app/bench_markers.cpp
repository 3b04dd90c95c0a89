#include "bench_markers.hpp"

// noipa: never inlined, cloned, merged with each other (identical code folding) or assumed not to touch
// memory, so each keeps its own address and the measured work stays between the two calls. The bodies differ
// so that no linker folds them either. Clang (the host fuzz build compiles this file too) has no noipa;
// noinline + optnone give it the same guarantees for two empty functions.
#if defined(__clang__)
#define AIREC_BENCH_MARKER __attribute__((noinline, optnone, used))
#else
#define AIREC_BENCH_MARKER __attribute__((noipa, used))
#endif

extern "C" AIREC_BENCH_MARKER void bench_tick_begin() {
  asm volatile("" ::: "memory");
}
extern "C" AIREC_BENCH_MARKER void bench_tick_end() {
  asm volatile("nop" ::: "memory");
}

// The whole tick (firmware/test/tick_bench.hpp): the Dynamixel codec, validation, the core step and the host
// link's encode. Distinct bodies again, so that nothing folds the four markers into one.
extern "C" AIREC_BENCH_MARKER void bench_full_tick_begin() {
  asm volatile("nop\n\tnop" ::: "memory");
}
extern "C" AIREC_BENCH_MARKER void bench_full_tick_end() {
  asm volatile("nop\n\tnop\n\tnop" ::: "memory");
}

// The codec + core figure (bench_markers.hpp): four more distinct bodies.
extern "C" AIREC_BENCH_MARKER void bench_codec_begin() {
  asm volatile("nop\n\tnop\n\tnop\n\tnop" ::: "memory");
}
extern "C" AIREC_BENCH_MARKER void bench_codec_pause() {
  asm volatile("nop\n\tnop\n\tnop\n\tnop\n\tnop" ::: "memory");
}
extern "C" AIREC_BENCH_MARKER void bench_codec_resume() {
  asm volatile("nop\n\tnop\n\tnop\n\tnop\n\tnop\n\tnop" ::: "memory");
}
extern "C" AIREC_BENCH_MARKER void bench_codec_end() {
  asm volatile("nop\n\tnop\n\tnop\n\tnop\n\tnop\n\tnop\n\tnop" ::: "memory");
}
