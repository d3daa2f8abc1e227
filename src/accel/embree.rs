//! Safe RAII wrappers over Embree 3 (bindgen bindings): device, scene, shared-buffer triangle
//! meshes, analytic spheres, disks and cylinders as user geometry, and single-ray `intersect`
//! / `occluded` (fixed-width packets in [`packet`], the user-geometry callbacks in
//! `user_geometry`).
//!
//! Pitfalls of this platform's Embree 3.13 that the wrapper hides from callers:
//! - Debian's build has ray masks enabled: a ray whose `mask` is 0 hits nothing, so rays are
//!   sent with `mask = u32::MAX`.
//! - `tfar` starts at the segment end (infinity for open rays) and `geomID` at INVALID; an
//!   occluded ray comes back with `tfar = -inf`.
//! - `rtcInitIntersectContext` is force-inline (bindgen cannot emit it) and
//!   `RTC_INVALID_GEOMETRY_ID` is a cast macro: both are re-created here.
//! - Embree reads vertices with 16-byte loads: the vertex buffer carries one padding vertex.
//! - Denormals slow Embree down and it warns: every tracing thread calls
//!   [`enable_flush_to_zero`].

use std::ffi::c_void;
use std::ptr::NonNull;
use std::sync::Arc;
use std::sync::atomic::{AtomicI64, Ordering};

use glam::{Mat4, Vec3};

use crate::geometry::{Analytic, Ray, SphereGeom, TriangleBuffers};

#[allow(
    non_camel_case_types,
    non_snake_case,
    non_upper_case_globals,
    dead_code,
    clippy::all,
    clippy::undocumented_unsafe_blocks
)]
mod ffi {
    include!(concat!(env!("OUT_DIR"), "/embree_bindings.rs"));
}

pub mod packet;
mod user_geometry;

use user_geometry::{
    analytic_bounds, analytic_intersect, analytic_occluded, sphere_bounds, sphere_intersect,
    sphere_occluded,
};

/// `RTC_INVALID_GEOMETRY_ID` (`(unsigned int)-1`), which bindgen does not emit.
pub const INVALID_ID: u32 = u32::MAX;

/// Errors reported by Embree.
#[derive(Debug, thiserror::Error)]
pub enum EmbreeError {
    #[error("Embree: could not create a device ({0})")]
    Device(String),
    #[error("Embree: {what} failed ({code})")]
    Call { what: &'static str, code: String },
}

/// Sets flush-to-zero and denormals-are-zero in MXCSR for the calling thread, as Embree asks.
pub fn enable_flush_to_zero() {
    #[cfg(target_arch = "x86_64")]
    {
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr/ldmxcsr only read and write the calling thread's MXCSR register via
        // a valid pointer to a local; setting FTZ (bit 15) and DAZ (bit 6) is always allowed.
        unsafe {
            std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack));
            csr |= 0x8040;
            std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack));
        }
    }
}

/// Bytes Embree has allocated on one device (BVH nodes, primitive copies, build scratch),
/// counted by a memory-monitor callback; `peak` is the high-water mark.
#[derive(Debug, Default)]
pub struct MemoryCounter {
    current: AtomicI64,
    peak: AtomicI64,
}

impl MemoryCounter {
    /// Bytes held by Embree now.
    pub fn current(&self) -> u64 {
        self.current.load(Ordering::Relaxed).max(0) as u64
    }
    /// Highest number of bytes Embree held at once (includes build scratch).
    pub fn peak(&self) -> u64 {
        self.peak.load(Ordering::Relaxed).max(0) as u64
    }
}

unsafe extern "C" fn memory_monitor(ptr: *mut c_void, bytes: isize, _post: bool) -> bool {
    // SAFETY: ptr is the boxed MemoryCounter registered in `with_config`; the Device owns the
    // box and releases the Embree device (so no more callbacks) before dropping it.
    let counter = unsafe { &*(ptr as *const MemoryCounter) };
    let now = counter.current.fetch_add(bytes as i64, Ordering::Relaxed) + bytes as i64;
    counter.peak.fetch_max(now, Ordering::Relaxed);
    true
}

/// An Embree device (`RTCDevice`), released on drop.
pub struct Device {
    raw: NonNull<ffi::RTCDeviceTy>,
    memory: Box<MemoryCounter>,
}

// SAFETY: Embree devices are thread-safe objects (the API allows use from any thread).
unsafe impl Send for Device {}
// SAFETY: as above; the device is only read after creation.
unsafe impl Sync for Device {}

