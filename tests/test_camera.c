/*
 * test_camera.c -- cameras do what the header says: wcast_camera_init is
 * valid; wcast_camera_orbit aims at the centre of the box of voxel centres
 * from the given azimuth (about +z) and elevation (above xy), frames the
 * whole box (every corner inside the view, the bounding sphere filling its
 * height), zoom magnifies, fov 0 is orthographic, straight up/down works;
 * pixel rays go through pixel centres with row 0 at the top and x to the
 * right; orthographic origins lie on the plane through the volume centre;
 * bad cameras and bad orbit arguments give the documented status and
 * leave the camera untouched.
 */
#include "check.h"
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846

static double dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static wcast_volume *make_volume(uint32_t nx, uint32_t ny, uint32_t nz, const float spacing[3])
{
    static uint8_t data[40 * 30 * 20];
    wcast_volume_desc vd;
    wcast_volume *v = NULL;
    wcast_volume_desc_init(&vd);
    vd.dims[0] = nx;
    vd.dims[1] = ny;
    vd.dims[2] = nz;
    memcpy(vd.spacing, spacing, sizeof vd.spacing);
    vd.samples = data;
    wcast_volume_create(&vd, &v, NULL);
    return v;
}

static void test_defaults(void)
{
    wcast_camera c;
    wcast_error err;
    wcast_error_init(&err);
    memset(&c, 0xff, sizeof c);
    wcast_camera_init(&c);
    CHECK(c.struct_size == sizeof c && c.projection == WCAST_PROJECTION_ORTHOGRAPHIC,
          "camera_init fields");
    CHECK(wcast__camera_validate(&c, &err) == WCAST_OK, "default camera invalid: %s",
          err.message);
    c.projection = WCAST_PROJECTION_PERSPECTIVE;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_OK, "default fov invalid: %s", err.message);
    wcast_camera_init(NULL); /* must not crash */
}

/* Orbit geometry for several views of an anisotropic, non-cubic volume. */
static void test_orbit(void)
{
    const float spacing[3] = {0.5f, 1.0f, 2.0f};
    wcast_volume *v = make_volume(40, 30, 20, spacing);
    double centre[3] = {39 * 0.5 / 2, 29 * 1.0 / 2, 19 * 2.0 / 2}, radius;
    static const float views[][2] = {{0, 0}, {30, 20}, {-135, -60}, {90, 89.5f}, {200, -10}};
    int i, fi, zi;
    radius = sqrt(centre[0] * centre[0] + centre[1] * centre[1] + centre[2] * centre[2]);
    CHECK(v != NULL, "volume");
    if (!v) return;
    for (i = 0; i < (int)(sizeof views / sizeof views[0]); i++)
        for (fi = 0; fi < 2; fi++)
            for (zi = 0; zi < 2; zi++) {
                float fov = fi ? 40.0f : 0.0f, zoom = zi ? 2.0f : 1.0f;
                double az = views[i][0] * PI / 180, el = views[i][1] * PI / 180;
                double expect_dir[3], back[3], len = 0.0, worst = 0.0;
                wcast_camera c;
                wcast_error err;
                wcast__view view;
                int a, corner;
                wcast_error_init(&err);
                CHECK(wcast_camera_orbit(v, views[i][0], views[i][1], zoom, fov, &c, &err) ==
                          WCAST_OK,
                      "orbit: %s", err.message);
                CHECK(wcast__camera_validate(&c, &err) == WCAST_OK, "orbit camera invalid: %s",
                      err.message);
                CHECK(c.projection == (fi ? WCAST_PROJECTION_PERSPECTIVE
                                          : WCAST_PROJECTION_ORTHOGRAPHIC),
                      "fov %g projection", (double)fov);
                expect_dir[0] = cos(el) * cos(az);
                expect_dir[1] = cos(el) * sin(az);
                expect_dir[2] = sin(el);
                for (a = 0; a < 3; a++) {
                    CHECK(fabs(c.target[a] - centre[a]) < 1e-4, "target[%d] %g, centre %g", a,
                          (double)c.target[a], centre[a]);
                    back[a] = (double)c.eye[a] - c.target[a];
                    len += back[a] * back[a];
                }
                len = sqrt(len);
                for (a = 0; a < 3; a++) back[a] /= len;
                CHECK(dot(back, expect_dir) > 1.0 - 1e-6, "view %d: eye not at az/el", i);
                wcast__view_setup(&c, v, 64, 64, &view);
                CHECK(fabs(dot(view.up, view.forward)) < 1e-9, "up not orthogonal");
                /* Up leans to +z (elevation below 90). */
                CHECK(view.up[2] > 0.0, "view %d: image up points down (%g)", i, view.up[2]);
                /* Every corner of the box inside the view, and the bounding
                 * sphere filling its height: the widest corner reaches at
                 * least 1/sqrt(3) of it (a corner of a cube on the sphere). */
                for (corner = 0; corner < 8; corner++) {
                    double p[3], rel[3], x, y, depth;
                    for (a = 0; a < 3; a++) {
                        p[a] = (corner >> a) & 1 ? 2.0 * centre[a] : 0.0;
                        rel[a] = p[a] - (fi ? view.eye[a] : c.target[a]);
                    }
                    x = dot(rel, view.right);
                    y = dot(rel, view.up);
                    depth = dot(rel, view.forward);
                    if (fi) {
                        CHECK(depth > 0.0 || zoom > 1.0f, "corner behind the eye");
                        if (depth <= 0.0) continue;
                        x /= depth * view.half_height;
                        y /= depth * view.half_height;
                    } else {
                        x /= view.half_height;
                        y /= view.half_height;
                    }
                    if (fabs(x) > worst) worst = fabs(x);
                    if (fabs(y) > worst) worst = fabs(y);
                }
                if (zoom == 1.0f)
                    CHECK(worst <= 1.0 + 1e-5 && worst > 0.45,
                          "view %d fov %g: corners reach %g of the half height", i,
                          (double)fov, worst);
                if (!fi)
                    CHECK(fabs(c.ortho_height - 2.0 * radius / zoom) < 1e-3,
                          "ortho height %g, expected %g", (double)c.ortho_height,
                          2.0 * radius / zoom);
                else
                    CHECK(fabs(len * sin(20.0 * PI / 180) * zoom - radius) < 1e-3,
                          "perspective distance %g does not frame radius %g", len, radius);
            }
    {
        /* Straight down: up must not be parallel to the view. */
        wcast_camera c;
        CHECK(wcast_camera_orbit(v, 10.0f, 90.0f, 1.0f, 30.0f, &c, NULL) == WCAST_OK &&
                  wcast__camera_validate(&c, NULL) == WCAST_OK,
              "elevation 90 camera invalid");
        CHECK(wcast_camera_orbit(v, 10.0f, -90.0f, 1.0f, 0.0f, &c, NULL) == WCAST_OK &&
                  wcast__camera_validate(&c, NULL) == WCAST_OK,
              "elevation -90 camera invalid");
    }
    wcast_volume_destroy(v);
}

