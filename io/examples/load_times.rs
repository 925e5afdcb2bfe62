//! Loads OBJ files and prints triangle counts, warnings and wall time:
//! `cargo run --release -p candela-io --example load_times -- SCENE.obj...`
//! (without arguments: the built-in scene).

use std::time::Instant;

fn main() {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    if paths.is_empty() {
        let t = Instant::now();
        let loaded = candela_io::builtin_scene();
        let s = t.elapsed().as_secs_f64();
        println!(
            "built-in: {} triangles in {s:.3} s",
            loaded.scene.triangles.len()
        );
    }
    for path in paths {
        let t = Instant::now();
        match candela_io::load_obj(path.as_ref()) {
            Ok(loaded) => {
                let s = t.elapsed().as_secs_f64();
                println!(
                    "{path}: {} triangles, {} positions, {} normals, {} materials in {s:.3} s",
                    loaded.scene.triangles.len(),
                    loaded.scene.positions.len(),
                    loaded.scene.normals.len(),
                    loaded.scene.materials.len()
                );
                for w in &loaded.warnings {
                    println!("  warning: {w}");
                }
            }
            Err(e) => println!("error: {e}"),
        }
    }
}