impl Device {
    /// A device with Embree's default configuration (`threads` = 0 lets Embree choose).
    pub fn new() -> Result<Arc<Self>, EmbreeError> {
        Self::with_config("")
    }

    /// A device configured for a render on `threads` threads (0: Embree chooses), with
    /// huge pages where the kernel allows them (see [`device_config`]).
    pub fn for_threads(threads: usize) -> Result<Arc<Self>, EmbreeError> {
        Self::with_config(&device_config(threads))
    }

    pub fn with_config(config: &str) -> Result<Arc<Self>, EmbreeError> {
        let cfg = std::ffi::CString::new(config)
            .map_err(|_| EmbreeError::Device("configuration string contains NUL".into()))?;
        // SAFETY: cfg is a valid NUL-terminated string for the duration of the call.
        let raw = unsafe { ffi::rtcNewDevice(cfg.as_ptr()) };
        let raw = NonNull::new(raw).ok_or_else(|| {
            // SAFETY: a null device is allowed here: it reads the global creation error.
            let code = unsafe { ffi::rtcGetDeviceError(std::ptr::null_mut()) };
            EmbreeError::Device(format!("{code:?}"))
        })?;
        let memory = Box::new(MemoryCounter::default());
        // SAFETY: raw is a live device; the counter is boxed (stable address) and lives in the
        // Device, which releases the Embree device before the box is dropped.
        unsafe {
            ffi::rtcSetDeviceMemoryMonitorFunction(
                raw.as_ptr(),
                Some(memory_monitor),
                &*memory as *const MemoryCounter as *mut c_void,
            )
        };
        Ok(Arc::new(Device { raw, memory }))
    }

    /// Embree's own allocations on this device.
    pub fn memory(&self) -> &MemoryCounter {
        &self.memory
    }

    fn check(&self, what: &'static str) -> Result<(), EmbreeError> {
        // SAFETY: self.raw is a live device.
        let code = unsafe { ffi::rtcGetDeviceError(self.raw.as_ptr()) };
        if code == ffi::RTCError::RTC_ERROR_NONE {
            Ok(())
        } else {
            Err(EmbreeError::Call {
                what,
                code: format!("{code:?}"),
            })
        }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: we own one reference to a live device; scenes hold an Arc so none outlive it.
        unsafe { ffi::rtcReleaseDevice(self.raw.as_ptr()) }
    }
}

/// Embree's device configuration string: `threads=N` for its build tasks when `threads` > 0,
/// and `hugepages=1` unless `/sys/kernel/mm/transparent_hugepage/enabled` says `[never]`
/// (Embree then allocates its BVH in 2 MB pages: fewer TLB misses in both build and traversal).
pub fn device_config(threads: usize) -> String {
    let mut parts = Vec::new();
    if threads > 0 {
        parts.push(format!("threads={threads}"));
    }
    let thp = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled");
    if thp.is_ok_and(|t| !t.contains("[never]")) {
        parts.push("hugepages=1".to_string());
    }
    parts.join(",")
}

/// Scene build settings (Embree flags and quality).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuildOptions {
    pub robust: bool,
    pub compact: bool,
    pub quality: BuildQuality,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            robust: true,
            compact: false,
            quality: BuildQuality::Medium,
        }
    }
}

/// `render.bvh_quality`, `--bvh-quality`.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum BuildQuality {
    Low,
    Medium,
    High,
}

/// A hit returned by [`Scene::intersect`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    /// Geometry id: in the top-level scene, or inside the instanced scene when `inst_id` is set.
    pub geom_id: u32,
    /// Id of the instance geometry (in the top-level scene) the hit went through, or
    /// [`INVALID_ID`] for geometry attached directly.
    pub inst_id: u32,
    pub prim_id: u32,
    /// Barycentrics of vertices 1 and 2 for triangles; unused (0) for spheres.
    pub u: f32,
    pub v: f32,
    /// Unnormalised geometric normal as Embree reports it (for triangles, (v1−v0)×(v2−v0)
    /// orientation; for spheres, outward; zero for disks and cylinders, whose normal is found
    /// when the hit is shaded).
    pub ng: Vec3,
}

/// What a geometry slot of the scene holds, kept alive as long as Embree references it.
/// Never read from Rust: Embree reads the memory through the pointers it was given.
#[allow(dead_code)]
enum Attached {
    Mesh(Arc<TriangleBuffers>),
    Sphere(Box<SphereGeom>),
    Analytic(Box<Analytic>),
    Instance(Arc<Scene>),
}

