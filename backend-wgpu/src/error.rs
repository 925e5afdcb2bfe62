//! Errors of the wgpu device. Validation errors are caught with error scopes and returned, never
//! panicked on.

/// What went wrong on (or before reaching) the GPU.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum WgpuError {
    /// No adapter could be created (no GPU driver, not even a software one).
    NoAdapter(String),
    /// The adapter refused the device request.
    RequestDevice(String),
    /// A buffer would exceed an adapter limit.
    Limit {
        /// What was being allocated.
        what: &'static str,
        /// The `wgpu::Limits` field at fault.
        limit: &'static str,
        /// Bytes needed.
        needed: u64,
        /// The adapter's value.
        allowed: u64,
    },
    /// wgpu reported a validation error.
    Validation(String),
    /// The device ran out of memory.
    OutOfMemory(String),
    /// Another device error (internal, lost device, failed map).
    Device(String),
    /// A stage was called before `load_scene` / `begin_frame`.
    NotReady(&'static str),
    /// A buffer passed in has the wrong length.
    SizeMismatch(&'static str),
    /// A feature this backend does not implement yet.
    Unsupported(&'static str),
    /// The scene's kd-tree breaks an invariant the kernels rely on to end (a hand-made or
    /// modified `PreparedScene`).
    BadTree(candela_core::accel::TreeError),
    /// A kernel binds more storage buffers than the device allows per shader stage.
    TooManyStorageBuffers {
        /// The kernel's entry point.
        kernel: &'static str,
        /// Storage buffers it binds.
        needed: u32,
        /// The device's `max_storage_buffers_per_shader_stage`.
        allowed: u32,
    },
}

impl std::fmt::Display for WgpuError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WgpuError::NoAdapter(e) => write!(f, "wgpu: no GPU adapter available: {e}"),
            WgpuError::RequestDevice(e) => write!(f, "wgpu: the adapter refused a device: {e}"),
            WgpuError::Limit {
                what,
                limit,
                needed,
                allowed,
            } => write!(
                f,
                "wgpu: {what} needs {needed} bytes, more than the adapter's {limit} ({allowed} bytes); \
                 the scene or image is too large for this GPU"
            ),
            WgpuError::Validation(e) => write!(f, "wgpu validation error: {e}"),
            WgpuError::BadTree(e) => write!(f, "wgpu: scene refused: {e}"),
            WgpuError::OutOfMemory(e) => write!(f, "wgpu: out of GPU memory: {e}"),
            WgpuError::Device(e) => write!(f, "wgpu device error: {e}"),
            WgpuError::NotReady(what) => {
                write!(f, "wgpu device: {what} called before it was set up")
            }
            WgpuError::SizeMismatch(what) => write!(f, "wgpu device: {what} has the wrong length"),
            WgpuError::TooManyStorageBuffers {
                kernel,
                needed,
                allowed,
            } => write!(
                f,
                "wgpu: kernel {kernel} binds {needed} storage buffers, more than the device's \
                 max_storage_buffers_per_shader_stage ({allowed}); hybrid mode needs a device \
                 created with at least {needed} (WgpuDevice::new asks for the adapter's limits); \
                 on this adapter, render with --mode pt or --backend cpu"
            ),
            WgpuError::Unsupported(what) => {
                write!(f, "wgpu device: {what} is not implemented on this backend yet (use --backend cpu)")
            }
        }
    }
}

impl std::error::Error for WgpuError {}

impl From<wgpu::Error> for WgpuError {
    fn from(e: wgpu::Error) -> Self {
        match e {
            wgpu::Error::OutOfMemory { .. } => WgpuError::OutOfMemory(e.to_string()),
            wgpu::Error::Validation { description, .. } => WgpuError::Validation(description),
            other => WgpuError::Device(other.to_string()),
        }
    }
}
