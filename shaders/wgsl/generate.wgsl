// Stage 1, ray generation (integrator::generate): one camera ray per (tile, sample, Morton
// pixel) slot, id = (k·rpp + s)·T² + m. Slots without a path (padding pixels, samples beyond a
// tile's count) get a dead path; the compaction that follows removes them in order.

@compute @workgroup_size(WG)
fn generate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let id = lane_index(gid, nwg, WG);
    if id >= lane_count() {
        return;
    }
    var path = PathState(vec3<f32>(0.0), 0u, vec3<f32>(0.0), 0u, 0u, 0u, 0.0, 1.0, 0.0, id, 0u, 0u);
    var ray = Ray(vec3<f32>(0.0), 0.0, vec3<f32>(0.0, 0.0, 1.0), 0.0);
    let t2 = frame.tile_edge * frame.tile_edge;
    let rpp = max(frame.rays_per_pixel, 1u);
    let k = id / (rpp * t2);
    let s = (id / t2) % rpp;
    let m = id % t2;
    let tile = tiles[k];
    let l = morton_decode(m);
    let x = (tile.index % frame.tiles_x) * frame.tile_edge + l.x;
    let y = (tile.index / frame.tiles_x) * frame.tile_edge + l.y;
    if s < tile.samples && x < frame.width && y < frame.height {
        let pixel = y * frame.width + x;
        let sample = tile.counter + s;
        let key = rng_key(frame.seed, pixel, sample);
        let j = pixel_jitter(frame.seed, pixel, sample);
        let fx = f32(x) + j.x;
        let fy = f32(y) + j.y;
        let lens = vec2<f32>(rng_get(key, 0u, DIM_LENS_U), rng_get(key, 0u, DIM_LENS_V));
        let cs = camera_generate(camera, fx, fy, lens, rng_get(key, 0u, DIM_TIME));
        path = PathState(vec3<f32>(1.0), key, vec3<f32>(0.0), tile.index * t2 + m, 0u,
            PATH_ALIVE | PATH_SPECULAR, 0.0, 1.0, cs.time, id, sample, pixel);
        ray = Ray(cs.origin, 0.0, cs.dir, f_inf());
    }
    paths[id] = path;
    rays[id] = ray;
}