/// A committed Embree scene. Build with [`SceneBuilder`].
pub struct Scene {
    raw: NonNull<ffi::RTCSceneTy>,
    _device: Arc<Device>,
    _attached: Vec<Attached>,
}

// SAFETY: a committed Embree scene may be traversed from many threads at once; it is never
// modified after commit (the builder consumes itself).
unsafe impl Send for Scene {}
// SAFETY: as above.
unsafe impl Sync for Scene {}

impl Scene {
    /// Whether Embree traverses this scene robustly (its flags, read back from Embree).
    pub fn robust(&self) -> bool {
        // SAFETY: raw is a live committed scene owned by self.
        let flags = unsafe { ffi::rtcGetSceneFlags(self.raw.as_ptr()) };
        flags.0 & ffi::RTCSceneFlags::RTC_SCENE_FLAG_ROBUST.0 != 0
    }
}

pub struct SceneBuilder {
    raw: NonNull<ffi::RTCSceneTy>,
    device: Arc<Device>,
    attached: Vec<Attached>,
    options: BuildOptions,
}

impl SceneBuilder {
    pub fn new(device: Arc<Device>, options: BuildOptions) -> Result<Self, EmbreeError> {
        // SAFETY: device is live (we hold an Arc).
        let raw = unsafe { ffi::rtcNewScene(device.raw.as_ptr()) };
        let raw = NonNull::new(raw).ok_or(EmbreeError::Call {
            what: "rtcNewScene",
            code: "null scene".into(),
        })?;
        let mut flags = ffi::RTCSceneFlags::RTC_SCENE_FLAG_NONE;
        if options.robust {
            flags |= ffi::RTCSceneFlags::RTC_SCENE_FLAG_ROBUST;
        }
        if options.compact {
            flags |= ffi::RTCSceneFlags::RTC_SCENE_FLAG_COMPACT;
        }
        // SAFETY: raw is a live scene owned by this builder.
        unsafe {
            ffi::rtcSetSceneFlags(raw.as_ptr(), flags);
            ffi::rtcSetSceneBuildQuality(raw.as_ptr(), quality(options.quality));
        }
        let builder = SceneBuilder {
            raw,
            device,
            attached: Vec::new(),
            options,
        };
        builder.device.check("rtcNewScene")?;
        Ok(builder)
    }

    /// Next geometry id; ids are dense and equal to attachment order.
    pub fn next_id(&self) -> u32 {
        self.attached.len() as u32
    }

    /// Attaches a triangle mesh whose buffers Embree reads in place.
    pub fn add_triangles(&mut self, mesh: Arc<TriangleBuffers>) -> Result<u32, EmbreeError> {
        let id = self.next_id();
        let dev = self.device.raw.as_ptr();
        // SAFETY: the device is live; buffers are kept alive in `self.attached` (then in the
        // Scene) for as long as the Embree scene exists; the vertex buffer has the padding
        // vertex Embree's 16-byte loads need; strides match the element types.
        unsafe {
            let geom = ffi::rtcNewGeometry(dev, ffi::RTCGeometryType::RTC_GEOMETRY_TYPE_TRIANGLE);
            ffi::rtcSetSharedGeometryBuffer(
                geom,
                ffi::RTCBufferType::RTC_BUFFER_TYPE_VERTEX,
                0,
                ffi::RTCFormat::RTC_FORMAT_FLOAT3,
                mesh.padded_positions().as_ptr() as *const c_void,
                0,
                12,
                mesh.positions().len(),
            );
            ffi::rtcSetSharedGeometryBuffer(
                geom,
                ffi::RTCBufferType::RTC_BUFFER_TYPE_INDEX,
                0,
                ffi::RTCFormat::RTC_FORMAT_UINT3,
                mesh.indices().as_ptr() as *const c_void,
                0,
                12,
                mesh.indices().len(),
            );
            ffi::rtcSetGeometryBuildQuality(geom, quality(self.options.quality));
            ffi::rtcCommitGeometry(geom);
            ffi::rtcAttachGeometryByID(self.raw.as_ptr(), geom, id);
            ffi::rtcReleaseGeometry(geom);
        }
        self.attached.push(Attached::Mesh(mesh));
        self.device.check("triangle geometry")?;
        Ok(id)
    }