static void test_orbit_errors(void)
{
    const float one[3] = {1, 1, 1};
    wcast_volume *v = make_volume(8, 8, 8, one);
    wcast_camera c, before;
    wcast_error err;
    struct {
        float az, el, zoom, fov;
        wcast_status st;
    } bad[] = {{0, 0, 0, 0, WCAST_ERR_INVALID},         {0, 0, -1, 0, WCAST_ERR_INVALID},
               {0, 0, NAN, 0, WCAST_ERR_NOT_FINITE},    {NAN, 0, 1, 0, WCAST_ERR_NOT_FINITE},
               {0, INFINITY, 1, 0, WCAST_ERR_NOT_FINITE}, {0, 0, 1, -5, WCAST_ERR_INVALID},
               {0, 0, 1, 180, WCAST_ERR_INVALID},       {0, 0, 1, NAN, WCAST_ERR_NOT_FINITE}};
    size_t i;
    wcast_error_init(&err);
    memset(&before, 0x42, sizeof before);
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        wcast_status st;
        c = before;
        st = wcast_camera_orbit(v, bad[i].az, bad[i].el, bad[i].zoom, bad[i].fov, &c, &err);
        CHECK(st == bad[i].st && err.message[0], "orbit case %zu: status %d", i, (int)st);
        CHECK(memcmp(&c, &before, sizeof c) == 0, "orbit case %zu wrote the camera", i);
    }
    CHECK(wcast_camera_orbit(NULL, 0, 0, 1, 0, &c, &err) == WCAST_ERR_NULL, "NULL volume");
    CHECK(wcast_camera_orbit(v, 0, 0, 1, 0, NULL, &err) == WCAST_ERR_NULL, "NULL camera");
    CHECK(wcast_camera_orbit(v, 0, 0, 1, 179.0f, &c, &err) == WCAST_OK, "fov 179");
    wcast_volume_destroy(v);
}

