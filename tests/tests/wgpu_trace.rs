//! Traversal + intersection on the GPU (merged per-ray, merged persistent threads, and the
//! split leaf-list kernels with kd-restart) give the CPU's hits on the same rays: the same
//! triangle, `t` within 1e-5 relative (in practice bit-identical: the arithmetic is the same
//! and the edge functions are FMA-safe).

mod wgpu_common;

use candela_core::accel::KdParams;
use candela_core::device::{Device, TraversalMode};
use candela_core::geometry::{Hit, Ray, TriVerts};
use candela_core::scene::{Material, PreparedScene, Scene, Triangle};
use candela_core::Vec3;
use candela_cpu::CpuDevice;
use candela_wgpu::{MergedKernel, WgpuDevice, DEFAULT_STACK_CAP};
use wgpu_common::{builtin, device, random_rays, read_rays, Rnd, TRAVERSALS};

fn compare(name: &str, cpu: &[Hit], gpu: &[Hit]) {
    let mut bad = 0;
    let mut identical = 0;
    for (i, (c, g)) in cpu.iter().zip(gpu).enumerate() {
        let same_tri = c.triangle == g.triangle;
        let t_ok = if c.is_hit() {
            (c.t - g.t).abs() <= 1e-5 * c.t.abs().max(1e-30)
        } else {
            !g.is_hit()
        };
        if c == g {
            identical += 1;
        }
        if !(same_tri && t_ok) {
            if bad < 5 {
                eprintln!("{name}: ray {i}: cpu {c:?} gpu {g:?}");
            }
            bad += 1;
        }
    }
    eprintln!(
        "{name}: {} rays, {} hits, {identical} bit-identical, {bad} differ",
        cpu.len(),
        cpu.iter().filter(|h| h.is_hit()).count()
    );
    assert_eq!(bad, 0, "{name}: {bad} of {} rays differ", cpu.len());
}

fn check_all(name: &str, gpu: &mut WgpuDevice, scene: &PreparedScene, rays: &[Ray]) {
    let mut cpu_dev = CpuDevice::new(0);
    cpu_dev.load_scene(scene).unwrap();
    let mut cpu = vec![Hit::MISS; rays.len()];
    cpu_dev
        .trace(rays, &mut cpu, TraversalMode::Merged)
        .unwrap();
    gpu.load_scene(scene).unwrap();
    for (label, mode, kernel) in TRAVERSALS {
        gpu.set_merged_kernel(kernel);
        let mut hits = vec![Hit::MISS; rays.len()];
        gpu.trace(rays, &mut hits, mode).unwrap();
        compare(&format!("{name}/{label}"), &cpu, &hits);
    }
    // The loop above ran the default 16-entry stack; a 3-entry one overflows on most walks
    // and a depth-bound one never does: kd-restart must find the same hits.
    gpu.set_merged_kernel(MergedKernel::PerRay);
    for (cap, label) in [(Some(3), "stack 3"), (None, "depth-bound stack")] {
        gpu.set_stack_cap(cap);
        let mut hits = vec![Hit::MISS; rays.len()];
        gpu.trace(rays, &mut hits, TraversalMode::Merged).unwrap();
        compare(&format!("{name}/merged, {label}"), &cpu, &hits);
    }
    gpu.set_stack_cap(Some(DEFAULT_STACK_CAP));
}

/// A generated mesh: a bumpy grid of shared-vertex triangles plus random soup, so the tree has
/// split planes through vertices and many shared edges.
fn generated_mesh() -> PreparedScene {
    let mut s = Scene {
        materials: vec![Material::default_grey()],
        ..Scene::default()
    };
    let n = 24u32;
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (i as f32 / n as f32, j as f32 / n as f32);
            let y = 0.1 * ((7.0 * x).sin() * (5.0 * z).cos());
            s.positions.push(Vec3::new(x, y, z));
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            s.triangles.push(Triangle::flat([a, a + 1, a + n + 2], 0));
            s.triangles
                .push(Triangle::flat([a, a + n + 2, a + n + 1], 0));
        }
    }
    let mut r = Rnd(77);
    for _ in 0..500 {
        let c = r.in_box(Vec3::splat(-0.2), Vec3::splat(1.2));
        let base = s.positions.len() as u32;
        for _ in 0..3 {
            s.positions
                .push(c + r.in_box(Vec3::splat(-0.05), Vec3::splat(0.05)));
        }
        s.triangles
            .push(Triangle::flat([base, base + 1, base + 2], 0));
    }
    PreparedScene::new(&s, &KdParams::default()).unwrap()
}