    /// Attaches an analytic sphere (user geometry with an f64 intersection routine).
    pub fn add_sphere(&mut self, sphere: SphereGeom) -> Result<u32, EmbreeError> {
        debug_assert!(sphere.center.is_finite() && sphere.radius.is_finite());
        let id = self.next_id();
        let boxed = Box::new(sphere);
        let user_ptr = &*boxed as *const SphereGeom as *mut c_void;
        let dev = self.device.raw.as_ptr();
        // SAFETY: the boxed sphere has a stable address and lives in `attached` as long as the
        // scene; the callbacks only read it through the user pointer.
        unsafe {
            let geom = ffi::rtcNewGeometry(dev, ffi::RTCGeometryType::RTC_GEOMETRY_TYPE_USER);
            ffi::rtcSetGeometryUserPrimitiveCount(geom, 1);
            ffi::rtcSetGeometryUserData(geom, user_ptr);
            ffi::rtcSetGeometryBoundsFunction(geom, Some(sphere_bounds), std::ptr::null_mut());
            ffi::rtcSetGeometryIntersectFunction(geom, Some(sphere_intersect));
            ffi::rtcSetGeometryOccludedFunction(geom, Some(sphere_occluded));
            ffi::rtcCommitGeometry(geom);
            ffi::rtcAttachGeometryByID(self.raw.as_ptr(), geom, id);
            ffi::rtcReleaseGeometry(geom);
        }
        self.attached.push(Attached::Sphere(boxed));
        self.device.check("sphere geometry")?;
        Ok(id)
    }

    /// Attaches an analytic disk or cylinder (user geometry intersected in f64).
    pub fn add_analytic(&mut self, shape: Analytic) -> Result<u32, EmbreeError> {
        let id = self.next_id();
        let boxed = Box::new(shape);
        let user_ptr = &*boxed as *const Analytic as *mut c_void;
        let dev = self.device.raw.as_ptr();
        // SAFETY: the boxed shape has a stable address and lives in `attached` as long as the
        // scene; the callbacks only read it through the user pointer.
        unsafe {
            let geom = ffi::rtcNewGeometry(dev, ffi::RTCGeometryType::RTC_GEOMETRY_TYPE_USER);
            ffi::rtcSetGeometryUserPrimitiveCount(geom, 1);
            ffi::rtcSetGeometryUserData(geom, user_ptr);
            ffi::rtcSetGeometryBoundsFunction(geom, Some(analytic_bounds), std::ptr::null_mut());
            ffi::rtcSetGeometryIntersectFunction(geom, Some(analytic_intersect));
            ffi::rtcSetGeometryOccludedFunction(geom, Some(analytic_occluded));
            ffi::rtcCommitGeometry(geom);
            ffi::rtcAttachGeometryByID(self.raw.as_ptr(), geom, id);
            ffi::rtcReleaseGeometry(geom);
        }
        self.attached.push(Attached::Analytic(boxed));
        self.device.check("analytic geometry")?;
        Ok(id)
    }

    /// Places a committed scene (built on the same device) with an object-to-world transform
    /// (affine: the bottom row of `to_world` is ignored). The instanced scene is stored once
    /// however many instances reference it; hits through it carry `inst_id` = the returned id.
    pub fn add_instance(&mut self, child: Arc<Scene>, to_world: &Mat4) -> Result<u32, EmbreeError> {
        if !Arc::ptr_eq(&child._device, &self.device) {
            return Err(EmbreeError::Call {
                what: "add_instance",
                code: "the instanced scene belongs to another device".into(),
            });
        }
        let id = self.next_id();
        let c = to_world.to_cols_array();
        // RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR: the three columns of the linear part, then the
        // translation.
        let xfm: [f32; 12] = [
            c[0], c[1], c[2], c[4], c[5], c[6], c[8], c[9], c[10], c[12], c[13], c[14],
        ];
        let dev = self.device.raw.as_ptr();
        // SAFETY: the device and the child scene are live (Arcs held; the child is kept in
        // `attached` for the life of this scene); xfm is 12 floats, read during the call.
        unsafe {
            let geom = ffi::rtcNewGeometry(dev, ffi::RTCGeometryType::RTC_GEOMETRY_TYPE_INSTANCE);
            ffi::rtcSetGeometryInstancedScene(geom, child.raw.as_ptr());
            ffi::rtcSetGeometryTransform(
                geom,
                0,
                ffi::RTCFormat::RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR,
                xfm.as_ptr() as *const c_void,
            );
            ffi::rtcCommitGeometry(geom);
            ffi::rtcAttachGeometryByID(self.raw.as_ptr(), geom, id);
            ffi::rtcReleaseGeometry(geom);
        }
        self.attached.push(Attached::Instance(child));
        self.device.check("instance geometry")?;
        Ok(id)
    }