static void test_validate(void)
{
    wcast_camera good, c;
    wcast_error err;
    wcast_error_init(&err);
    wcast_camera_init(&good);
    c = good;
    c.struct_size = 0;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_STRUCT_SIZE, "struct_size");
    CHECK(wcast__camera_validate(NULL, &err) == WCAST_ERR_NULL, "NULL");
    c = good;
    c.projection = 2;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_INVALID, "projection 2");
    c = good;
    c.target[1] = NAN;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_NOT_FINITE, "NaN target");
    c = good;
    c.up[2] = INFINITY;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_NOT_FINITE, "inf up");
    c = good;
    memcpy(c.eye, c.target, sizeof c.eye);
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_INVALID, "eye == target");
    c = good;
    memset(c.up, 0, sizeof c.up);
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_INVALID, "zero up");
    c = good;
    c.up[0] = 0;
    c.up[1] = 0;
    c.up[2] = -3;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_INVALID && strstr(err.message, "parallel"),
          "up parallel to view: %s", err.message);
    c = good;
    c.ortho_height = 0;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_INVALID, "ortho height 0");
    c.ortho_height = NAN;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_NOT_FINITE, "ortho height NaN");
    /* An orthographic camera ignores fov, a perspective one ortho_height. */
    c = good;
    c.fov_y_degrees = -1;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_OK, "ortho ignores fov");
    c.projection = WCAST_PROJECTION_PERSPECTIVE;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_INVALID, "fov -1");
    c.fov_y_degrees = 0;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_INVALID, "fov 0");
    c.fov_y_degrees = 180;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_INVALID, "fov 180");
    c.fov_y_degrees = NAN;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_ERR_NOT_FINITE, "fov NaN");
    c.fov_y_degrees = 60;
    c.ortho_height = -1;
    CHECK(wcast__camera_validate(&c, &err) == WCAST_OK, "perspective ignores ortho_height");
}

/* Pixel rays: centres, row 0 on top, x to the right. */
static void test_rays(void)
{
    const float one[3] = {1, 1, 1};
    wcast_volume *v = make_volume(21, 21, 21, one);
    wcast_camera c;
    wcast__view view;
    double o[3], d[3], o2[3], d2[3], centre[3] = {10, 10, 10}, rel[3];
    int a;
    /* Orthographic, 5 x 3 pixels, height 6: pixels are 2 world units. */
    wcast_camera_init(&c);
    c.eye[0] = 10; c.eye[1] = 10; c.eye[2] = 100;
    c.target[0] = 10; c.target[1] = 10; c.target[2] = 40; /* not on the centre plane */
    c.ortho_height = 6.0f;
    wcast__view_setup(&c, v, 5, 3, &view);
    wcast__view_ray(&view, 2, 1, o, d);
    CHECK(fabs(o[0] - 10) < 1e-9 && fabs(o[1] - 10) < 1e-9 && fabs(o[2] - 10) < 1e-9,
          "ortho centre ray origin (%g %g %g) not the volume centre", o[0], o[1], o[2]);
    CHECK(fabs(d[2] + 1) < 1e-12, "ortho direction");
    wcast__view_ray(&view, 0, 0, o, d);
    /* Top-left pixel centre: 2 pixels (4 units) left, 1 pixel (2 units) up. */
    for (a = 0; a < 3; a++) rel[a] = o[a] - centre[a];
    CHECK(fabs(dot(rel, view.forward)) < 1e-9, "ortho origin off the centre plane");
    CHECK(fabs(dot(rel, view.right) + 4.0) < 1e-9 && fabs(dot(rel, view.up) - 2.0) < 1e-9,
          "top-left ortho pixel at right %g up %g, expected -4, 2", dot(rel, view.right),
          dot(rel, view.up));
    CHECK(fabs(view.up[1] - 1.0) < 1e-12, "image up is +y");
    wcast__view_ray(&view, 4, 2, o2, d2);
    CHECK(o2[1] < o[1], "row 2 is not below row 0");
    /* Perspective: origins at the eye; the centre pixel looks at the target;
     * the top row's centre pixel is (1 - 1/H) of the half angle up. */
    c.projection = WCAST_PROJECTION_PERSPECTIVE;
    c.fov_y_degrees = 60.0f;
    wcast__view_setup(&c, v, 5, 3, &view);
    wcast__view_ray(&view, 2, 1, o, d);
    CHECK(fabs(o[2] - 100) < 1e-9 && fabs(d[2] + 1) < 1e-12, "perspective centre ray");
    wcast__view_ray(&view, 2, 0, o, d);
    CHECK(fabs(d[1] / -d[2] - (1.0 - 1.0 / 3.0) * tan(PI / 6)) < 1e-9,
          "top pixel slope %g, expected %g", d[1] / -d[2], (2.0 / 3.0) * tan(PI / 6));
    CHECK(fabs(dot(d, d) - 1.0) < 1e-12, "perspective direction not unit");
    wcast__view_ray(&view, 4, 1, o, d);
    CHECK(fabs(d[0] / -d[2] - (1.0 - 1.0 / 5.0) * tan(PI / 6) * 5.0 / 3.0) < 1e-9,
          "right pixel slope: aspect not applied");
    CHECK(d[0] * view.right[0] > 0, "x grows to the right");
    wcast_volume_destroy(v);
}

int main(void)
{
    test_defaults();
    test_orbit();
    test_orbit_errors();
    test_validate();
    test_rays();
    return check_summary("test_camera");
}
