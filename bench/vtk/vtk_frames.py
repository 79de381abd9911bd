"""
vtk_frames.py -- renders the scene of scene.py with VTK's CPU ray caster,
vtkFixedPointVolumeRayCastMapper, and times it per frame.

The ray casting runs on the CPU; OpenGL (Mesa's llvmpipe through OSMesa,
no display needed) only blends the finished ray-cast image over the
background. The time per frame is the mapper's own GetTimeToDraw(), which
spans its per-image setup, the ray casting and the image display; the wall
time of the whole RenderWindow.Render() is kept beside it.
"""
import os
import statistics
import time

# Before vtk is imported: render offscreen through OSMesa (no X display).
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")

import numpy as np  # noqa: E402
import vtk  # noqa: E402
from vtk.util import numpy_support  # noqa: E402

import scene  # noqa: E402


def make_image_data(samples, dims, spacing):
    """vtkImageData with origin 0 and the given spacing: voxel (i, j, k) sits
    at (i*sx, j*sy, k*sz), as in wavecast's world space."""
    img = vtk.vtkImageData()
    img.SetDimensions(*dims)
    img.SetSpacing(*spacing)
    img.SetOrigin(0.0, 0.0, 0.0)
    arr = numpy_support.numpy_to_vtk(samples.ravel(order="C"), deep=True,
                                     array_type=vtk.VTK_UNSIGNED_CHAR)
    arr.SetName("scalars")
    img.GetPointData().SetScalars(arr)
    return img


def make_property(shading, tf_points=None):
    opacity = vtk.vtkPiecewiseFunction()
    color = vtk.vtkColorTransferFunction()
    color.SetColorSpaceToRGB()
    for value, r, g, b, a in (tf_points or scene.TF_POINTS):
        opacity.AddPoint(value, a)
        color.AddRGBPoint(value, r, g, b)
    prop = vtk.vtkVolumeProperty()
    prop.SetScalarOpacity(opacity)
    prop.SetColor(color)
    prop.SetScalarOpacityUnitDistance(scene.OPACITY_UNIT_DISTANCE)
    prop.SetInterpolationTypeToLinear()
    prop.IndependentComponentsOn()
    prop.SetAmbient(scene.SHADE_AMBIENT)
    prop.SetDiffuse(scene.SHADE_DIFFUSE)
    prop.SetSpecular(scene.SHADE_SPECULAR)
    prop.SetSpecularPower(scene.SHADE_SPECULAR_POWER)
    if shading:
        prop.ShadeOn()
    else:
        prop.ShadeOff()
    return prop


