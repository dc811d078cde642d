/* The Embree side of `cargo bench --bench kernel` (tests/bench/kernel.rs), for the
 * benchmark only: reads the triangles and rays that bench wrote, builds an Embree 3
 * scene of them (default build quality) and times single-ray closest hits
 * (rtcIntersect1) and any hits (rtcOccluded1) on one thread.
 *
 * Build: cc -O2 -o embree_kernel tests/bench/embree.c -lembree3
 * Usage: embree_kernel MESH CLOSEST_RAYS ANY_RAYS REPEATS. The mesh file is a u32
 * triangle count, then 9 f32 per triangle; each ray file a u32 ray count, then 7
 * f32 per ray (origin, direction, tmax).
 * Output, one line: closest Mrays/s, hits, any-hit Mrays/s, occluded count (the
 * Mrays/s are medians over the repeats). */
#include <embree3/rtcore.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n) {
    qsort(v, n, sizeof *v, by_value);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static void *read_block(FILE *f, uint32_t *count, size_t per) {
    if (fread(count, 4, 1, f) != 1) exit(2);
    void *p = malloc((size_t)*count * per * 4 + 16);
    if (fread(p, 4 * per, *count, f) != *count) exit(2);
    return p;
}

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: embree_kernel MESH CLOSEST_RAYS ANY_RAYS REPEATS\n");
        return 2;
    }
    FILE *m = fopen(argv[1], "rb"), *r = fopen(argv[2], "rb"), *s = fopen(argv[3], "rb");
    if (!m || !r || !s) return 2;
    int repeats = atoi(argv[4]);
    if (repeats < 1 || repeats > 64) return 2;
    double closest[64], any[64];
    uint32_t nt, nr, ns;
    float *tri = read_block(m, &nt, 9);
    float *rays = read_block(r, &nr, 7);
    float *segs = read_block(s, &ns, 7);

    RTCDevice device = rtcNewDevice(NULL);
    RTCScene scene = rtcNewScene(device);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *v = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, 3 * (size_t)nt);
    unsigned *ix = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, nt);
    for (size_t i = 0; i < 9 * (size_t)nt; i++) v[i] = tri[i];
    for (size_t i = 0; i < 3 * (size_t)nt; i++) ix[i] = (unsigned)i;
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene);

    long hits = 0, occluded = 0;
    for (int k = 0; k < repeats; k++) {
        struct RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        double t0 = now();
        hits = 0;
        for (uint32_t i = 0; i < nr; i++) {
            const float *q = rays + 7 * (size_t)i;
            struct RTCRayHit rh;
            rh.ray.org_x = q[0]; rh.ray.org_y = q[1]; rh.ray.org_z = q[2];
            rh.ray.dir_x = q[3]; rh.ray.dir_y = q[4]; rh.ray.dir_z = q[5];
            rh.ray.tnear = 0.0f; rh.ray.tfar = q[6];
            rh.ray.mask = -1; rh.ray.flags = 0; rh.ray.time = 0.0f;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(scene, &ctx, &rh);
            hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
        double t1 = now();
        occluded = 0;
        for (uint32_t i = 0; i < ns; i++) {
            const float *q = segs + 7 * (size_t)i;
            struct RTCRay ray;
            ray.org_x = q[0]; ray.org_y = q[1]; ray.org_z = q[2];
            ray.dir_x = q[3]; ray.dir_y = q[4]; ray.dir_z = q[5];
            ray.tnear = 0.0f; ray.tfar = q[6];
            ray.mask = -1; ray.flags = 0; ray.time = 0.0f;
            rtcOccluded1(scene, &ctx, &ray);
            occluded += ray.tfar < 0.0f;
        }
        double t2 = now();
        closest[k] = t1 - t0;
        any[k] = t2 - t1;
    }
    printf("%.3f %ld %.3f %ld\n", nr / median(closest, repeats) * 1e-6, hits, ns / median(any, repeats) * 1e-6,
           occluded);
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
    return 0;
}
