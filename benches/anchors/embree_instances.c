/* Embree 3 instances on octoray's instanced forest (PERF.md section 5.4): one shared mesh scene
 * (the forest's blob.obj) placed by RTC_GEOMETRY_TYPE_INSTANCE geometries, one per line of a
 * placements file (12 numbers: the rows of a 3x4 object-to-world matrix).
 *
 *   embree_instances MESH.obj PLACEMENTS.txt OUTDIR [--threads N] [--eye x,y,z] [--look x,y,z]
 *       [--fov DEG] [--size WxH] [--light x,y,z] [--min-time S] [--reps N] [--build-reps N]
 *
 * It makes the primary rays of a pinhole camera (vertical field of view DEG, pixels in 4x2 tiles
 * so 8 consecutive rays are one tile), traces them, makes one shadow ray to the point light from
 * each primary hit, and writes both sets and Embree's answers to OUTDIR, which
 * examples/instances_rays.rs reads to trace the same rays in octoray:
 *   primary.rays, shadow.rays: 32 bytes a ray (ox oy oz tnear dx dy dz tfar, float32);
 *   primary.hits: 12 bytes a ray (t float32, primID, instID; ~0u for a miss);
 *   shadow.occ: 1 byte a ray (1 occluded).
 * Output lines (key=value): BUILD (ms: mesh scene, top scene of instances, median of the
 * build reps), MEMORY (bytes Embree holds, from the device memory monitor), RAYS (count and
 * checksums), RESULT (Mrays/s of rtcIntersect8/rtcOccluded8 with the coherent context flag
 * on N threads: median, min, max over the reps, each timing at least min-time seconds).
 * Written against Embree's public API only. */
#define _GNU_SOURCE
#include <embree3/rtcore.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct { float ox, oy, oz, tnear, dx, dy, dz, tfar; } Ray32;

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void die(const char *m, const char *a) {
  fprintf(stderr, "embree_instances: %s%s\n", m, a ? a : "");
  exit(1);
}

static _Atomic long long g_bytes = 0;
static bool monitor(void *user, ssize_t bytes, bool post) {
  (void)user; (void)post;
  atomic_fetch_add(&g_bytes, (long long)bytes);
  return true;
}

static void on_error(void *user, enum RTCError code, const char *str) {
  (void)user;
  fprintf(stderr, "embree error %d: %s\n", (int)code, str);
  exit(1);
}

/* The OBJ's v and f lines (triangles; a polygon becomes a fan; 1-based or negative indices). */
static void load_obj(const char *path, float **pv, size_t *nv, unsigned **pi, size_t *nt) {
  FILE *f = fopen(path, "r");
  if (!f) die("cannot open ", path);
  size_t cv = 1 << 16, ct = 1 << 16;
  float *v = malloc(cv * 3 * sizeof *v);
  unsigned *ix = malloc(ct * 3 * sizeof *ix);
  *nv = *nt = 0;
  char line[4096];
  while (fgets(line, sizeof line, f)) {
    if (line[0] == 'v' && line[1] == ' ') {
      if (*nv == cv) v = realloc(v, (cv *= 2) * 3 * sizeof *v);
      if (sscanf(line + 2, "%f %f %f", &v[3 * *nv], &v[3 * *nv + 1], &v[3 * *nv + 2]) != 3) die("bad v line in ", path);
      (*nv)++;
    } else if (line[0] == 'f' && line[1] == ' ') {
      long idx[64];
      int k = 0;
      char *p = line + 2, *end;
      while (k < 64) {
        long a = strtol(p, &end, 10);
        if (end == p) break;
        idx[k++] = a < 0 ? (long)*nv + a : a - 1;
        p = end;
        while (*p && *p != ' ' && *p != '\t' && *p != '\n') p++;
      }
      for (int j = 2; j < k; j++) {
        if (*nt == ct) ix = realloc(ix, (ct *= 2) * 3 * sizeof *ix);
        ix[3 * *nt] = idx[0], ix[3 * *nt + 1] = idx[j - 1], ix[3 * *nt + 2] = idx[j];
        (*nt)++;
      }
    }
  }
  fclose(f);
  /* Embree reads 16 bytes from the last vertex: 4 spare bytes past it. */
  v = realloc(v, (*nv * 3 + 1) * sizeof *v);
  *pv = v, *pi = ix;
}

