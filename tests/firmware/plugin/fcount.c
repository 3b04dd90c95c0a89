/* fcount: a QEMU TCG plugin that counts the guest instructions executed from the entry of one function to the
 * entry of another, every time, and reports the count per pass (min / mean / max) at exit.
 *
 *   qemu-system-arm ... -plugin ./libfcount.so,begin=0xADDR,end=0xADDR -d plugin -D fcount.log
 *
 * The firmware brackets one control tick's core step with bench_tick_begin() / bench_tick_end()
 * (firmware/app/bench_markers.hpp); tests/firmware/build_and_run.sh looks their addresses up with nm.
 * Instructions, not cycles: QEMU does not model the Cortex-M4's pipeline, flash wait states or FPU latencies.
 * Interrupt handlers that run inside the bracket are counted too (under -icount their timing is
 * deterministic).
 *
 * profile=1 also counts, per instruction address, what runs inside the bracket, and prints one line
 * "fcount-pc: 0xADDR N" per address at exit, for tests/firmware/profile_ticks.sh to sum per function (where
 * the instructions of a tick go). Only for images in the low 64 KiB (the budget's flash).
 *
 * pause=ADDR,resume=ADDR (each up to four times): see g_pause_addr below. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qemu_plugin_api.h"

QEMU_PLUGIN_EXPORT int qemu_plugin_version = 1;

static uint64_t g_executed; /* every guest instruction, counted inline */
static uint64_t g_begin_addr;
static uint64_t g_end_addr;
static uint64_t g_at_begin;
static int g_inside;
static uint64_t g_passes;
static uint64_t g_total;
static uint64_t g_min = UINT64_MAX;
static uint64_t g_max;
static int g_profile;
/* pause=ADDR / resume=ADDR (up to four of each): inside the bracket, what runs from a pause marker to the
 * next resume marker is not counted, so one figure can sum parts of a tick (the codec and the core step,
 * not the validation between them). */
#define FCOUNT_MAX_PAUSES 4
static uint64_t g_pause_addr[FCOUNT_MAX_PAUSES];
static uint64_t g_resume_addr[FCOUNT_MAX_PAUSES];
static int g_n_pause, g_n_resume;
static int g_paused;
static uint64_t g_paused_at;
static uint64_t g_skipped;
#define FCOUNT_PROFILE_SLOTS (65536 / 2) /* one per Thumb halfword of the 64 KiB flash budget */
static uint64_t g_pc_counts[FCOUNT_PROFILE_SLOTS];

static void on_insn_profiled(unsigned int vcpu, void* userdata) {
  (void)vcpu;
  if (g_inside && !g_paused) ++*(uint64_t*)userdata;
}

static void on_pause(unsigned int vcpu, void* userdata) {
  (void)vcpu;
  (void)userdata;
  if (!g_inside || g_paused) return;
  g_paused = 1;
  g_paused_at = g_executed;
}

static void on_resume(unsigned int vcpu, void* userdata) {
  (void)vcpu;
  (void)userdata;
  if (!g_inside || !g_paused) return;
  g_paused = 0;
  g_skipped += g_executed - g_paused_at;
}

static void on_begin(unsigned int vcpu, void* userdata) {
  (void)vcpu;
  (void)userdata;
  g_at_begin = g_executed;
  g_inside = 1;
  g_paused = 0;
  g_skipped = 0;
}

static void on_end(unsigned int vcpu, void* userdata) {
  (void)vcpu;
  (void)userdata;
  if (!g_inside) return;
  g_inside = 0;
  if (g_paused) g_skipped += g_executed - g_paused_at;
  g_paused = 0;
  const uint64_t n = g_executed - g_at_begin - g_skipped;
  g_total += n;
  ++g_passes;
  if (n < g_min) g_min = n;
  if (n > g_max) g_max = n;
}

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  const size_t n = qemu_plugin_tb_n_insns(tb);
  for (size_t i = 0; i < n; ++i) {
    struct qemu_plugin_insn* insn = qemu_plugin_tb_get_insn(tb, i);
    const uint64_t pc = qemu_plugin_insn_vaddr(insn);
    /* The callbacks run before the instruction; the inline add counts it. */
    if (pc == g_begin_addr)
      qemu_plugin_register_vcpu_insn_exec_cb(insn, on_begin, QEMU_PLUGIN_CB_NO_REGS, NULL);
    if (pc == g_end_addr) qemu_plugin_register_vcpu_insn_exec_cb(insn, on_end, QEMU_PLUGIN_CB_NO_REGS, NULL);
    for (int k = 0; k < g_n_pause; ++k)
      if (pc == g_pause_addr[k])
        qemu_plugin_register_vcpu_insn_exec_cb(insn, on_pause, QEMU_PLUGIN_CB_NO_REGS, NULL);
    for (int k = 0; k < g_n_resume; ++k)
      if (pc == g_resume_addr[k])
        qemu_plugin_register_vcpu_insn_exec_cb(insn, on_resume, QEMU_PLUGIN_CB_NO_REGS, NULL);
    qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &g_executed, 1);
    if (g_profile && pc < 65536)
      qemu_plugin_register_vcpu_insn_exec_cb(insn, on_insn_profiled, QEMU_PLUGIN_CB_NO_REGS,
                                             &g_pc_counts[pc / 2]);
  }
}

static void on_exit(qemu_plugin_id_t id, void* userdata) {
  (void)id;
  (void)userdata;
  char line[256];
  snprintf(line, sizeof line,
           "fcount: executed=%" PRIu64 " passes=%" PRIu64 " min=%" PRIu64 " mean=%" PRIu64 " max=%" PRIu64
           "\n",
           g_executed, g_passes, g_passes ? g_min : 0, g_passes ? g_total / g_passes : 0, g_max);
  qemu_plugin_outs(line);
  for (size_t i = 0; g_profile && i < FCOUNT_PROFILE_SLOTS; ++i) {
    if (g_pc_counts[i] == 0) continue;
    snprintf(line, sizeof line, "fcount-pc: 0x%zx %" PRIu64 "\n", i * 2, g_pc_counts[i]);
    qemu_plugin_outs(line);
  }
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t* info, int argc,
                                           char** argv) {
  (void)info;
  for (int i = 0; i < argc; ++i) {
    /* Thumb function addresses from nm may carry bit 0; instruction addresses never do. */
    if (strncmp(argv[i], "begin=", 6) == 0) g_begin_addr = strtoull(argv[i] + 6, NULL, 0) & ~(uint64_t)1;
    if (strncmp(argv[i], "end=", 4) == 0) g_end_addr = strtoull(argv[i] + 4, NULL, 0) & ~(uint64_t)1;
    if (strcmp(argv[i], "profile=1") == 0) g_profile = 1;
    if (strncmp(argv[i], "pause=", 6) == 0 && g_n_pause < FCOUNT_MAX_PAUSES)
      g_pause_addr[g_n_pause++] = strtoull(argv[i] + 6, NULL, 0) & ~(uint64_t)1;
    if (strncmp(argv[i], "resume=", 7) == 0 && g_n_resume < FCOUNT_MAX_PAUSES)
      g_resume_addr[g_n_resume++] = strtoull(argv[i] + 7, NULL, 0) & ~(uint64_t)1;
  }
  if (g_begin_addr == 0 || g_end_addr == 0 || g_begin_addr == g_end_addr) {
    qemu_plugin_outs("fcount: need distinct begin=ADDR and end=ADDR\n");
    return -1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, on_exit, NULL);
  return 0;
}
