// The C ABI of oiio_shim.h over OpenImageIO 2.4. Each entry point is wrapped in GUARD so that
// no C++ exception can unwind into Rust (that would be undefined behaviour); failures become
// a nonzero return or NULL plus a thread-local message.

// texture.h uses Imath types without including them on Debian's OIIO 2.4.
#include <OpenImageIO/Imath.h>
#include <OpenImageIO/imagecache.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/texture.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "oiio_shim.h"

using namespace OIIO;

struct oiio_texsys {
    TextureSystem* ts;
};

struct oiio_texture {
    TextureSystem* ts;
    TextureSystem::TextureHandle* handle;
    std::string path;
    size_t width, height, nchannels;
};

namespace {

thread_local std::string g_last_error;

void set_error(std::string msg)
{
    g_last_error = std::move(msg);
}

// Sets the error to "<what> '<path>': <detail>" (detail may be empty).
void set_path_error(const char* what, const char* path, const std::string& detail)
{
    std::string msg = what;
    msg += " '";
    msg += path ? path : "(null)";
    msg += "'";
    if (!detail.empty()) {
        msg += ": ";
        msg += detail;
    }
    // OIIO messages often end in a newline; the Rust side embeds this in one line.
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' '))
        msg.pop_back();
    set_error(std::move(msg));
}

// Runs `body`, turning any exception into an error message and `fail`.
template<typename T, typename F> T guarded(const char* fn, T fail, F&& body) noexcept
{
    try {
        return body();
    } catch (const std::exception& e) {
        set_error(std::string(fn) + ": C++ exception: " + e.what());
    } catch (...) {
        set_error(std::string(fn) + ": unknown C++ exception");
    }
    return fail;
}

// Readability check before OIIO: a clearer message than OIIO's for the commonest mistake.
bool check_readable(const char* path)
{
    if (!path) {
        set_error("null path");
        return false;
    }
    FILE* f = std::fopen(path, "rb");
    if (!f) {
        set_path_error("cannot open", path, std::strerror(errno));
        return false;
    }
    std::fclose(f);
    return true;
}

// Opens the first subimage without associating alpha, so RGB comes back as stored.
std::unique_ptr<ImageInput> open_input(const char* path)
{
    ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = ImageInput::open(path, &config);
    if (!in)
        set_path_error("cannot read image", path, OIIO::geterror());
    return in;
}

TextureOpt::Wrap to_oiio_wrap(oiio_wrap w)
{
    switch (w) {
    case OIIO_WRAP_CLAMP: return TextureOpt::WrapClamp;
    case OIIO_WRAP_BLACK: return TextureOpt::WrapBlack;
    case OIIO_WRAP_PERIODIC:
    default: return TextureOpt::WrapPeriodic;
    }
}

TextureOpt bilinear_opt(oiio_wrap wrap_s, oiio_wrap wrap_t)
{
    TextureOpt opt;
    opt.interpmode = TextureOpt::InterpBilinear;
    opt.mipmode    = TextureOpt::MipModeNoMIP;
    opt.swrap      = to_oiio_wrap(wrap_s);
    opt.twrap      = to_oiio_wrap(wrap_t);
    opt.firstchannel = 0;
    opt.fill         = 0.0f;
    return opt;
}

// One lookup; the texture's channel count decides how many channels OIIO returns.
bool lookup_one(const oiio_texture* tex, TextureOpt& opt, float s, float t, float* out)
{
    const int nc = tex->nchannels >= 3 ? 3 : 1;
    float res[3] = { 0.0f, 0.0f, 0.0f };
    // Null per-thread info: OIIO then uses the calling thread's own, which keeps lookups from
    // many threads independent.
    bool ok = tex->ts->texture(tex->handle, nullptr, opt, s, t, 0.0f, 0.0f, 0.0f, 0.0f, nc,
                               res);
    if (!ok) {
        set_path_error("texture lookup failed for", tex->path.c_str(), tex->ts->geterror());
        return false;
    }
    if (nc == 1)
        res[1] = res[2] = res[0];
    out[0] = res[0];
    out[1] = res[1];
    out[2] = res[2];
    return true;
}

}  // namespace

extern "C" {

OIIO_SHIM_API const char* oiio_last_error(void)
{
    return g_last_error.c_str();
}

OIIO_SHIM_API int oiio_abi_version(void)
{
    return OIIO_SHIM_ABI_VERSION;
}

OIIO_SHIM_API int oiio_image_info(const char* path, size_t* width, size_t* height,
                                  size_t* nchannels)
{
    return guarded("oiio_image_info", 1, [&]() -> int {
        if (!check_readable(path))
            return 1;
        auto in = open_input(path);
        if (!in)
            return 1;
        const ImageSpec& spec = in->spec();
        if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
            set_path_error("image has no pixels", path, "");
            return 1;
        }
        if (width)
            *width = size_t(spec.width);
        if (height)
            *height = size_t(spec.height);
        if (nchannels)
            *nchannels = size_t(spec.nchannels);
        return 0;
    });
}

