/* A small C ABI over OpenImageIO 2.4, so that Rust never sees C++ types or exceptions.
 *
 * Conventions:
 *  - Every function catches every C++ exception; none crosses this ABI.
 *  - Functions returning int return 0 on success and nonzero on failure; functions returning
 *    a pointer return NULL on failure. On failure, oiio_last_error() describes the problem
 *    (it names the file involved).
 *  - Handles are opaque and released with their matching _free function (NULL is accepted).
 *
 * Texture coordinates follow OpenImageIO: s runs left to right and t top to bottom over
 * [0, 1]; the centre of pixel (i, j) (column i, row j, row 0 the top row of the file) lies at
 * s = (i + 0.5) / width, t = (j + 0.5) / height. Bilinear weights come from
 * x = s * width - 0.5, y = t * height - 0.5.
 */
#ifndef LUZ_OIIO_SHIM_H
#define LUZ_OIIO_SHIM_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__) || defined(__clang__)
#define OIIO_SHIM_API __attribute__((visibility("default")))
#else
#define OIIO_SHIM_API
#endif

/* Wrap modes for one texture axis. */
typedef enum oiio_wrap {
    OIIO_WRAP_PERIODIC = 0, /* coordinates taken modulo 1 */
    OIIO_WRAP_CLAMP = 1,    /* edge texels extend outwards */
    OIIO_WRAP_BLACK = 2     /* texels outside the image are zero */
} oiio_wrap;

/* Version of this ABI; bump when a signature changes. */
#define OIIO_SHIM_ABI_VERSION 1

typedef struct oiio_texsys oiio_texsys;   /* a private OpenImageIO TextureSystem */
typedef struct oiio_texture oiio_texture; /* one opened texture of a texsys */

/* The last error reported on the calling thread; valid until the next shim call on this
 * thread. Never NULL (empty when there was no error). */
OIIO_SHIM_API const char* oiio_last_error(void);

/* The ABI version the shim was compiled with (OIIO_SHIM_ABI_VERSION). */
OIIO_SHIM_API int oiio_abi_version(void);

/* Width, height and channel count of the first subimage (top MIP level) of `path`. */
OIIO_SHIM_API int oiio_image_info(const char* path, size_t* width, size_t* height,
                                  size_t* nchannels);

/* Reads the first subimage of `path` as float RGB, row-major, row 0 the top row, into `out`,
 * which holds `n_floats` = width * height * 3 floats (anything else is an error). One-channel
 * images are replicated to RGB, two-channel (grey + alpha) replicate their first channel,
 * and extra channels (alpha, ...) are dropped. Alpha is never multiplied in: colours are
 * returned as stored. */
OIIO_SHIM_API int oiio_read_image_rgb(const char* path, float* out, size_t n_floats);

/* A new private TextureSystem (not OpenImageIO's shared one), or NULL. */
OIIO_SHIM_API oiio_texsys* oiio_texsys_create(void);
/* Destroys the TextureSystem, its cache and every texture opened from it. Free textures
 * first: their handles dangle afterwards. */
OIIO_SHIM_API void oiio_texsys_free(oiio_texsys* ts);

/* Opens `path` in `ts` and reads its header, so that a missing or unreadable file fails here
 * rather than at lookup time. Returns NULL on failure. */
OIIO_SHIM_API oiio_texture* oiio_texture_open(oiio_texsys* ts, const char* path);
OIIO_SHIM_API void oiio_texture_free(oiio_texture* tex);
/* Width, height and channel count of an opened texture. */
OIIO_SHIM_API int oiio_texture_info(const oiio_texture* tex, size_t* width, size_t* height,
                                    size_t* nchannels);

/* Pure bilinear lookup of the top level (no MIP filtering, zero derivatives) at (s, t).
 * Writes RGB (a one-channel texture is replicated). Thread-safe: any number of threads may
 * look up the same texture at once. */
OIIO_SHIM_API int oiio_texture_lookup(const oiio_texture* tex, float s, float t,
                                      oiio_wrap wrap_s, oiio_wrap wrap_t, float out_rgb[3]);

/* The same for n points: s[i], t[i] -> out_rgb[3*i .. 3*i+3]. */
OIIO_SHIM_API int oiio_texture_lookup_batch(const oiio_texture* tex, size_t n, const float* s,
                                            const float* t, oiio_wrap wrap_s, oiio_wrap wrap_t,
                                            float* out_rgb);

#ifdef __cplusplus
}
#endif

#endif /* LUZ_OIIO_SHIM_H */