#[test]
fn gpu_hits_equal_cpu_hits_on_a_generated_mesh() {
    let Some(mut gpu) = device() else { return };
    let scene = generated_mesh();
    let rays = random_rays(&scene, 20_000, 1234);
    check_all("generated", &mut gpu, &scene, &rays);
    // Rays through grid vertices and along grid edges (watertightness, split planes).
    let mut edge_rays = Vec::new();
    for j in 0..24 {
        for i in 0..24 {
            let x = i as f32 / 24.0;
            let z = j as f32 / 24.0;
            edge_rays.push(Ray::new(
                Vec3::new(x, 1.0, z),
                Vec3::new(0.0, -1.0, 0.0),
                0.0,
                f32::INFINITY,
            ));
            edge_rays.push(Ray::new(
                Vec3::new(x + 1.0 / 48.0, 1.0, z),
                Vec3::new(0.0, -1.0, 0.0),
                0.0,
                f32::INFINITY,
            ));
        }
    }
    check_all("grid vertices", &mut gpu, &scene, &edge_rays);
    // With the per-ray mailbox (a tuning option, off by default) the hits are the same.
    gpu.set_mailbox(true);
    check_all("generated, mailbox", &mut gpu, &scene, &rays);
    gpu.set_mailbox(false);
    let _ = TriVerts::new(Vec3::ZERO, Vec3::X, Vec3::Y);
}

#[test]
fn gpu_hits_equal_cpu_hits_on_the_cornell_teapot() {
    let Some(mut gpu) = device() else { return };
    let dir = candela_tests::data("cornell-teapot-rays");
    let obj = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../io/data/cornell-teapot/cornell-teapot.obj");
    let scene = match candela_io::load_obj(&obj) {
        Ok(l) => PreparedScene::new(&l.scene, &KdParams::default()).unwrap(),
        Err(_) => builtin(),
    };
    let mut any = false;
    for set in ["primary", "bounce", "shadow", "near-wall"] {
        if let Some(rays) = read_rays(&dir.join(format!("{set}.rays.bin"))) {
            check_all(set, &mut gpu, &scene, &rays);
            any = true;
        }
    }
    if !any {
        eprintln!("no tests/data/cornell-teapot-rays: generated rays instead");
        let rays = random_rays(&scene, 20_000, 99);
        check_all("cornell-teapot random", &mut gpu, &scene, &rays);
    }
}

/// Occlusion queries (the any-hit exit of every traversal kernel) agree with the CPU's any-hit
/// trace on whether each ray is blocked, and a reported hit is a real hit of that ray within
/// its interval; closest-hit tracing afterwards is unaffected by the any-hit flag.
#[test]
fn gpu_occlusion_equals_cpu_any_hit() {
    let Some(mut gpu) = device() else { return };
    let scene = generated_mesh();
    let mut rays = random_rays(&scene, 20_000, 4321);
    // Finite intervals, as shadow rays have: about half the rays end before their hit.
    let mut r = Rnd(5);
    for ray in &mut rays {
        *ray = Ray::new(ray.o(), ray.d(), 0.0, 0.05 + 1.5 * r.f());
    }
    let mut want = 0usize;
    let blocked: Vec<bool> = rays
        .iter()
        .map(|ray| {
            let h = candela_core::accel::traverse::trace(&scene.tree, &scene.tris, ray, true);
            want += h.is_hit() as usize;
            h.is_hit()
        })
        .collect();
    assert!(want > 1000 && want < rays.len() - 1000, "{want} blocked");
    gpu.load_scene(&scene).unwrap();
    for (label, mode, kernel) in TRAVERSALS {
        gpu.set_merged_kernel(kernel);
        let mut hits = vec![Hit::MISS; rays.len()];
        gpu.occlusion(&rays, &mut hits, mode).unwrap();
        for (i, (h, &b)) in hits.iter().zip(&blocked).enumerate() {
            assert_eq!(h.is_hit(), b, "{label}: ray {i}: {h:?}");
            if h.is_hit() {
                assert!(
                    h.t >= rays[i].t_min && h.t <= rays[i].t_max,
                    "{label}: {h:?}"
                );
            }
        }
    }
    gpu.set_merged_kernel(MergedKernel::PerRay);
    check_all("after occlusion", &mut gpu, &scene, &rays);
}