    /// Builds the BVH.
    pub fn commit(self) -> Result<Scene, EmbreeError> {
        // SAFETY: raw is a live scene with all geometry attached.
        unsafe { ffi::rtcCommitScene(self.raw.as_ptr()) };
        self.device.check("rtcCommitScene")?;
        let this = std::mem::ManuallyDrop::new(self);
        // SAFETY: fields are moved out exactly once; `this` is never dropped.
        let (device, attached) =
            unsafe { (std::ptr::read(&this.device), std::ptr::read(&this.attached)) };
        Ok(Scene {
            raw: this.raw,
            _device: device,
            _attached: attached,
        })
    }
}

impl Drop for SceneBuilder {
    fn drop(&mut self) {
        // SAFETY: an uncommitted builder owns its scene reference.
        unsafe { ffi::rtcReleaseScene(self.raw.as_ptr()) }
    }
}

fn quality(q: BuildQuality) -> ffi::RTCBuildQuality {
    match q {
        BuildQuality::Low => ffi::RTCBuildQuality::RTC_BUILD_QUALITY_LOW,
        BuildQuality::Medium => ffi::RTCBuildQuality::RTC_BUILD_QUALITY_MEDIUM,
        BuildQuality::High => ffi::RTCBuildQuality::RTC_BUILD_QUALITY_HIGH,
    }
}

fn intersect_context() -> ffi::RTCIntersectContext {
    // What the force-inline rtcInitIntersectContext does.
    ffi::RTCIntersectContext {
        flags: ffi::RTCIntersectContextFlags::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT,
        filter: None,
        instID: [INVALID_ID],
    }
}

fn raw_ray(ray: &Ray) -> ffi::RTCRay {
    ffi::RTCRay {
        org_x: ray.o.x,
        org_y: ray.o.y,
        org_z: ray.o.z,
        tnear: ray.tmin,
        dir_x: ray.d.x,
        dir_y: ray.d.y,
        dir_z: ray.d.z,
        time: 0.0,
        tfar: ray.tmax,
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

impl Scene {
    /// The device this scene was built on (for instancing and memory reports).
    pub fn device(&self) -> &Arc<Device> {
        &self._device
    }

    /// Closest hit along the ray within `[tmin, tmax]`.
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if super::record::active() {
            super::record::push(ray, false);
        }
        let mut ctx = intersect_context();
        let mut rh = ffi::RTCRayHit {
            ray: raw_ray(ray),
            hit: ffi::RTCHit {
                geomID: INVALID_ID,
                primID: INVALID_ID,
                instID: [INVALID_ID],
                ..Default::default()
            },
        };
        // SAFETY: the scene is committed and alive; ctx and rh are valid, 16-byte aligned
        // (RTCRayHit is repr(align(16))) locals.
        unsafe { ffi::rtcIntersect1(self.raw.as_ptr(), &mut ctx, &mut rh) };
        if rh.hit.geomID == INVALID_ID {
            return None;
        }
        Some(Hit {
            t: rh.ray.tfar,
            geom_id: rh.hit.geomID,
            inst_id: rh.hit.instID[0],
            prim_id: rh.hit.primID,
            u: rh.hit.u,
            v: rh.hit.v,
            ng: Vec3::new(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z),
        })
    }

    /// Whether anything blocks the ray within `[tmin, tmax]`.
    pub fn occluded(&self, ray: &Ray) -> bool {
        if super::record::active() {
            super::record::push(ray, true);
        }
        let mut ctx = intersect_context();
        let mut r = raw_ray(ray);
        // SAFETY: as in `intersect`; RTCRay is 16-byte aligned.
        unsafe { ffi::rtcOccluded1(self.raw.as_ptr(), &mut ctx, &mut r) };
        r.tfar == f32::NEG_INFINITY
    }

    /// Bounds of everything in the scene (min, max).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut b = ffi::RTCBounds::default();
        // SAFETY: committed scene; b is a valid, aligned output.
        unsafe { ffi::rtcGetSceneBounds(self.raw.as_ptr(), &mut b) };
        (
            Vec3::new(b.lower_x, b.lower_y, b.lower_z),
            Vec3::new(b.upper_x, b.upper_y, b.upper_z),
        )
    }
}

impl Drop for Scene {
    fn drop(&mut self) {
        // SAFETY: we own the scene reference; attached buffers are dropped after this.
        unsafe { ffi::rtcReleaseScene(self.raw.as_ptr()) }
    }
}