static float *load_placements(const char *path, size_t *n) {
  FILE *f = fopen(path, "r");
  if (!f) die("cannot open ", path);
  size_t cap = 1024;
  float *m = malloc(cap * 12 * sizeof *m);
  *n = 0;
  for (;;) {
    if (*n == cap) m = realloc(m, (cap *= 2) * 12 * sizeof *m);
    int got = 0;
    for (int k = 0; k < 12; k++) got += fscanf(f, "%f", &m[12 * *n + k]);
    if (got <= 0) break;
    if (got != 12) die("a placement needs 12 numbers in ", path);
    (*n)++;
  }
  fclose(f);
  return m;
}

static void parse3(const char *s, double out[3]) {
  if (sscanf(s, "%lf,%lf,%lf", &out[0], &out[1], &out[2]) != 3) die("expected x,y,z, got ", s);
}

typedef struct {
  RTCScene scene;
  const Ray32 *rays;
  size_t n;
  int occlusion;
  float *t;
  unsigned *prim, *inst;
  unsigned char *occ;
  _Atomic size_t next;
} Job;

#define CHUNK 4096

static void trace_chunk(Job *job, size_t begin, size_t end) {
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (size_t b = begin; b < end; b += 8) {
    int valid[8];
    size_t m = end - b < 8 ? end - b : 8;
    struct RTCRayHit8 rh;
    for (size_t k = 0; k < 8; k++) {
      const Ray32 *r = &job->rays[b + (k < m ? k : 0)];
      valid[k] = k < m ? -1 : 0;
      rh.ray.org_x[k] = r->ox, rh.ray.org_y[k] = r->oy, rh.ray.org_z[k] = r->oz, rh.ray.tnear[k] = r->tnear;
      rh.ray.dir_x[k] = r->dx, rh.ray.dir_y[k] = r->dy, rh.ray.dir_z[k] = r->dz, rh.ray.tfar[k] = r->tfar;
      rh.ray.time[k] = 0, rh.ray.mask[k] = ~0u, rh.ray.id[k] = 0, rh.ray.flags[k] = 0;
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID, rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    if (job->occlusion) {
      rtcOccluded8(valid, job->scene, &ctx, &rh.ray);
      for (size_t k = 0; k < m; k++) job->occ[b + k] = rh.ray.tfar[k] == -INFINITY;
    } else {
      rtcIntersect8(valid, job->scene, &ctx, &rh);
      for (size_t k = 0; k < m; k++) {
        int hit = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
        job->t[b + k] = hit ? rh.ray.tfar[k] : INFINITY;
        job->prim[b + k] = hit ? rh.hit.primID[k] : ~0u;
        job->inst[b + k] = hit ? rh.hit.instID[0][k] : ~0u;
      }
    }
  }
}

static void *worker(void *arg) {
  Job *job = arg;
  for (;;) {
    size_t b = atomic_fetch_add(&job->next, CHUNK);
    if (b >= job->n) return NULL;
    trace_chunk(job, b, b + CHUNK < job->n ? b + CHUNK : job->n);
  }
}

static void trace_all(Job *job, int threads) {
  pthread_t th[64];
  atomic_store(&job->next, 0);
  for (int i = 0; i < threads; i++) pthread_create(&th[i], NULL, worker, job);
  for (int i = 0; i < threads; i++) pthread_join(th[i], NULL);
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Mrays/s of `reps` timings, each as many passes as make at least min_time seconds. */
static void time_set(const char *set, Job *job, int threads, double min_time, int reps) {
  trace_all(job, threads);
  double t0 = now();
  trace_all(job, threads);
  double one = now() - t0;
  int passes = one > 0 ? (int)ceil(min_time / one) : 1;
  if (passes < 1) passes = 1;
  double mr[64];
  for (int r = 0; r < reps && r < 64; r++) {
    double s = now();
    for (int p = 0; p < passes; p++) trace_all(job, threads);
    mr[r] = (double)job->n * passes / (now() - s) / 1e6;
  }
  qsort(mr, reps, sizeof *mr, cmp_double);
  printf("RESULT set=%s api=8 threads=%d rays=%zu passes=%d median=%.3f min=%.3f max=%.3f\n", set, threads, job->n,
         passes, mr[reps / 2], mr[0], mr[reps - 1]);
}

static void write_file(const char *dir, const char *name, const void *p, size_t bytes) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(path, "wb");
  if (!f || fwrite(p, 1, bytes, f) != bytes || fclose(f)) die("cannot write ", path);
}

int main(int argc, char **argv) {
  if (argc < 4) die("usage: embree_instances MESH.obj PLACEMENTS.txt OUTDIR [options]", NULL);
  int threads = 2, reps = 5, build_reps = 5, w = 800, h = 600;
  double eye[3] = {0, 10, 10}, look[3] = {0, 0, 0}, light[3] = {0, 100, 0}, fov = 50, min_time = 0.5;
  for (int i = 4; i < argc; i++) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!v) die("missing value after ", a);
    if (!strcmp(a, "--threads")) threads = atoi(v);
    else if (!strcmp(a, "--eye")) parse3(v, eye);
    else if (!strcmp(a, "--look")) parse3(v, look);
    else if (!strcmp(a, "--light")) parse3(v, light);
    else if (!strcmp(a, "--fov")) fov = atof(v);
    else if (!strcmp(a, "--size")) { if (sscanf(v, "%dx%d", &w, &h) != 2) die("--size WxH, got ", v); }
    else if (!strcmp(a, "--min-time")) min_time = atof(v);
    else if (!strcmp(a, "--reps")) reps = atoi(v);
    else if (!strcmp(a, "--build-reps")) build_reps = atoi(v);
    else die("unknown option ", a);
    i++;
  }
  if (w % 4 || h % 2) die("--size: width a multiple of 4, height of 2", NULL);
  if (threads < 1 || threads > 64 || reps < 1 || reps > 64 || build_reps < 1) die("bad --threads/--reps", NULL);

  float *vert;
  unsigned *idx;
  size_t nv, nt, np;
  load_obj(argv[1], &vert, &nv, &idx, &nt);
  float *xfm = load_placements(argv[2], &np);
  printf("SCENE mesh=%s triangles=%zu vertices=%zu placements=%zu placed_triangles=%zu\n", argv[1], nt, nv, np, nt * np);

  char config[64];
  snprintf(config, sizeof config, "threads=%d", threads);
  RTCDevice dev = rtcNewDevice(config);
  if (!dev) die("rtcNewDevice failed", NULL);
  rtcSetDeviceErrorFunction(dev, on_error, NULL);
  rtcSetDeviceMemoryMonitorFunction(dev, monitor, NULL);

  /* Each rep builds both levels from nothing; the last is traced. One untimed warm-up. */
  RTCScene mesh = NULL, top = NULL;
  double mesh_ms[64], top_ms[64];
  long long mesh_bytes = 0, top_bytes = 0;
  int builds = build_reps < 63 ? build_reps : 63;
  for (int r = -1; r < builds; r++) {
    if (top) rtcReleaseScene(top);
    if (mesh) rtcReleaseScene(mesh);
    long long b0 = atomic_load(&g_bytes);
    double t0 = now();
    mesh = rtcNewScene(dev);
    rtcSetSceneBuildQuality(mesh, RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vert, 0, 12, nv);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, idx, 0, 12, nt);
    rtcCommitGeometry(g);
    rtcAttachGeometry(mesh, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(mesh);
    double t1 = now();
    long long b1 = atomic_load(&g_bytes);
    top = rtcNewScene(dev);
    for (size_t k = 0; k < np; k++) {
      RTCGeometry in = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(in, mesh);
      rtcSetGeometryTransform(in, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, &xfm[12 * k]);
      rtcCommitGeometry(in);
      rtcAttachGeometryByID(top, in, (unsigned)k);
      rtcReleaseGeometry(in);
    }
    rtcCommitScene(top);
    double t2 = now();
    if (r >= 0) mesh_ms[r] = 1e3 * (t1 - t0), top_ms[r] = 1e3 * (t2 - t1);
    mesh_bytes = b1 - b0, top_bytes = atomic_load(&g_bytes) - b1;
  }
  qsort(mesh_ms, builds, sizeof(double), cmp_double);
  qsort(top_ms, builds, sizeof(double), cmp_double);
  printf("BUILD quality=medium threads=%d reps=%d mesh_median_ms=%.3f mesh_min_ms=%.3f mesh_max_ms=%.3f "
         "top_median_ms=%.3f top_min_ms=%.3f top_max_ms=%.3f\n",
         threads, builds, mesh_ms[builds / 2], mesh_ms[0], mesh_ms[builds - 1], top_ms[builds / 2], top_ms[0],
         top_ms[builds - 1]);
  printf("MEMORY mesh_bytes=%lld top_bytes=%lld total_bytes=%lld shared_buffer_bytes=%zu\n", mesh_bytes, top_bytes,
         mesh_bytes + top_bytes, nv * 12 + nt * 12);

  /* Primary rays: pixel (x, y) through the centre, 4x2 tiles row after row. */
  size_t n = (size_t)w * h;
  Ray32 *prim_rays = malloc(n * sizeof *prim_rays);
  double f[3] = {look[0] - eye[0], look[1] - eye[1], look[2] - eye[2]};
  double fl = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (int k = 0; k < 3; k++) f[k] /= fl;
  double up[3] = {0, 1, 0};
  double r_[3] = {f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]};
  double rl = sqrt(r_[0] * r_[0] + r_[1] * r_[1] + r_[2] * r_[2]);
  for (int k = 0; k < 3; k++) r_[k] /= rl;
  double u_[3] = {r_[1] * f[2] - r_[2] * f[1], r_[2] * f[0] - r_[0] * f[2], r_[0] * f[1] - r_[1] * f[0]};
  double th = tan(fov * M_PI / 360.0), aspect = (double)w / h;
  size_t i = 0;
  for (int ty = 0; ty < h; ty += 2)
    for (int tx = 0; tx < w; tx += 4)
      for (int yy = 0; yy < 2; yy++)
        for (int xx = 0; xx < 4; xx++, i++) {
          double sx = (2 * (tx + xx + 0.5) / w - 1) * th * aspect, sy = (1 - 2 * (ty + yy + 0.5) / h) * th;
          double d[3];
          for (int k = 0; k < 3; k++) d[k] = f[k] + sx * r_[k] + sy * u_[k];
          double dl = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
          prim_rays[i] = (Ray32){(float)eye[0], (float)eye[1], (float)eye[2], 0.0f,
                                 (float)(d[0] / dl), (float)(d[1] / dl), (float)(d[2] / dl), INFINITY};
        }
  float *t = malloc(n * sizeof *t);
  unsigned *pid = malloc(n * sizeof *pid), *iid = malloc(n * sizeof *iid);
  Job pj = {.scene = top, .rays = prim_rays, .n = n, .occlusion = 0, .t = t, .prim = pid, .inst = iid};
  trace_all(&pj, 1);

  /* Shadow rays: from each primary hit towards the light, 1e-3 off both ends. */
  Ray32 *sh = malloc(n * sizeof *sh);
  size_t ns = 0, hits = 0;
  double sum_t = 0, sum_id = 0;
  for (size_t k = 0; k < n; k++) {
    if (pid[k] == ~0u) continue;
    hits++, sum_t += t[k], sum_id += (double)iid[k] * 1e-3 + pid[k] * 1e-6;
    const Ray32 *r = &prim_rays[k];
    float p[3] = {r->ox + t[k] * r->dx, r->oy + t[k] * r->dy, r->oz + t[k] * r->dz};
    double d[3] = {light[0] - p[0], light[1] - p[1], light[2] - p[2]};
    double dl = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    sh[ns++] = (Ray32){p[0], p[1], p[2], 1e-3f, (float)(d[0] / dl), (float)(d[1] / dl), (float)(d[2] / dl),
                       (float)(dl - 1e-3)};
  }
  unsigned char *occ = malloc(ns ? ns : 1);
  Job sj = {.scene = top, .rays = sh, .n = ns, .occlusion = 1, .occ = occ};
  trace_all(&sj, 1);
  size_t occluded = 0;
  for (size_t k = 0; k < ns; k++) occluded += occ[k];
  printf("RAYS set=primary n=%zu hits=%zu sum_t=%.6f sum_ids=%.6f\n", n, hits, sum_t, sum_id);
  printf("RAYS set=shadow n=%zu occluded=%zu\n", ns, occluded);

  const char *out = argv[3];
  write_file(out, "primary.rays", prim_rays, n * sizeof *prim_rays);
  write_file(out, "shadow.rays", sh, ns * sizeof *sh);
  unsigned *ph = malloc(n * 12);
  for (size_t k = 0; k < n; k++) {
    memcpy(&ph[3 * k], &t[k], 4);
    ph[3 * k + 1] = pid[k], ph[3 * k + 2] = iid[k];
  }
  write_file(out, "primary.hits", ph, n * 12);
  write_file(out, "shadow.occ", occ, ns);

  time_set("primary", &pj, threads, min_time, reps);
  time_set("shadow", &sj, threads, min_time, reps);
  rtcReleaseScene(top);
  rtcReleaseScene(mesh);
  rtcReleaseDevice(dev);
  return 0;
}
