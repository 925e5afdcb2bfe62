//! The compute pipelines of one scene configuration (traversal stack size, feature bits): one
//! shader module per stage file, one explicit bind-group layout per kernel holding exactly the
//! bindings its entry point uses.

use std::collections::HashMap;

use candela_shaders::{feature_constants, source, Kernel, READ_ONLY_BINDINGS, UNIFORM_BINDINGS};

use crate::error::WgpuError;
use crate::gpu::Gpu;

/// How the kernels are compiled, beyond the scene's features (measured in BENCHMARKS.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KernelOptions {
    /// wgpu's shader runtime checks (injected bounds checks, loop bounding).
    pub runtime_checks: bool,
    /// wgpu's loop bounding alone (a counter added to every loop so that a non-terminating loop
    /// cannot be miscompiled); `runtime_checks: false` turns it off too. Off by default: every
    /// loop of the kernels ends on its own on any scene `load_scene` accepts (see
    /// [`crate::WgpuDevice::disable_loop_bounding`]), and the counters cost the traversal's
    /// inner loop a few per cent (BENCHMARKS.md §3).
    pub loop_bounding: bool,
    /// The per-ray 8-entry mailbox of tested triangles in traversal (`KD_MAILBOX`), off by
    /// default.
    pub mailbox: bool,
    /// At most this many traversal stack entries per thread (`None`: the tree's depth bound,
    /// which never overflows). A deeper walk falls back to kd-restart, which finds the same
    /// hits; a smaller stack is less per-thread memory to zero and to cache. Default
    /// [`DEFAULT_STACK_CAP`].
    pub stack_cap: Option<u32>,
}

/// The default traversal stack cap: 16 entries. Faster than the depth-bound stack on every
/// ray set measured on the H100 (conference primary rays +1.9 %, cornell-teapot's 4-spp primary
/// pass +38 %: BENCHMARKS.md §3, session 5); overflows restart (kd-restart) and keep the hits.
pub const DEFAULT_STACK_CAP: u32 = 16;

impl Default for KernelOptions {
    fn default() -> Self {
        KernelOptions {
            runtime_checks: true,
            loop_bounding: false,
            // Off: the same hits (the CPU has none), and 3x faster on the conference room
            // on the H100 (BENCHMARKS.md §3).
            mailbox: false,
            stack_cap: Some(DEFAULT_STACK_CAP),
        }
    }
}

/// A kernel's pipeline and the layout its bind groups are made for.
pub struct Program {
    /// The pipeline.
    pub pipeline: wgpu::ComputePipeline,
    /// Its group-0 layout.
    pub layout: wgpu::BindGroupLayout,
}

/// Every kernel, compiled for one (stack, features) configuration.
pub struct Programs {
    /// Traversal stack entries.
    pub stack: u32,
    /// Feature bits the pipelines were specialised for.
    pub features: u32,
    /// The options they were compiled with.
    pub options: KernelOptions,
    programs: HashMap<Kernel, Program>,
}

impl Programs {
    /// Compiles every kernel of [`Kernel::ALL`], those of [`Kernel::FUSED`] the device's
    /// storage-buffer limit allows, (the hybrid mode's are added on demand with
    /// [`Programs::add`]) with `options` (runtime checks are off only after
    /// `WgpuDevice::disable_runtime_checks`).
    pub fn new(
        gpu: &Gpu,
        stack: u32,
        features: u32,
        options: KernelOptions,
    ) -> Result<Programs, WgpuError> {
        let mut p = Programs {
            stack,
            features,
            options,
            programs: HashMap::new(),
        };
        p.add(gpu, &Kernel::ALL)?;
        let allowed = gpu.limits.max_storage_buffers_per_shader_stage as usize;
        let fused: Vec<Kernel> = Kernel::FUSED
            .into_iter()
            .filter(|k| k.storage_bindings() <= allowed)
            .collect();
        p.add(gpu, &fused)?;
        Ok(p)
    }

    /// Compiles those of `kernels` not compiled yet, for the same configuration.
    pub fn add(&mut self, gpu: &Gpu, kernels: &[Kernel]) -> Result<(), WgpuError> {
        let (stack, features, options) = (self.stack, self.features, self.options);
        // None: wgpu's default (every runtime check).
        let checks = if !options.runtime_checks {
            Some(wgpu::ShaderRuntimeChecks::unchecked())
        } else if !options.loop_bounding {
            Some(wgpu::ShaderRuntimeChecks {
                force_loop_bounding: false,
                ..wgpu::ShaderRuntimeChecks::checked()
            })
        } else {
            None
        };
        let programs = &mut self.programs;
        gpu.scoped(|| {
            let mut constants = feature_constants(features).to_vec();
            constants.push(("KD_MAILBOX", options.mailbox as u32 as f64));
            let mut modules = HashMap::new();
            for &k in kernels {
                if programs.contains_key(&k) {
                    continue;
                }
                let m = k.module();
                let module = modules.entry(m.name).or_insert_with(|| {
                    let src = source(m, stack);
                    let desc = wgpu::ShaderModuleDescriptor {
                        label: Some(m.name),
                        source: wgpu::ShaderSource::Wgsl(src.into()),
                    };
                    match checks {
                        None => gpu.device.create_shader_module(desc),
                        #[allow(unsafe_code)]
                        // SAFETY: the WGSL is our own. Without loop bounding (the default):
                        // every loop in it ends on any scene `load_scene` accepts (counted
                        // loops; walks over a tree checked at upload, with a capped number of
                        // restarts; see `WgpuDevice::disable_loop_bounding`), and the bounds
                        // checks stay. Without any checks: only after the unsafe
                        // `WgpuDevice::disable_runtime_checks`, whose caller guarantees a scene
                        // from `PreparedScene::new` (in-range tables).
                        Some(c) => unsafe { gpu.device.create_shader_module_trusted(desc, c) },
                    }
                });
                let entries: Vec<wgpu::BindGroupLayoutEntry> = k
                    .bindings()
                    .iter()
                    .map(|&b| wgpu::BindGroupLayoutEntry {
                        binding: b,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: wgpu::BindingType::Buffer {
                            ty: if UNIFORM_BINDINGS.contains(&b) {
                                wgpu::BufferBindingType::Uniform
                            } else {
                                wgpu::BufferBindingType::Storage {
                                    read_only: READ_ONLY_BINDINGS.contains(&b),
                                }
                            },
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                        count: None,
                    })
                    .collect();
                let layout =
                    gpu.device
                        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                            label: Some(k.entry_point()),
                            entries: &entries,
                        });
                let pl = gpu
                    .device
                    .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some(k.entry_point()),
                        bind_group_layouts: &[Some(&layout)],
                        immediate_size: 0,
                    });
                let pipeline =
                    gpu.device
                        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                            label: Some(k.entry_point()),
                            layout: Some(&pl),
                            module,
                            entry_point: Some(k.entry_point()),
                            compilation_options: wgpu::PipelineCompilationOptions {
                                constants: &constants,
                                zero_initialize_workgroup_memory: true,
                            },
                            cache: None,
                        });
                programs.insert(k, Program { pipeline, layout });
            }
            Ok(())
        })
    }

    /// Whether `k` is compiled.
    pub fn has(&self, k: Kernel) -> bool {
        self.programs.contains_key(&k)
    }

    /// The program of `k`.
    pub fn get(&self, k: Kernel) -> &Program {
        // `new` inserts every kernel of `Kernel::ALL`; the fused ones are dispatched only after
        // `has`, the hybrid ones are added (`add`) before anything dispatches them.
        &self.programs[&k]
    }
}
