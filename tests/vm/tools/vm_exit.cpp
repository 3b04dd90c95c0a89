// Ends the VM with a verdict: writes its argument to QEMU's isa-debug-exit device (I/O port 0xf4), which
// makes QEMU exit with status (value << 1) | 1: 16 -> 33 (pass), 17 -> 35 (fail). Runs as /init's last
// command.
#include <sys/io.h>

#include <cstdio>
#include <cstdlib>

namespace {
constexpr unsigned short kDebugExitPort = 0xf4;  // -device isa-debug-exit,iobase=0xf4,iosize=0x04
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: vm_exit VALUE   (QEMU then exits with 2*VALUE+1)\n");
    return 2;
  }
  const long value = std::strtol(argv[1], nullptr, 0);
  if (ioperm(kDebugExitPort, 4, 1) != 0) {
    std::perror("vm_exit: ioperm (needs root inside the VM)");
    return 1;
  }
  outb(static_cast<unsigned char>(value), kDebugExitPort);
  // Only reached without the device: the caller then powers off and the harness sees no verdict.
  std::fprintf(stderr, "vm_exit: no isa-debug-exit device at 0x%x\n", kDebugExitPort);
  return 1;
}
