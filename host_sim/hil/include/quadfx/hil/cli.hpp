// Command line of host-in-the-loop: `quadfx-hil [options]`, and the hook for
// `quadfx-sim hil [options]` (the simulator's main forwards argc - 1, argv + 1 here).
#pragma once

namespace quadfx::hil {

/// Parses the options (CLI11; --help lists them), runs, prints; returns the exit status:
/// 0 ok, 2 bad options or link/QEMU failure, 3 the board used a corrupted frame or did not
/// exit cleanly, 4 a --require-* check failed, 77 --skip-missing-firmware and no ELF.
int hil_main(int argc, char** argv);

}  // namespace quadfx::hil
