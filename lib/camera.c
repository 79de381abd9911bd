/*
 * camera.c -- orthographic and perspective cameras: defaults, an orbit
 * that frames a volume, validation, and the ray through each pixel centre.
 */
#include "internal.h"

#include <math.h>
#include <string.h>

#define DEG_TO_RAD 0.017453292519943295

void wcast_camera_init(wcast_camera *camera)
{
    if (!camera) return;
    memset(camera, 0, sizeof *camera);
    camera->struct_size = (uint32_t)sizeof *camera;
    camera->projection = WCAST_PROJECTION_ORTHOGRAPHIC;
    /* Looking down -z at the origin, y up: a usable, valid camera. */
    camera->eye[2] = 1.0f;
    camera->up[1] = 1.0f;
    camera->fov_y_degrees = 30.0f;
    camera->ortho_height = 1.0f;
}

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const double a[3], const double b[3], double out[3])
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2],
           z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/* Normalises v in place; returns its former length. */
static double normalise3(double v[3])
{
    double len = sqrt(dot3(v, v));
    if (len > 0.0) {
        v[0] /= len;
        v[1] /= len;
        v[2] /= len;
    }
    return len;
}

/* The world centre and bounding-sphere radius of the box of voxel centres. */
static void volume_sphere(const wcast_volume *v, double centre[3], double *radius)
{
    double r2 = 0.0;
    int a;
    for (a = 0; a < 3; a++) {
        double extent = (double)(v->dims[a] - 1) * v->spacing[a];
        centre[a] = 0.5 * extent;
        r2 += 0.25 * extent * extent;
    }
    *radius = sqrt(r2);
}

wcast_status wcast_camera_orbit(const wcast_volume *volume, float azimuth_degrees,
                                float elevation_degrees, float zoom, float fov_y_degrees,
                                wcast_camera *camera, wcast_error *err)
{
    double centre[3], radius, az, el, out_dir[3], up[3], distance;
    int a;
    if (!volume || !camera)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_camera_orbit: %s is NULL",
                           volume ? "camera" : "volume");
    if (!isfinite(azimuth_degrees) || !isfinite(elevation_degrees) || !isfinite(zoom) ||
        !isfinite(fov_y_degrees))
        return wcast__fail(err, WCAST_ERR_NOT_FINITE,
                           "wcast_camera_orbit: azimuth %g, elevation %g, zoom %g, fov %g:"
                           " all must be finite",
                           (double)azimuth_degrees, (double)elevation_degrees, (double)zoom,
                           (double)fov_y_degrees);
    if (!(zoom > 0.0f))
        return wcast__fail(err, WCAST_ERR_INVALID, "wcast_camera_orbit: zoom %g must be > 0",
                           (double)zoom);
    if (fov_y_degrees < 0.0f || fov_y_degrees >= 180.0f)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "wcast_camera_orbit: fov_y_degrees %g must be 0 (orthographic)"
                           " or in (0, 180)",
                           (double)fov_y_degrees);

    volume_sphere(volume, centre, &radius);
    /* A one-voxel volume has no extent; frame one voxel's worth. */
    if (!(radius > 0.0)) radius = 0.5 * volume->spacing[0];
    az = azimuth_degrees * DEG_TO_RAD;
    el = elevation_degrees * DEG_TO_RAD;
    out_dir[0] = cos(el) * cos(az);
    out_dir[1] = cos(el) * sin(az);
    out_dir[2] = sin(el);
    /* The derivative with respect to elevation: +z at the equator, never
     * parallel to the view even straight above or below. */
    up[0] = -sin(el) * cos(az);
    up[1] = -sin(el) * sin(az);
    up[2] = cos(el);

    wcast_camera_init(camera);
    if (fov_y_degrees == 0.0f) {
        camera->projection = WCAST_PROJECTION_ORTHOGRAPHIC;
        camera->ortho_height = (float)(2.0 * radius / zoom);
        distance = 3.0 * radius; /* only the direction matters */
    } else {
        camera->projection = WCAST_PROJECTION_PERSPECTIVE;
        camera->fov_y_degrees = fov_y_degrees;
        /* At this distance the bounding sphere just fills the view height. */
        distance = radius / sin(0.5 * fov_y_degrees * DEG_TO_RAD) / zoom;
    }
    for (a = 0; a < 3; a++) {
        camera->target[a] = (float)centre[a];
        camera->eye[a] = (float)(centre[a] + distance * out_dir[a]);
        camera->up[a] = (float)up[a];
    }
    return wcast__ok(err);
}

