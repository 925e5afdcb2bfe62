//! Each kernel's declared binding list ([`Kernel::bindings`]) is exactly what naga finds the
//! entry point using, no path-tracing kernel binds more storage buffers than the default limit
//! (8), and only the hybrid kernels bind the hybrid-mode buffers (the hybrid shade stage binds
//! 10 storage buffers, its fused bounce 12; the wgpu backend checks the adapter's limit before
//! building them).

use std::collections::BTreeSet;

use candela_shaders::{
    source, Kernel, DEFAULT_STACK, HYBRID_BINDINGS, READ_ONLY_BINDINGS, UNIFORM_BINDINGS,
};

#[test]
fn kernel_binding_lists_are_exact() {
    for k in Kernel::ALL
        .into_iter()
        .chain(Kernel::FUSED)
        .chain(Kernel::HYBRID)
        .chain(Kernel::HYBRID_FUSED)
    {
        let src = source(k.module(), DEFAULT_STACK);
        let module = naga::front::wgsl::parse_str(&src).unwrap();
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .unwrap();
        let ep = module
            .entry_points
            .iter()
            .position(|e| e.name == k.entry_point())
            .unwrap_or_else(|| panic!("no entry point {}", k.entry_point()));
        let fi = info.get_entry_point(ep);
        let used: BTreeSet<u32> = module
            .global_variables
            .iter()
            .filter(|(h, _)| !fi[*h].is_empty())
            .filter_map(|(_, g)| g.binding.as_ref().map(|b| b.binding))
            .collect();
        let declared: BTreeSet<u32> = k.bindings().iter().copied().collect();
        assert_eq!(used, declared, "{:?}", k);
        let storage = declared
            .iter()
            .filter(|b| !UNIFORM_BINDINGS.contains(b))
            .count();
        assert_eq!(storage, k.storage_bindings(), "{k:?}");
        // Beyond WebGPU's default of 8 only where the device is checked first.
        let limit = if Kernel::HYBRID_FUSED.contains(&k) {
            12
        } else if matches!(
            k,
            Kernel::ShadeHybrid | Kernel::BounceFinishHybrid | Kernel::BounceFinishHybridQuad
        ) || Kernel::FUSED.contains(&k)
        {
            10
        } else {
            8
        };
        assert!(storage <= limit, "{k:?} binds {storage} storage buffers");
        assert_eq!(
            k.is_hybrid(),
            declared.iter().any(|b| HYBRID_BINDINGS.contains(b)),
            "{k:?}: hybrid bindings"
        );
        // Access modes: the read-only list matches the declarations.
        for (_, g) in module.global_variables.iter() {
            if let (Some(b), naga::AddressSpace::Storage { access }) = (&g.binding, g.space) {
                let ro = !access.contains(naga::StorageAccess::STORE);
                assert_eq!(
                    ro,
                    READ_ONLY_BINDINGS.contains(&b.binding),
                    "binding {}",
                    b.binding
                );
            }
        }
    }
}
