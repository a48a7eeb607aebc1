# quadfx-codegen and the safetensors reader/writer (host only).
