/*
 * The peer benchmark's OpenGL side: the classic scenes with fixed-function OpenGL through OSMesa
 * (Mesa's llvmpipe, software), as the red book draws them.
 *
 *   peer_gl SCENE WIDTH HEIGHT RUNS OUT.rgba [TEXTURE.rgb]
 *
 * SCENE is `fog_floor`, `sphere_map` (which needs TEXTURE.rgb: 256 × 256 RGB8, row 0 at the
 * top) or `accum_sphere`. One warm-up frame, then RUNS timed frames; each frame
 * is rendered and read back into host memory with glReadPixels (RGBA, 8 bits). Prints
 * `renderer ...` and `version ...`, then one `time_ms T` line per timed frame, on stdout. Writes
 * the last frame's pixels to OUT.rgba: raw RGBA8, WIDTH × HEIGHT, row 0 at the top (glReadPixels'
 * rows flipped). Any failure: a message on stderr and exit status 1.
 *
 * Fixed-function GL only: glFrustum, glFog, glTexGen, glAccum, vertex arrays. The sphere is tessellated as
 * mirage's `Sphere(segments, rings)` is (crates/mirage-scene/src/mesh/sphere.rs; mirage-peer's
 * `sphere` mirrors it in Rust and is tested against it).
 *
 * Build: cc -O2 -o peer_gl peer_gl.c -lOSMesa -lm (cargo xtask peer does this).
 */
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void die(const char *what) {
    fprintf(stderr, "peer_gl: %s\n", what);
    exit(1);
}

static double now_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

/* gluPerspective as glFrustum, shifted by (pixdx, pixdy) pixels: the red book's accPerspective
 * with no lens offset. A shift of the window by -dx moves the image by +pixdx pixels at every
 * depth (a translation of NDC x by 2·pixdx/width). */
static void perspective(double fovy_deg, int width, int height, double near, double far, double pixdx, double pixdy) {
    double top = near * tan(fovy_deg * M_PI / 360.0);
    double right = top * (double)width / (double)height;
    double dx = -(pixdx * 2.0 * right / width);
    double dy = -(pixdy * 2.0 * top / height);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glFrustum(-right + dx, right + dx, -top + dy, top + dy, near, far);
    glMatrixMode(GL_MODELVIEW);
}

/* ---- scene (a): an unlit floor quad under exp2 fog ---------------------------------------- */

static const GLfloat floor_quad[4][3] = {{-60, -1, -50.5f}, {60, -1, -50.5f}, {60, -1, -0.5f}, {-60, -1, -0.5f}};
static const GLuint floor_indices[6] = {0, 3, 2, 0, 2, 1};

static void fog_setup(int w, int h) {
    glViewport(0, 0, w, h);
    perspective(60.0, w, h, 0.5, 60.0, 0.0, 0.0);
    glLoadIdentity(); /* the camera is at the origin looking down -z */
    glClearColor(0, 0, 0, 1);
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_LIGHTING);
    glEnable(GL_FOG);
    glFogi(GL_FOG_MODE, GL_EXP2);
    glFogf(GL_FOG_DENSITY, 0.1f);
    glHint(GL_FOG_HINT, GL_NICEST); /* per-pixel fog, where an implementation offers a choice */
    /* GL_FOG_COLOR stays OpenGL's default, (0, 0, 0, 0). */
    glEnableClientState(GL_VERTEX_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, floor_quad);
}

static void fog_frame(int w, int h) {
    (void)w;
    (void)h;
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glColor3f(0.8f, 0.2f, 0.1f);
    glDrawElements(GL_TRIANGLES, 6, GL_UNSIGNED_INT, floor_indices);
}

/* ---- scene (c): 16 jittered subframes of a white sphere, glAccum ------------------------------ */

#define SEGMENTS 64
#define RINGS 32
#define GRID 4

static GLfloat *sphere_vertices;
static GLuint *sphere_indices;
static int sphere_index_count;

static void sphere_point(float u, float v, GLfloat *out) {
    float phi = 6.28318530717958647692f * u, theta = 3.14159265358979323846f * v;
    float sp = sinf(phi), cp = cosf(phi), st = sinf(theta), ct = cosf(theta);
    out[0] = -cp * st;
    out[1] = ct;
    out[2] = sp * st;
}

/* Mirage's UV sphere: one vertex per segment at each pole (u at the segment's middle), rings
 * 1..r-1 of s+1 vertices (the seam duplicated), pole fans, quads split as push_quad does. */
