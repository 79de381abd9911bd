#!/usr/bin/env python3
"""FFI test: drive libwavecast.so from Python with ctypes only (no numpy).

Proves that the C ABI is usable from another language: the option structs
declared here have the sizes the library's _init functions write into
struct_size (so the layouts agree), errors come back as status + message,
and the scene of tests/ffi_scene.h rendered through ctypes gives exactly the
pixels that the C program tests/ffi_reference.c writes.

usage: ffi_ctypes.py LIBWAVECAST_SO REFERENCE_RGBA
"""
import ctypes as C
import sys

u32, i32, f32, vp = C.c_uint32, C.c_int32, C.c_float, C.c_void_p
PROGRESS = C.CFUNCTYPE(i32, vp, f32)


class Error(C.Structure):
    _fields_ = [("struct_size", u32), ("status", i32), ("message", C.c_char * 256)]


class VolumeDesc(C.Structure):
    _fields_ = [("struct_size", u32), ("sample_type", u32), ("dims", u32 * 3),
                ("spacing", f32 * 3), ("samples", vp), ("ownership", u32), ("allocator", vp)]


class AnalysisOptions(C.Structure):
    _fields_ = [("struct_size", u32), ("wavelet", u32), ("max_levels", u32),
                ("progress", PROGRESS), ("progress_user", vp), ("allocator", vp)]


class IndexOptions(C.Structure):
    _fields_ = [("struct_size", u32), ("error_bound", f32), ("rule", u32), ("guard", u32),
                ("guard_step_voxels", f32), ("max_level", u32), ("progress", PROGRESS),
                ("progress_user", vp), ("allocator", vp)]


class TfPoint(C.Structure):
    _fields_ = [("value", f32), ("r", f32), ("g", f32), ("b", f32), ("opacity", f32)]


class RenderOptions(C.Structure):
    _fields_ = [("struct_size", u32), ("mode", u32), ("step_voxels", f32),
                ("tf_points", C.POINTER(TfPoint)), ("tf_point_count", u32),
                ("opacity_unit_distance", f32), ("early_termination", f32),
                ("skip_empty", u32), ("shading", u32), ("max_level", u32),
                ("background", f32 * 4), ("allocator", vp)]


class Camera(C.Structure):
    _fields_ = [("struct_size", u32), ("projection", u32), ("eye", f32 * 3),
                ("target", f32 * 3), ("up", f32 * 3), ("fov_y_degrees", f32),
                ("ortho_height", f32)]


class Frame(C.Structure):
    _fields_ = [("struct_size", u32), ("width", u32), ("height", u32),
                ("rgba", C.POINTER(C.c_uint8)), ("rgba_stride", C.c_size_t),
                ("samples", C.POINTER(u32)), ("mean_level", C.POINTER(f32))]


class ImageOptions(C.Structure):
    _fields_ = [("struct_size", u32), ("threads", u32), ("tile_size", u32),
                ("progress", PROGRESS), ("progress_user", vp)]


