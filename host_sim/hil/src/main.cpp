// quadfx-hil: host-in-the-loop (see quadfx/hil/hil.hpp and cli.hpp).
#include "quadfx/hil/cli.hpp"

int main(int argc, char** argv) { return quadfx::hil::hil_main(argc, argv); }
