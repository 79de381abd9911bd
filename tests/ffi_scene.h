/*
 * ffi_scene.h -- the scene the FFI test renders twice, once from C
 * (tests/ffi_reference.c) and once from Python through ctypes
 * (tests/ffi_ctypes.py, which restates these numbers): a 24^3 uint8 ball,
 * a three-point transfer function, D4 at E = 2, 48x40 pixels.
 */
#define FFI_N 24
#define FFI_W 48
#define FFI_H 40
#define FFI_E 2.0f
static unsigned char ffi_voxel(int x, int y, int z)
{
    int d = (x - 11) * (x - 11) + 2 * (y - 12) * (y - 12) + (z - 10) * (z - 10);
    return (unsigned char)(d < 200 ? 200 - d : 0);
}
