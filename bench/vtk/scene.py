"""
scene.py -- the frames both renderers draw, written once so VTK and wavecast
get the same numbers: volume, transfer function, camera orbit, image size.

Pure Python (no VTK), so the C driver's scene file and the VTK script come
from one place.
"""
import math

# One transfer function for both volumes (uint8 data, values 0..255).
# Value 0 (about half of each volume) is fully transparent, so empty-space
# skipping has something to skip; opacity is per unit distance (one voxel).
TF_POINTS = [
    # value, r, g, b, opacity
    (0.0, 0.0, 0.0, 0.0, 0.0),
    (30.0, 0.1, 0.2, 0.9, 0.0),
    (70.0, 0.2, 0.5, 1.0, 0.05),
    (120.0, 0.2, 0.9, 0.3, 0.15),
    (180.0, 1.0, 0.7, 0.1, 0.4),
    (255.0, 1.0, 1.0, 1.0, 0.9),
]
OPACITY_UNIT_DISTANCE = 1.0   # world units (spacing is 1: one voxel)
STEP_VOXELS = 0.5             # base sample distance, in voxels
BACKGROUND = (0.0, 0.0, 0.0, 1.0)
# wavecast's shading is fixed (lib/march.h: ambient + two-sided diffuse +
# specular with the half vector equal to the headlight direction); VTK's
# vtkVolumeProperty is set to the same weights. With VTK's headlight and
# two-sided lighting the half vector is the light direction too.
SHADE_AMBIENT = 0.25
SHADE_DIFFUSE = 0.65
SHADE_SPECULAR = 0.35
SHADE_SPECULAR_POWER = 32.0
START_AZIMUTH = 30.0
ELEVATION = 20.0
DEGREES_PER_FRAME = 3.0
ZOOM = 1.25                   # > 1: the volume fills more of the frame


def orbit_camera(dims, spacing, azimuth, elevation, zoom):
    """An orthographic camera orbiting the centre of the box of voxel centres,
    the same formula as wcast_camera_orbit: azimuth about +z, elevation above
    the xy plane, image height = bounding-sphere diameter / zoom."""
    extent = [(d - 1) * s for d, s in zip(dims, spacing)]
    centre = [0.5 * e for e in extent]
    radius = math.sqrt(sum(0.25 * e * e for e in extent))
    az, el = math.radians(azimuth), math.radians(elevation)
    out_dir = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
    up = (-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el))
    distance = 3.0 * radius
    eye = [c + distance * o for c, o in zip(centre, out_dir)]
    return {
        "eye": eye,
        "target": centre,
        "up": list(up),
        "ortho_height": 2.0 * radius / zoom,
    }


def cameras(dims, spacing, frames):
    return [orbit_camera(dims, spacing, START_AZIMUTH + DEGREES_PER_FRAME * f,
                         ELEVATION, ZOOM) for f in range(frames)]


def write_scene_file(path, volume_path, dims, spacing, width, height, shading,
                     threads, frames, dump_frames, dump_prefix):
    """The plain-text scene the C driver (wavecast_frames.c) reads."""
    with open(path, "w") as f:
        f.write("volume %s %d %d %d %.9g %.9g %.9g\n" % ((volume_path,) + tuple(dims) + tuple(spacing)))
        f.write("size %d %d\n" % (width, height))
        f.write("step %.9g\n" % STEP_VOXELS)
        f.write("unit %.9g\n" % OPACITY_UNIT_DISTANCE)
        f.write("background %.9g %.9g %.9g %.9g\n" % BACKGROUND)
        f.write("shading %d\n" % shading)
        f.write("threads %d\n" % threads)
        f.write("tf %d\n" % len(TF_POINTS))
        for p in TF_POINTS:
            f.write("%.9g %.9g %.9g %.9g %.9g\n" % p)
        cams = cameras(dims, spacing, frames)
        f.write("frames %d\n" % frames)
        for c in cams:
            f.write("camera %s %s %s %.9g\n" % (
                " ".join("%.9g" % v for v in c["eye"]),
                " ".join("%.9g" % v for v in c["target"]),
                " ".join("%.9g" % v for v in c["up"]),
                c["ortho_height"]))
        for k in dump_frames:
            f.write("dump %d %s\n" % (k, dump_prefix))