def main():
    lib = C.CDLL(sys.argv[1])
    with open(sys.argv[2], "rb") as f:
        reference = f.read()
    failures = []
    passed = 0

    def check(cond, what):
        nonlocal passed
        if cond:
            passed += 1
        else:
            failures.append(what)
            print("FAIL ffi:", what)

    for name in ("wcast_volume_create", "wcast_analysis_create", "wcast_index_create",
                 "wcast_renderer_create", "wcast_camera_orbit", "wcast_render_image"):
        getattr(lib, name).restype = i32
    lib.wcast_status_string.restype = C.c_char_p
    lib.wcast_version_string.restype = C.c_char_p
    lib.wcast_frame_init.argtypes = [C.POINTER(Frame), u32, u32, C.POINTER(C.c_uint8)]
    lib.wcast_camera_orbit.argtypes = [vp, f32, f32, f32, f32, C.POINTER(Camera), C.POINTER(Error)]

    for cls, init in ((Error, "wcast_error_init"), (VolumeDesc, "wcast_volume_desc_init"),
                      (AnalysisOptions, "wcast_analysis_options_init"),
                      (IndexOptions, "wcast_index_options_init"),
                      (RenderOptions, "wcast_render_options_init"),
                      (Camera, "wcast_camera_init"), (ImageOptions, "wcast_image_options_init")):
        s = cls()
        getattr(lib, init)(C.byref(s))
        check(s.struct_size == C.sizeof(cls),
              "%s: library says %d bytes, ctypes layout %d" % (cls.__name__, s.struct_size, C.sizeof(cls)))
    check(lib.wcast_version_string().decode().count(".") == 2, "version string")

    n, w, h = 24, 48, 40
    voxels = (C.c_uint8 * (n * n * n))()
    for z in range(n):
        for y in range(n):
            for x in range(n):
                d = (x - 11) ** 2 + 2 * (y - 12) ** 2 + (z - 10) ** 2
                voxels[x + n * (y + n * z)] = 200 - d if d < 200 else 0

    err = Error()
    lib.wcast_error_init(C.byref(err))
    desc = VolumeDesc()
    lib.wcast_volume_desc_init(C.byref(desc))
    vol = vp()
    # Bad input first: zero dims must come back as WCAST_ERR_INVALID (2) with a message.
    st = lib.wcast_volume_create(C.byref(desc), C.byref(vol), C.byref(err))
    check(st == 2 and err.message, "zero dims: status %d, message %r" % (st, err.message))
    check(lib.wcast_status_string(st) == b"invalid argument", "status string")
    desc.dims[0] = desc.dims[1] = desc.dims[2] = n
    desc.samples = C.cast(voxels, vp)
    st = lib.wcast_volume_create(C.byref(desc), C.byref(vol), C.byref(err))
    check(st == 0, "volume: %r" % err.message)

    ao = AnalysisOptions()
    lib.wcast_analysis_options_init(C.byref(ao))
    ao.wavelet = 2  # WCAST_WAVELET_D4
    an = vp()
    check(lib.wcast_analysis_create(vol, C.byref(ao), C.byref(an), C.byref(err)) == 0,
          "analysis: %r" % err.message)
    io = IndexOptions()
    lib.wcast_index_options_init(C.byref(io))
    io.error_bound = 2.0
    idx = vp()
    check(lib.wcast_index_create(an, C.byref(io), C.byref(idx), C.byref(err)) == 0,
          "index: %r" % err.message)

    tf = (TfPoint * 3)(TfPoint(0, 0, 0, 0, 0), TfPoint(80, 0.2, 0.5, 1.0, 0.1),
                       TfPoint(200, 1.0, 0.4, 0.1, 0.9))
    ro = RenderOptions()
    lib.wcast_render_options_init(C.byref(ro))
    ro.mode = 1  # WCAST_MODE_ADAPTIVE
    ro.skip_empty = 1
    ro.tf_points = tf
    ro.tf_point_count = 3
    r = vp()
    check(lib.wcast_renderer_create(vol, idx, C.byref(ro), C.byref(r), C.byref(err)) == 0,
          "renderer: %r" % err.message)
    cam = Camera()
    check(lib.wcast_camera_orbit(vol, 40.0, 25.0, 1.2, 35.0, C.byref(cam), C.byref(err)) == 0,
          "camera: %r" % err.message)
    pixels = (C.c_uint8 * (w * h * 4))()
    frame = Frame()
    lib.wcast_frame_init(C.byref(frame), w, h, pixels)
    imo = ImageOptions()
    lib.wcast_image_options_init(C.byref(imo))
    imo.threads = 1
    calls = []

    def progress(user, fraction):
        calls.append(fraction)
        return 0

    imo.progress = PROGRESS(progress)
    check(lib.wcast_render_image(r, C.byref(cam), C.byref(frame), C.byref(imo), None,
                                 C.byref(err)) == 0, "render: %r" % err.message)
    check(len(calls) > 0 and abs(calls[-1] - 1.0) < 1e-6, "progress reached 1: %r" % calls[-3:])
    mine = bytes(pixels)
    check(len(reference) == len(mine), "reference size %d" % len(reference))
    diff = sum(1 for a, b in zip(mine, reference) if a != b)
    check(diff == 0, "%d of %d bytes differ from the C render" % (diff, len(mine)))
    check(any(mine[i] for i in range(0, len(mine), 4)), "image is not black")

    lib.wcast_renderer_destroy(r)
    lib.wcast_index_destroy(idx)
    lib.wcast_analysis_destroy(an)
    lib.wcast_volume_destroy(vol)
    print("ffi: %d passed, %d failed" % (passed, len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
