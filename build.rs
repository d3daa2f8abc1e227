//! Build script: bindgen over Embree's headers (linked by name), and the OpenImageIO shim built
//! as its own shared object so that only scenes that use images ever load OpenImageIO.

use std::env;
use std::path::{Path, PathBuf};

fn main() {
    let out_dir = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    build_embree(&out_dir);
    build_oiio_shim(&out_dir);
}

/// Embree 3: Debian ships no pkg-config file, so link `embree3` by name; `EMBREE_DIR` points at
/// a custom install (with `include/` and `lib/` below it).
fn build_embree(out_dir: &Path) {
    println!("cargo:rerun-if-changed=ffi/embree.h");
    println!("cargo:rerun-if-env-changed=EMBREE_DIR");
    let mut clang_args = Vec::new();
    if let Ok(dir) = env::var("EMBREE_DIR") {
        let dir = PathBuf::from(dir);
        clang_args.push(format!("-I{}", dir.join("include").display()));
        println!(
            "cargo:rustc-link-search=native={}",
            dir.join("lib").display()
        );
        println!(
            "cargo:rustc-link-search=native={}",
            dir.join("lib64").display()
        );
    }
    println!("cargo:rustc-link-lib=dylib=embree3");

    let bindings = bindgen::Builder::default()
        .header("ffi/embree.h")
        .clang_args(&clang_args)
        .allowlist_function("rtc.*")
        .allowlist_type("RTC.*")
        .allowlist_var("RTC.*")
        // Flag types are OR'd together (ROBUST | COMPACT): bitfield enums, not Rust enums.
        .bitfield_enum("RTCSceneFlags")
        .bitfield_enum("RTCBuildFlags")
        .bitfield_enum("RTCIntersectContextFlags")
        .bitfield_enum("RTCCurveFlags")
        .rustified_enum("RTCError")
        .rustified_enum("RTCGeometryType")
        .rustified_enum("RTCBufferType")
        .rustified_enum("RTCFormat")
        .rustified_enum("RTCBuildQuality")
        .rustified_enum("RTCDeviceProperty")
        .derive_default(true)
        .layout_tests(false)
        .generate()
        .unwrap_or_else(|e| {
            panic!(
                "bindgen could not read embree3/rtcore.h ({e}). Install Debian's \
                 `libembree-dev clang` (bindgen needs the `clang` package for its headers), \
                 or set EMBREE_DIR to an Embree 3 install."
            )
        });
    bindings
        .write_to_file(out_dir.join("embree_bindings.rs"))
        .expect("write embree bindings");
}

/// The OpenImageIO shim: C++17, compiled with the compiler `cc` selects, linked as a shared
/// object against OpenImageIO (found by pkg-config). The binary embeds the object and loads it
/// at run time (see `src/image/oiio.rs`), so `cargo install` needs no file beside the binary.
fn build_oiio_shim(out_dir: &Path) {
    println!("cargo:rerun-if-changed=ffi/oiio_shim.h");
    println!("cargo:rerun-if-changed=ffi/oiio_shim.cpp");
    let oiio = pkg_config::Config::new()
        .cargo_metadata(false)
        .probe("OpenImageIO")
        .unwrap_or_else(|e| {
            panic!("pkg-config found no OpenImageIO ({e}); install Debian's `libopenimageio-dev`")
        });

    let compiler = cc::Build::new()
        .cpp(true)
        .std("c++17")
        .opt_level(2)
        .pic(true)
        .warnings(true)
        .get_compiler();
    let so_path = out_dir.join("liboiio_shim.so");
    let mut cmd = compiler.to_command();
    cmd.arg("-shared")
        .arg("-fPIC")
        .arg("-std=c++17")
        .arg("-fvisibility=hidden")
        .arg("ffi/oiio_shim.cpp")
        .arg("-o")
        .arg(&so_path);
    for inc in &oiio.include_paths {
        cmd.arg(format!("-I{}", inc.display()));
    }
    // Unresolved symbols must fail here, not at dlopen time in a user's render.
    cmd.arg("-Wl,--no-undefined");
    for dir in &oiio.link_paths {
        cmd.arg(format!("-L{}", dir.display()));
        // The shim is loaded from an anonymous file, so it cannot rely on a path next to it:
        // a non-system OpenImageIO must be found through the shim's own run path.
        cmd.arg(format!("-Wl,-rpath,{}", dir.display()));
    }
    for lib in &oiio.libs {
        cmd.arg(format!("-l{lib}"));
    }
    let status = cmd
        .status()
        .unwrap_or_else(|e| panic!("could not run the C++ compiler for ffi/oiio_shim.cpp: {e}"));
    assert!(status.success(), "compiling ffi/oiio_shim.cpp failed");

    let bindings = bindgen::Builder::default()
        .header("ffi/oiio_shim.h")
        .allowlist_function("oiio_.*")
        .allowlist_type("oiio_.*|Oiio.*")
        .allowlist_var("OIIO_SHIM_.*")
        // A loader struct with one fn pointer per symbol, filled by libloading at run time.
        .dynamic_library_name("OiioShim")
        .dynamic_link_require_all(true)
        .layout_tests(false)
        .generate()
        .expect("bindgen over ffi/oiio_shim.h");
    bindings
        .write_to_file(out_dir.join("oiio_bindings.rs"))
        .expect("write oiio bindings");
}