class VtkRenderer:
    def __init__(self, samples, dims, spacing, width, height, shading, threads, tf_points=None):
        self.width, self.height = width, height
        self.image_data = make_image_data(samples, dims, spacing)
        self.mapper = m = vtk.vtkFixedPointVolumeRayCastMapper()
        m.SetInputData(self.image_data)
        m.SetBlendModeToComposite()
        m.AutoAdjustSampleDistancesOff()
        m.LockSampleDistanceToInputSpacingOff()
        step_world = scene.STEP_VOXELS * min(spacing)
        m.SetSampleDistance(step_world)
        m.SetInteractiveSampleDistance(step_world)
        m.SetImageSampleDistance(1.0)   # one ray per pixel
        m.SetMinimumImageSampleDistance(1.0)
        m.SetMaximumImageSampleDistance(1.0)
        m.IntermixIntersectingGeometryOff()
        m.SetNumberOfThreads(threads)
        self.volume = vtk.vtkVolume()
        self.volume.SetMapper(m)
        self.volume.SetProperty(make_property(shading, tf_points))
        self.ren = vtk.vtkRenderer()
        self.ren.SetBackground(*scene.BACKGROUND[:3])
        self.ren.AddVolume(self.volume)
        # A white headlight of intensity 1, both sides of a gradient lit, as
        # in wavecast. VTK's automatic light has ambient colour black, which
        # would drop the ambient term, so we bring our own.
        light = vtk.vtkLight()
        light.SetLightTypeToHeadlight()
        light.SetIntensity(1.0)
        light.SetAmbientColor(1.0, 1.0, 1.0)
        light.SetDiffuseColor(1.0, 1.0, 1.0)
        light.SetSpecularColor(1.0, 1.0, 1.0)
        self.ren.AutomaticLightCreationOff()
        self.ren.AddLight(light)
        self.ren.TwoSidedLightingOn()
        self.win = vtk.vtkRenderWindow()
        self.win.SetOffScreenRendering(1)
        self.win.SetMultiSamples(0)
        self.win.AddRenderer(self.ren)
        self.win.SetSize(width, height)
        self.window_class = self.win.GetClassName()

    def set_camera(self, cam):
        c = self.ren.GetActiveCamera()
        c.ParallelProjectionOn()
        c.SetPosition(*cam["eye"])
        c.SetFocalPoint(*cam["target"])
        c.SetViewUp(*cam["up"])
        # VTK's parallel scale is half the image height in world units.
        c.SetParallelScale(0.5 * cam["ortho_height"])
        # Near/far planes around the volume, or VTK clips it.
        self.ren.ResetCameraClippingRange()

    def render(self, cam):
        """Renders one frame; returns (mapper ms, Render() wall ms, Render()
        CPU ms of all the process' threads)."""
        self.set_camera(cam)
        c0, t0 = time.process_time(), time.perf_counter()
        self.win.Render()
        wall = (time.perf_counter() - t0) * 1e3
        cpu = (time.process_time() - c0) * 1e3
        return self.mapper.GetTimeToDraw() * 1e3, wall, cpu

    def read_rgb(self):
        """The frame as an (h, w, 3) uint8 array, row 0 at the top (VTK's
        row 0 is at the bottom)."""
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(self.win)
        grab.SetInputBufferTypeToRGB()
        grab.ReadFrontBufferOff()
        grab.Update()
        out = grab.GetOutput()
        w, h, _ = out.GetDimensions()
        assert (w, h) == (self.width, self.height), (w, h)
        rgb = numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, 3)
        return rgb[::-1].copy()


def render_frames(samples, dims, spacing, width, height, shading, threads, frames,
                  dump_frames, tf_points=None):
    """Renders the orbit; returns dict with per-frame times and the dumped
    frames' images. tf_points overrides the scene's transfer function."""
    r = VtkRenderer(samples, dims, spacing, width, height, shading, threads, tf_points)
    cams = scene.cameras(dims, spacing, frames)
    # Warm-up frame (not timed): builds VTK's tables, min-max volume and,
    # when shading, the encoded gradients, which it then reuses.
    r.render(cams[0])
    mapper_ms, wall_ms, cpu_ms, images = [], [], [], {}
    for f, cam in enumerate(cams):
        m, w, c = r.render(cam)
        mapper_ms.append(m)
        wall_ms.append(w)
        cpu_ms.append(c)
        if f in dump_frames:
            images[f] = r.read_rgb()
    return {
        "mapper_ms": mapper_ms,
        "wall_ms": wall_ms,
        "median_ms": statistics.median(mapper_ms),
        "median_wall_ms": statistics.median(wall_ms),
        "median_cpu_ms": statistics.median(cpu_ms),
        "images": images,
        "window_class": r.window_class,
        "threads_reported": r.mapper.GetNumberOfThreads(),
    }


if __name__ == "__main__":
    import sys
    path = sys.argv[1] if len(sys.argv) > 1 else "../shared/data/neghip_64x64x64_uint8.raw"
    dims = (64, 64, 64)
    data = np.fromfile(path, dtype=np.uint8).reshape(dims[2], dims[1], dims[0])
    for thr in (1, 2):
        res = render_frames(data, dims, (1.0, 1.0, 1.0), 512, 512, 0, thr, 10, [0])
        print(res["window_class"], thr, res["threads_reported"], "median %.1f ms (wall %.1f)"
              % (res["median_ms"], res["median_wall_ms"]))
    img = res["images"][0]
    print(img.shape, img.mean(), img.max())