OIIO_SHIM_API int oiio_read_image_rgb(const char* path, float* out, size_t n_floats)
{
    return guarded("oiio_read_image_rgb", 1, [&]() -> int {
        if (!out) {
            set_path_error("null output buffer for", path, "");
            return 1;
        }
        if (!check_readable(path))
            return 1;
        auto in = open_input(path);
        if (!in)
            return 1;
        const ImageSpec spec = in->spec();
        const size_t w = size_t(std::max(spec.width, 0));
        const size_t h = size_t(std::max(spec.height, 0));
        const size_t nc = size_t(std::max(spec.nchannels, 0));
        if (w == 0 || h == 0 || nc == 0) {
            set_path_error("image has no pixels", path, "");
            return 1;
        }
        if (n_floats != w * h * 3) {
            set_path_error("output buffer size does not match image", path,
                           std::to_string(n_floats) + " floats given, "
                               + std::to_string(w * h * 3) + " needed");
            return 1;
        }
        const int chend = int(std::min<size_t>(nc, 3));
        if (chend == 3) {
            // Straight into the caller's buffer; OIIO converts to float.
            if (!in->read_image(0, 0, 0, 3, TypeFloat, out)) {
                set_path_error("cannot decode image", path, in->geterror());
                return 1;
            }
        } else {
            std::vector<float> grey(w * h);
            if (!in->read_image(0, 0, 0, 1, TypeFloat, grey.data())) {
                set_path_error("cannot decode image", path, in->geterror());
                return 1;
            }
            for (size_t i = 0; i < w * h; ++i)
                out[3 * i] = out[3 * i + 1] = out[3 * i + 2] = grey[i];
        }
        return 0;
    });
}

OIIO_SHIM_API oiio_texsys* oiio_texsys_create(void)
{
    return guarded("oiio_texsys_create", (oiio_texsys*)nullptr, []() -> oiio_texsys* {
        // shared = false: a cache of our own, destroyed with it, untouched by other users of
        // OIIO in the process.
        TextureSystem* ts = TextureSystem::create(false);
        if (!ts) {
            set_error("could not create an OpenImageIO TextureSystem: " + OIIO::geterror());
            return nullptr;
        }
        // Keep colours as stored when a texture has alpha (OIIO premultiplies by default).
        ts->attribute("unassociatedalpha", 1);
        // Plain scanline images (EXR, PNG, HDR) are the norm for luz, not tiled MIP-mapped TX.
        ts->attribute("accept_untiled", 1);
        ts->attribute("accept_unmipped", 1);
        auto* h = new oiio_texsys { ts };
        return h;
    });
}

OIIO_SHIM_API void oiio_texsys_free(oiio_texsys* ts)
{
    guarded("oiio_texsys_free", 0, [&]() -> int {
        if (ts) {
            TextureSystem::destroy(ts->ts);
            delete ts;
        }
        return 0;
    });
}

OIIO_SHIM_API oiio_texture* oiio_texture_open(oiio_texsys* ts, const char* path)
{
    return guarded("oiio_texture_open", (oiio_texture*)nullptr, [&]() -> oiio_texture* {
        if (!ts) {
            set_path_error("null texture system for", path, "");
            return nullptr;
        }
        if (!check_readable(path))
            return nullptr;
        TextureSystem* sys = ts->ts;
        TextureSystem::TextureHandle* handle = sys->get_texture_handle(ustring(path));
        // get_texture_handle succeeds for any name; good() forces the header to be read.
        if (!handle || !sys->good(handle)) {
            set_path_error("cannot open texture", path, sys->geterror());
            return nullptr;
        }
        int res[2] = { 0, 0 };
        int nc     = 0;
        if (!sys->get_texture_info(handle, nullptr, 0, ustring("resolution"),
                                   TypeDesc(TypeDesc::INT, 2), res)
            || !sys->get_texture_info(handle, nullptr, 0, ustring("channels"), TypeInt, &nc)
            || res[0] <= 0 || res[1] <= 0 || nc <= 0) {
            set_path_error("cannot query texture", path, sys->geterror());
            return nullptr;
        }
        auto* tex = new oiio_texture { sys, handle, std::string(path), size_t(res[0]),
                                       size_t(res[1]), size_t(nc) };
        return tex;
    });
}

OIIO_SHIM_API void oiio_texture_free(oiio_texture* tex)
{
    // The TextureHandle itself belongs to the TextureSystem's cache.
    guarded("oiio_texture_free", 0, [&]() -> int {
        delete tex;
        return 0;
    });
}

OIIO_SHIM_API int oiio_texture_info(const oiio_texture* tex, size_t* width, size_t* height,
                                    size_t* nchannels)
{
    if (!tex) {
        set_error("oiio_texture_info: null texture");
        return 1;
    }
    if (width)
        *width = tex->width;
    if (height)
        *height = tex->height;
    if (nchannels)
        *nchannels = tex->nchannels;
    return 0;
}

OIIO_SHIM_API int oiio_texture_lookup(const oiio_texture* tex, float s, float t,
                                      oiio_wrap wrap_s, oiio_wrap wrap_t, float out_rgb[3])
{
    return guarded("oiio_texture_lookup", 1, [&]() -> int {
        if (!tex || !out_rgb) {
            set_error("oiio_texture_lookup: null argument");
            return 1;
        }
        TextureOpt opt = bilinear_opt(wrap_s, wrap_t);
        return lookup_one(tex, opt, s, t, out_rgb) ? 0 : 1;
    });
}

OIIO_SHIM_API int oiio_texture_lookup_batch(const oiio_texture* tex, size_t n, const float* s,
                                            const float* t, oiio_wrap wrap_s, oiio_wrap wrap_t,
                                            float* out_rgb)
{
    return guarded("oiio_texture_lookup_batch", 1, [&]() -> int {
        if (n == 0)
            return 0;
        if (!tex || !s || !t || !out_rgb) {
            set_error("oiio_texture_lookup_batch: null argument");
            return 1;
        }
        // One options object and one crossing of the ABI for the whole batch; OIIO's own
        // batched API wants SIMD-width SOA blocks, which buys little for bilinear lookups.
        TextureOpt opt = bilinear_opt(wrap_s, wrap_t);
        for (size_t i = 0; i < n; ++i)
            if (!lookup_one(tex, opt, s[i], t[i], out_rgb + 3 * i))
                return 1;
        return 0;
    });
}

}  // extern "C"
