//! Example programs for Candela (see `src/bin/`):
//!
//! | binary | shows |
//! |---|---|
//! | `embed_minimal` | a host building its own scene from arrays: `candela-core` + `candela-cpu`, no loader |
//! | `render_builtin` | rendering the built-in Cornell box with the Utah teapot, no files needed |
//! | `render_obj` | loading an OBJ+MTL scene and writing an EXR |
//! | `bench_kdtree` | kd-tree build and ray throughput on the shared scenes (benchmark) |