/// The GPU vertex buffer (no GPU needed): every triangle by id, then one copy per leaf
/// reference in leaf order carrying its triangle id in `p0.w`, which traversal reads instead
/// of the leaf's id list.
#[test]
fn leaf_ordered_vertices_copy_every_leaf_reference() {
    let scene = builtin();
    let v = candela_wgpu::scene::leaf_vertices(&scene);
    let n = scene.tris.len();
    assert_eq!(v.len(), n + scene.tree.leaf_tris.len());
    assert!(v[..n] == scene.tris[..], "by-id part differs");
    for (j, (&id, t)) in scene.tree.leaf_tris.iter().zip(&v[n..]).enumerate() {
        let src = scene.tris[id as usize];
        assert_eq!(t.p0[3].to_bits(), id, "reference {j}: id");
        assert_eq!(t.p0[..3], src.p0[..3], "reference {j}: p0");
        assert_eq!((t.p1, t.p2), (src.p1, src.p2), "reference {j}: p1, p2");
    }
}

#[test]
fn a_larger_ray_set_grows_the_lane_buffers_and_keeps_the_hits() {
    // The second set is larger than the lanes the first one allocated, so the frame grows
    // mid-device (its camera is copied into the new buffers).
    let Some(mut gpu) = device() else { return };
    let scene = generated_mesh();
    gpu.load_scene(&scene).unwrap();
    let mut cpu_dev = CpuDevice::new(0);
    cpu_dev.load_scene(&scene).unwrap();
    for (n, seed) in [(500, 5), (30_000, 6)] {
        let rays = random_rays(&scene, n, seed);
        let mut cpu = vec![Hit::MISS; rays.len()];
        cpu_dev
            .trace(&rays, &mut cpu, TraversalMode::Merged)
            .unwrap();
        let mut hits = vec![Hit::MISS; rays.len()];
        gpu.trace(&rays, &mut hits, TraversalMode::Merged).unwrap();
        compare(&format!("{n} rays"), &cpu, &hits);
    }
}

#[test]
fn kernels_with_loop_bounding_give_the_same_hits() {
    let Some(mut gpu) = device() else { return };
    let scene = generated_mesh();
    let rays = random_rays(&scene, 20_000, 4321);
    // The other tests run the default kernels, without loop bounding.
    assert!(!gpu.kernel_options().loop_bounding);
    gpu.enable_loop_bounding();
    check_all("loop bounding", &mut gpu, &scene, &rays);
    gpu.disable_loop_bounding();
}

#[test]
fn a_tree_with_a_cycle_is_refused_at_upload() {
    let Some(mut gpu) = device() else { return };
    let mut scene = generated_mesh();
    let inner = scene
        .tree
        .nodes
        .iter()
        .position(|k| !k.is_leaf())
        .expect("inner nodes");
    let old = scene.tree.nodes[inner];
    scene.tree.nodes[inner] = candela_core::accel::KdNode::inner(old.axis(), old.split(), 0);
    let err = gpu
        .load_scene(&scene)
        .expect_err("a cyclic tree must be refused");
    assert!(err.to_string().contains("kd-tree node"), "{err}");
}
