// Keeps quadfx_weights a valid library before any model has been generated.
namespace quadfx::weights { int anchor() { return 0; } }
