//! Example programs for Candela (see `src/bin/`), and the ray sets they share
//! ([`ray_sets`]).
//!
//! | binary | shows |
//! |---|---|
//! | `embed_minimal` | a host building its own scene from arrays: `candela-core` + `candela-cpu`, no loader |
//! | `render_builtin` | rendering the built-in Cornell box with the Utah teapot, no files needed |
//! | `render_obj` | loading an OBJ+MTL scene and writing an EXR |
//! | `bench_kdtree` | kd-tree build and ray throughput on the shared scenes (benchmark) |
//! | `profile_traversal` | kd-tree traversal work per ray and the SIMT efficiency it implies (analysis) |

pub mod ray_sets;