static void sphere_build(int s, int r) {
    int vertex_count = 2 * s + (r - 1) * (s + 1), n = 0;
    sphere_vertices = malloc(sizeof(GLfloat) * 3 * vertex_count);
    sphere_indices = malloc(sizeof(GLuint) * 6 * s * r);
    if (!sphere_vertices || !sphere_indices) die("out of memory");
    for (int i = 0; i < s; i++) sphere_point((i + 0.5f) / s, 0.0f, &sphere_vertices[3 * n++]);
    for (int j = 1; j < r; j++)
        for (int i = 0; i <= s; i++) sphere_point((float)i / s, (float)j / r, &sphere_vertices[3 * n++]);
    for (int i = 0; i < s; i++) sphere_point((i + 0.5f) / s, 1.0f, &sphere_vertices[3 * n++]);
#define AT(i, j) ((j) == 0 ? (i) : (j) == r ? s + (r - 1) * (s + 1) + (i) : s + ((j) - 1) * (s + 1) + (i))
    int k = 0;
    for (int j = 0; j < r; j++) {
        for (int i = 0; i < s; i++) {
            GLuint a = AT(i, j), b = AT(i + 1, j), c = AT(i, j + 1), d = AT(i + 1, j + 1);
            if (j == 0) {
                sphere_indices[k++] = a, sphere_indices[k++] = c, sphere_indices[k++] = d;
            } else if (j == r - 1) {
                sphere_indices[k++] = a, sphere_indices[k++] = c, sphere_indices[k++] = b;
            } else {
                /* push_quad(a, b, c, d): (a, d, b), (a, c, d) */
                sphere_indices[k++] = a, sphere_indices[k++] = d, sphere_indices[k++] = b;
                sphere_indices[k++] = a, sphere_indices[k++] = c, sphere_indices[k++] = d;
            }
        }
    }
#undef AT
    sphere_index_count = k;
}

static void accum_setup(int w, int h) {
    GLint bits[4];
    glGetIntegerv(GL_ACCUM_RED_BITS, &bits[0]);
    glGetIntegerv(GL_ACCUM_GREEN_BITS, &bits[1]);
    glGetIntegerv(GL_ACCUM_BLUE_BITS, &bits[2]);
    glGetIntegerv(GL_ACCUM_ALPHA_BITS, &bits[3]);
    if (bits[0] < 16 || bits[1] < 16 || bits[2] < 16) die("the context has no 16-bit accumulation buffer");
    sphere_build(SEGMENTS, RINGS);
    glViewport(0, 0, w, h);
    glClearColor(0, 0, 0, 1);
    glClearAccum(0, 0, 0, 0);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_CULL_FACE); /* back faces, counter-clockwise fronts: as mirage's Raster */
    glDisable(GL_LIGHTING);
    glEnableClientState(GL_VERTEX_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, sphere_vertices);
}

static void accum_frame(int w, int h) {
    glClear(GL_ACCUM_BUFFER_BIT);
    for (int y = 0; y < GRID; y++) {
        for (int x = 0; x < GRID; x++) {
            /* cell centres of a 4 × 4 grid, ±(i + 0.5)/4 − 0.5 pixels */
            perspective(45.0, w, h, 0.1, 10.0, (x + 0.5) / GRID - 0.5, (y + 0.5) / GRID - 0.5);
            glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
            glLoadIdentity();
            glTranslatef(0, 0, -3);
            glColor3f(1, 1, 1);
            glDrawElements(GL_TRIANGLES, sphere_index_count, GL_UNSIGNED_INT, sphere_indices);
            glAccum(GL_ACCUM, 1.0f / (GRID * GRID));
        }
    }
    glAccum(GL_RETURN, 1.0f);
}

/* ---- scene (b): a mirror sphere with GL_SPHERE_MAP texgen from a 256² RGB texture --------- */

#define MAP_SEGMENTS 256
#define MAP_RINGS 128
#define MAP_SIZE 256

/* The sphere map's texels, RGB8, row 0 at the top of the image (t = 1), as the driver reads it. */
static unsigned char *sphere_map_texels;

