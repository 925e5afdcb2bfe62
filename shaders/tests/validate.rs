//! Every stage source parses and validates with naga (no GPU needed).

use candela_shaders::{source, DEFAULT_STACK, STAGES};

fn validate(src: &str, name: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    (module, info)
}

#[test]
fn every_stage_validates() {
    for stage in STAGES {
        for stack in [1, 17, DEFAULT_STACK] {
            validate(&source(*stage, stack), stage.name);
        }
    }
}