wcast_status wcast__camera_validate(const wcast_camera *c, wcast_error *err)
{
    double forward[3], side[3], up[3];
    int a;
    if (!c) return wcast__fail(err, WCAST_ERR_NULL, "camera is NULL");
    if (!wcast__struct_size_ok(c->struct_size, (uint32_t)sizeof *c))
        return wcast__fail(err, WCAST_ERR_STRUCT_SIZE,
                           "wcast_camera.struct_size is %u, expected %u (call wcast_camera_init)",
                           (unsigned)c->struct_size, (unsigned)sizeof *c);
    if (c->projection != WCAST_PROJECTION_ORTHOGRAPHIC &&
        c->projection != WCAST_PROJECTION_PERSPECTIVE)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "camera projection %u: expected ORTHOGRAPHIC (0) or PERSPECTIVE (1)",
                           (unsigned)c->projection);
    for (a = 0; a < 3; a++)
        if (!isfinite(c->eye[a]) || !isfinite(c->target[a]) || !isfinite(c->up[a]))
            return wcast__fail(err, WCAST_ERR_NOT_FINITE,
                               "camera eye, target or up has a NaN or infinite coordinate");
    for (a = 0; a < 3; a++) {
        forward[a] = (double)c->target[a] - c->eye[a];
        up[a] = c->up[a];
    }
    if (normalise3(forward) == 0.0)
        return wcast__fail(err, WCAST_ERR_INVALID, "camera eye and target coincide");
    if (normalise3(up) == 0.0) return wcast__fail(err, WCAST_ERR_INVALID, "camera up is zero");
    cross3(forward, up, side);
    if (sqrt(dot3(side, side)) < 1e-6)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "camera up is parallel to the view direction (target - eye)");
    if (c->projection == WCAST_PROJECTION_PERSPECTIVE) {
        if (!isfinite(c->fov_y_degrees))
            return wcast__fail(err, WCAST_ERR_NOT_FINITE, "camera fov_y_degrees is not finite");
        if (!(c->fov_y_degrees > 0.0f && c->fov_y_degrees < 180.0f))
            return wcast__fail(err, WCAST_ERR_INVALID,
                               "camera fov_y_degrees %g must be in (0, 180)",
                               (double)c->fov_y_degrees);
    } else {
        if (!isfinite(c->ortho_height))
            return wcast__fail(err, WCAST_ERR_NOT_FINITE, "camera ortho_height is not finite");
        if (!(c->ortho_height > 0.0f))
            return wcast__fail(err, WCAST_ERR_INVALID, "camera ortho_height %g must be > 0",
                               (double)c->ortho_height);
    }
    return WCAST_OK;
}

void wcast__view_setup(const wcast_camera *c, const wcast_volume *volume, uint32_t width,
                       uint32_t height, wcast__view *view)
{
    double aspect = (double)width / (double)height, centre[3], radius, along;
    int a;
    memset(view, 0, sizeof *view);
    view->projection = c->projection;
    view->width = width;
    view->height = height;
    for (a = 0; a < 3; a++) {
        view->forward[a] = (double)c->target[a] - c->eye[a];
        view->up[a] = c->up[a];
        view->eye[a] = c->eye[a];
    }
    normalise3(view->forward);
    cross3(view->forward, view->up, view->right);
    normalise3(view->right);
    cross3(view->right, view->forward, view->up);
    normalise3(view->up);
    if (c->projection == WCAST_PROJECTION_PERSPECTIVE) {
        view->half_height = tan(0.5 * c->fov_y_degrees * DEG_TO_RAD);
        view->half_width = view->half_height * aspect;
    } else {
        view->half_height = 0.5 * c->ortho_height;
        view->half_width = view->half_height * aspect;
        volume_sphere(volume, centre, &radius);
        for (a = 0; a < 3; a++) centre[a] -= c->target[a];
        along = dot3(centre, view->forward);
        for (a = 0; a < 3; a++) view->plane_centre[a] = c->target[a] + along * view->forward[a];
    }
}

void wcast__view_ray(const wcast__view *view, uint32_t x, uint32_t y, double origin[3],
                     double direction[3])
{
    /* Pixel centres, in [-1, 1]: +1 is the right edge and the top row. */
    double sx = (2.0 * ((double)x + 0.5) / view->width - 1.0) * view->half_width;
    double sy = (1.0 - 2.0 * ((double)y + 0.5) / view->height) * view->half_height;
    int a;
    if (view->projection == WCAST_PROJECTION_PERSPECTIVE) {
        for (a = 0; a < 3; a++) {
            origin[a] = view->eye[a];
            direction[a] = view->forward[a] + sx * view->right[a] + sy * view->up[a];
        }
        normalise3(direction);
    } else {
        for (a = 0; a < 3; a++) {
            origin[a] = view->plane_centre[a] + sx * view->right[a] + sy * view->up[a];
            direction[a] = view->forward[a];
        }
    }
}