static void sphere_map_setup(int w, int h) {
    if (!sphere_map_texels) die("scene sphere_map needs its texture (TEXTURE.rgb)");
    sphere_build(MAP_SEGMENTS, MAP_RINGS);
    glViewport(0, 0, w, h);
    perspective(45.0, w, h, 0.1, 10.0, 0.0, 0.0);
    glClearColor(0, 0, 0, 1);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_CULL_FACE);
    glDisable(GL_LIGHTING);
    /* GL's t = 0 is the first row it is given: hand it the image's rows bottom first, so the
     * top of the file is t = 1 (the sphere map's up). */
    unsigned char *rows = malloc((size_t)MAP_SIZE * MAP_SIZE * 3);
    if (!rows) die("out of memory");
    for (int y = 0; y < MAP_SIZE; y++)
        memcpy(rows + (size_t)y * MAP_SIZE * 3, sphere_map_texels + (size_t)(MAP_SIZE - 1 - y) * MAP_SIZE * 3, (size_t)MAP_SIZE * 3);
    GLuint texture;
    glGenTextures(1, &texture);
    glBindTexture(GL_TEXTURE_2D, texture);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, MAP_SIZE, MAP_SIZE, 0, GL_RGB, GL_UNSIGNED_BYTE, rows);
    free(rows);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR); /* bilinear, no mip chain */
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
    glEnable(GL_TEXTURE_2D);
    glTexGeni(GL_S, GL_TEXTURE_GEN_MODE, GL_SPHERE_MAP);
    glTexGeni(GL_T, GL_TEXTURE_GEN_MODE, GL_SPHERE_MAP);
    glEnable(GL_TEXTURE_GEN_S);
    glEnable(GL_TEXTURE_GEN_T);
    glEnable(GL_NORMALIZE); /* as mirage normalises each vertex normal */
    glEnableClientState(GL_VERTEX_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, sphere_vertices);
    /* A unit sphere's normals are its positions. */
    glEnableClientState(GL_NORMAL_ARRAY);
    glNormalPointer(GL_FLOAT, 0, sphere_vertices);
}

static void sphere_map_frame(int w, int h) {
    (void)w;
    (void)h;
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glLoadIdentity();
    glTranslatef(0, 0, -3);
    glDrawElements(GL_TRIANGLES, sphere_index_count, GL_UNSIGNED_INT, sphere_indices);
}

/* ---- the driver --------------------------------------------------------------------------- */

/* ---- scene (d): eight translucent panes, blended back to front ----------------------------- */

/* Centre (x, y, z), half extents, colour (straight) at opacity 0.5, far to near: the order the
 * mirage graph lists them in (graphs/peer/glass_panes.ron). Premultiplied colour, blended by
 * GL_ONE, GL_ONE_MINUS_SRC_ALPHA into the RGBA8 framebuffer, depth writes off. */
static const float panes[8][8] = {
    {-1.2f, 0.8f, -9.0f, 3.0f, 2.0f, 0.9f, 0.2f, 0.1f},
    {1.0f, -0.6f, -8.0f, 2.8f, 2.2f, 0.1f, 0.8f, 0.3f},
    {0.0f, 0.3f, -7.0f, 2.4f, 1.6f, 0.2f, 0.3f, 0.95f},
    {-0.8f, -0.4f, -6.0f, 2.0f, 1.5f, 0.95f, 0.85f, 0.1f},
    {0.9f, 0.5f, -5.0f, 1.6f, 1.2f, 0.8f, 0.2f, 0.85f},
    {-0.3f, -0.2f, -4.0f, 1.3f, 1.0f, 0.1f, 0.85f, 0.9f},
    {0.4f, 0.1f, -3.0f, 1.0f, 0.7f, 0.9f, 0.5f, 0.2f},
    {-0.2f, 0.0f, -2.0f, 0.6f, 0.45f, 0.6f, 0.6f, 0.6f},
};

static void glass_setup(int w, int h) {
    glViewport(0, 0, w, h);
    perspective(60.0, w, h, 0.5, 20.0, 0.0, 0.0);
    glLoadIdentity(); /* the camera is at the origin looking down -z */
    glClearColor(0, 0, 0, 1);
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_LIGHTING);
    glDisable(GL_CULL_FACE);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
}

static void glass_frame(int w, int h) {
    (void)w;
    (void)h;
    /* The depth mask also masks glClear: on for the clear, off for the panes. */
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glDepthMask(GL_FALSE);
    const float a = 0.5f;
    glBegin(GL_QUADS);
    for (int i = 0; i < 8; i++) {
        const float *p = panes[i];
        glColor4f(p[5] * a, p[6] * a, p[7] * a, a);
        glVertex3f(p[0] - p[3], p[1] - p[4], p[2]);
        glVertex3f(p[0] + p[3], p[1] - p[4], p[2]);
        glVertex3f(p[0] + p[3], p[1] + p[4], p[2]);
        glVertex3f(p[0] - p[3], p[1] + p[4], p[2]);
    }
    glEnd();
}

struct scene {
    const char *name;
    int accum_bits;
    void (*setup)(int w, int h);
    void (*frame)(int w, int h);
};

static const struct scene scenes[] = {
    {"fog_floor", 0, fog_setup, fog_frame},
    {"sphere_map", 0, sphere_map_setup, sphere_map_frame},
    {"accum_sphere", 16, accum_setup, accum_frame},
    {"glass_panes", 0, glass_setup, glass_frame},
};

int main(int argc, char **argv) {
    if (argc != 6 && argc != 7) die("usage: peer_gl SCENE WIDTH HEIGHT RUNS OUT.rgba [TEXTURE.rgb]");
    const struct scene *scene = NULL;
    for (size_t i = 0; i < sizeof scenes / sizeof scenes[0]; i++)
        if (strcmp(argv[1], scenes[i].name) == 0) scene = &scenes[i];
    if (!scene) die("unknown scene (fog_floor, sphere_map, accum_sphere, glass_panes)");
    if (argc == 7) {
        size_t texture_bytes = (size_t)MAP_SIZE * MAP_SIZE * 3;
        sphere_map_texels = malloc(texture_bytes);
        FILE *t = fopen(argv[6], "rb");
        if (!sphere_map_texels || !t) die("cannot read the texture file");
        if (fread(sphere_map_texels, 1, texture_bytes, t) != texture_bytes || fgetc(t) != EOF) die("the texture file is not 256 x 256 RGB8");
        fclose(t);
    }
    char *end;
    long w = strtol(argv[2], &end, 10);
    if (*end || w < 1 || w > 16384) die("WIDTH must be 1 to 16384");
    long h = strtol(argv[3], &end, 10);
    if (*end || h < 1 || h > 16384) die("HEIGHT must be 1 to 16384");
    long runs = strtol(argv[4], &end, 10);
    if (*end || runs < 1 || runs > 100000) die("RUNS must be 1 to 100000");

    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, scene->accum_bits, NULL);
    if (!ctx) die("OSMesaCreateContextExt failed");
    size_t bytes = (size_t)w * (size_t)h * 4;
    unsigned char *framebuffer = malloc(bytes), *pixels = malloc(bytes), *row = malloc((size_t)w * 4);
    if (!framebuffer || !pixels || !row) die("out of memory");
    if (!OSMesaMakeCurrent(ctx, framebuffer, GL_UNSIGNED_BYTE, (GLsizei)w, (GLsizei)h)) die("OSMesaMakeCurrent failed");
    printf("renderer %s\nversion %s\n", (const char *)glGetString(GL_RENDERER), (const char *)glGetString(GL_VERSION));

    scene->setup((int)w, (int)h);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    for (long run = 0; run <= runs; run++) {
        double t = now_ms();
        scene->frame((int)w, (int)h);
        glReadPixels(0, 0, (GLsizei)w, (GLsizei)h, GL_RGBA, GL_UNSIGNED_BYTE, pixels);
        double elapsed = now_ms() - t;
        if (run > 0) printf("time_ms %.4f\n", elapsed); /* run 0 is the warm-up */
        GLenum e = glGetError();
        if (e != GL_NO_ERROR) {
            fprintf(stderr, "peer_gl: GL error 0x%x\n", e);
            return 1;
        }
    }
    fflush(stdout);

    /* glReadPixels' row 0 is the bottom row: flip to row 0 at the top. */
    for (long y = 0; y < h / 2; y++) {
        unsigned char *a = pixels + (size_t)y * w * 4, *b = pixels + (size_t)(h - 1 - y) * w * 4;
        memcpy(row, a, (size_t)w * 4);
        memcpy(a, b, (size_t)w * 4);
        memcpy(b, row, (size_t)w * 4);
    }
    FILE *f = fopen(argv[5], "wb");
    if (!f) die("cannot open the output file");
    if (fwrite(pixels, 1, bytes, f) != bytes || fclose(f) != 0) die("cannot write the output file");
    OSMesaDestroyContext(ctx);
    return 0;
}
