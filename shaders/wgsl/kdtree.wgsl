// kd-tree traversal (candela_core::accel): the stack walk to the closest (or any) hit, and the
// paper's leaf-list kernels with kd-restart. Line by line the same decisions as
// `accel/traverse.rs` and `accel/leaf_list.rs`; `KD_STACK` (the tree's depth bound or the stack cap, set in the
// source prelude) sizes the per-thread stack, and overflow falls back to kd-restart exactly as
// on the CPU.

const LEAF_LIST_LEN: u32 = 8u;
const MAX_RESTARTS: u32 = 4096u;
const TRACE_ANY_HIT: u32 = 1u;
const TRACE_TRUNCATED: u32 = 2u;
const SIDE_SHIFT: u32 = 8u;
const SEEN_SHIFT: u32 = 12u;

struct TravRay {
    org: vec3<f32>,
    dir: vec3<f32>,
    inv: vec3<f32>,
    t_min: f32,
    t_max: f32,
    pre: RayPrecomp,
}

// TravRay::new for a ray that passed ray_is_valid.
fn trav_ray(ray: Ray) -> TravRay {
    let inv = vec3<f32>(1.0 / ray.dir.x, 1.0 / ray.dir.y, 1.0 / ray.dir.z);
    return TravRay(ray.origin, ray.dir, inv, ray.t_min, ray.t_max, ray_precomp(ray.origin, ray.dir));
}

fn trav_clip(r: TravRay, t_min: f32) -> Interval {
    return slab(scene_info.bounds_min.xyz, scene_info.bounds_max.xyz, r.org, r.inv, t_min, r.t_max);
}

fn miss_hit() -> Hit {
    return Hit(f_inf(), NO_HIT, 0.0, 0.0);
}

fn load_node(i: u32) -> KdNode {
    return KdNode(scene_u[2u * i], scene_u[2u * i + 1u]);
}

fn node_is_leaf(n: KdNode) -> bool {
    return (n.word1 & 3u) == 3u;
}

struct Step {
    split: bool,
    near: u32,
    far: u32,
    t_split: f32,
}

// traverse::inner_step.
fn inner_step(node: KdNode, index: u32, r: TravRay, t0: f32, t1: f32, side_mask: u32, seen: ptr<function, u32>) -> Step {
    let a = node.word1 & 3u;
    let s = bitcast<f32>(node.word0);
    let o = r.org[a];
    let d = r.dir[a];
    let below = index + 1u;
    let above = node.word1 >> 2u;
    if o == s && d == 0.0 {
        *seen = *seen | (1u << a);
        return Step(false, select(below, above, (side_mask & (1u << a)) != 0u), 0u, 0.0);
    }
    let below_first = o < s || (o == s && d < 0.0);
    let near = select(above, below, below_first);
    let far = select(below, above, below_first);
    if d == 0.0 || o == s {
        return Step(false, near, 0u, 0.0);
    }
    let t = (s - o) * r.inv[a];
    if t <= 0.0 || t > t1 * PLANE_MARGIN {
        return Step(false, near, 0u, 0.0);
    } else if t * PLANE_MARGIN < t0 {
        return Step(false, far, 0u, 0.0);
    }
    var t_split = t;
    if t < t0 {
        t_split = t0;
    } else if t > t1 {
        t_split = t1;
    }
    return Step(true, near, far, t_split);
}

// traverse::hit_is_final: the best hit lies inside the leaf by more than the plane margin, so
// no later leaf can hold a closer (or tying lower-indexed) hit.
fn hit_is_final(t_best: f32, t_exit: f32) -> bool {
    return t_best * PLANE_MARGIN < t_exit;
}

// traverse::next_side_mask; 8 means none.
fn next_side_mask(mask: u32, seen: u32) -> u32 {
    for (var m = mask + 1u; m < 8u; m++) {
        if (m & ~seen) == 0u {
            return m;
        }
    }
    return 8u;
}

struct Mailbox {
    ids: array<u32, 8>,
    next: u32,
}

fn mailbox_new() -> Mailbox {
    return Mailbox(array<u32, 8>(NO_HIT, NO_HIT, NO_HIT, NO_HIT, NO_HIT, NO_HIT, NO_HIT, NO_HIT), 0u);
}

fn mailbox_seen(mb: ptr<function, Mailbox>, id: u32) -> bool {
    var hit = false;
    for (var i = 0u; i < 8u; i++) {
        hit = hit || ((*mb).ids[i] == id);
    }
    if !hit {
        (*mb).ids[(*mb).next & 7u] = id;
        (*mb).next = (*mb).next + 1u;
    }
    return hit;
}

// traverse::test_leaf.
fn test_leaf(r: TravRay, node: KdNode, best: ptr<function, Hit>, t_best: ptr<function, f32>, any_hit: bool, mb: ptr<function, Mailbox>) -> bool {
    let first = node.word0;
    let count = node.word1 >> 2u;
    let n_leaf = scene_info.leaf_count;
    if first > n_leaf || count > n_leaf - first {
        return false;
    }
    var found = false;
    // The leaf's triangles in leaf order, after the tri_count entries by id, each with its id
    // in p0.w (backend-wgpu's scene::leaf_vertices).
    let verts = scene_info.tri_count + first;
    for (var j = 0u; j < count; j++) {
        let tri = tris[verts + j];
        let id = bitcast<u32>(tri.p0.w);
        if KD_MAILBOX && mailbox_seen(mb, id) {
            continue;
        }
        if id >= scene_info.tri_count {
            continue;
        }
        let h = intersect_triangle(r.pre, tri, r.t_min, *t_best);
        if h.ok {
            if h.t < *t_best || id < (*best).triangle {
                *best = Hit(h.t, id, h.u, h.v);
                *t_best = h.t;
                found = true;
                if any_hit {
                    return true;
                }
            }
        }
    }
    return found;
}

// One pass of the stack walk (traverse::walk).
fn kd_walk(r: TravRay, mask: u32, seen: ptr<function, u32>, best: ptr<function, Hit>, t_best: ptr<function, f32>, any_hit: bool) {
    let iv = trav_clip(r, r.t_min);
    if !iv.ok {
        return;
    }
    var t0 = iv.t0;
    var t1 = iv.t1;
    let scene_t1 = t1;
    let n_nodes = scene_info.node_count;
    var stack: array<vec3<u32>, KD_STACK>;
    var sp = 0u;
    var overflow = false;
    var restarts = 0u;
    var index = 0u;
    var mb = mailbox_new();
    loop {
        if index >= n_nodes {
            return;
        }
        var node = load_node(index);
        while !node_is_leaf(node) {
            let st = inner_step(node, index, r, t0, t1, mask, seen);
            if st.split {
                if sp < KD_STACK {
                    stack[sp] = vec3<u32>(st.far, bitcast<u32>(st.t_split), bitcast<u32>(t1));
                    sp += 1u;
                } else {
                    overflow = true;
                }
                t1 = st.t_split;
            }
            index = st.near;
            if index >= n_nodes {
                return;
            }
            node = load_node(index);
        }
        if test_leaf(r, node, best, t_best, any_hit, &mb) && any_hit {
            return;
        }
        if hit_is_final(*t_best, t1) {
            return;
        }
        if overflow {
            // kd-restart past this leaf. The cap makes the walk's end independent of the float
            // values: with the tree's order (children after their parent, checked at upload)
            // every loop here ends, so the kernels need no compiler-inserted loop bounding.
            restarts += 1u;
            if restarts >= MAX_RESTARTS {
                return;
            }
            overflow = false;
            sp = 0u;
            index = 0u;
            t0 = select(next_up(t0), t1, t1 > t0);
            t1 = scene_t1;
            if !(t0 <= t1) {
                return;
            }
            continue;
        }
        if sp == 0u {
            return;
        }
        sp -= 1u;
        let e = stack[sp];
        index = e.x;
        t0 = bitcast<f32>(e.y);
        t1 = bitcast<f32>(e.z);
    }
}

// traverse::trace: the closest hit (or with any_hit the first one found).
fn kd_trace(ray: Ray, any_hit: bool) -> Hit {
    if !ray_is_valid(ray) {
        return miss_hit();
    }
    let r = trav_ray(ray);
    var best = miss_hit();
    var t_best = r.t_max;
    var mask = 0u;
    var seen = 0u;
    loop {
        kd_walk(r, mask, &seen, &best, &t_best, any_hit);
        if any_hit && best.triangle != NO_HIT {
            break;
        }
        let m = next_side_mask(mask, seen);
        if m >= 8u {
            break;
        }
        mask = m;
    }
    if best.triangle != NO_HIT {
        return best;
    }
    return miss_hit();
}

fn trace_state_new(ray: Ray, any_hit: bool) -> TraceState {
    return TraceState(miss_hit(), ray.t_min, 0u, select(1u, 0u, ray_is_valid(ray)), select(0u, TRACE_ANY_HIT, any_hit));
}

fn empty_leaf_list() -> LeafList {
    return LeafList(array<u32, 8>(), array<f32, 8>(), 0u, 1u);
}

// leaf_list::traverse_pass.
fn traverse_pass(r: TravRay, t0_in: f32, t1_in: f32, t_best: f32, mask: u32, seen: ptr<function, u32>, list: ptr<function, LeafList>) {
    var t0 = t0_in;
    var t1 = t1_in;
    let n_nodes = scene_info.node_count;
    var stack: array<vec3<u32>, KD_STACK>;
    var sp = 0u;
    var overflow = false;
    var index = 0u;
    var count = 0u;
    loop {
        if index >= n_nodes {
            break;
        }
        var node = load_node(index);
        while !node_is_leaf(node) {
            let st = inner_step(node, index, r, t0, t1, mask, seen);
            if st.split {
                if sp < KD_STACK {
                    stack[sp] = vec3<u32>(st.far, bitcast<u32>(st.t_split), bitcast<u32>(t1));
                    sp += 1u;
                } else {
                    overflow = true;
                }
                t1 = st.t_split;
            }
            index = st.near;
            if index >= n_nodes {
                (*list).count = count;
                return;
            }
            node = load_node(index);
        }
        if (node.word1 >> 2u) > 0u || overflow {
            (*list).leaves[count] = index;
            (*list).t_exit[count] = t1;
            count += 1u;
            if count == LEAF_LIST_LEN || overflow {
                (*list).exhausted = select(0u, 1u, sp == 0u && !overflow);
                break;
            }
        } else if count == 0u {
            if hit_is_final(t_best, t1) {
                break;
            }
        } else {
            (*list).t_exit[count - 1u] = t1;
        }
        if sp == 0u {
            break;
        }
        sp -= 1u;
        let e = stack[sp];
        index = e.x;
        t0 = bitcast<f32>(e.y);
        t1 = bitcast<f32>(e.z);
    }
    (*list).count = count;
}

// leaf_list::traverse_leaves.
fn traverse_leaves(ray: Ray, state: ptr<function, TraceState>, list: ptr<function, LeafList>) {
    *list = empty_leaf_list();
    if (*state).done != 0u || !ray_is_valid(ray) {
        return;
    }
    let r = trav_ray(ray);
    let iv = trav_clip(r, (*state).t_cur);
    if !iv.ok {
        return;
    }
    let best = (*state).best;
    let t_best = select(ray.t_max, best.t, best.triangle != NO_HIT);
    let mask = ((*state).flags >> SIDE_SHIFT) & 7u;
    var seen = ((*state).flags >> SEEN_SHIFT) & 7u;
    traverse_pass(r, iv.t0, iv.t1, t_best, mask, &seen, list);
    (*state).flags = (*state).flags | (seen << SEEN_SHIFT);
}

fn count_restart(state: ptr<function, TraceState>) -> bool {
    (*state).restarts += 1u;
    if (*state).restarts >= MAX_RESTARTS {
        (*state).flags = (*state).flags | TRACE_TRUNCATED;
        (*state).done = 1u;
        return true;
    }
    return false;
}

// leaf_list::resolve_round.
fn resolve_round(r: TravRay, state: ptr<function, TraceState>, list: LeafList, any_hit: bool) -> bool {
    var best = (*state).best;
    var t_best = select(r.t_max, best.t, best.triangle != NO_HIT);
    let n = min(list.count, LEAF_LIST_LEN);
    var mb = mailbox_new();
    for (var i = 0u; i < n; i++) {
        let li = list.leaves[i];
        if li >= scene_info.node_count {
            continue;
        }
        let node = load_node(li);
        if !node_is_leaf(node) {
            continue;
        }
        let found = test_leaf(r, node, &best, &t_best, any_hit, &mb);
        if (found && any_hit) || hit_is_final(t_best, list.t_exit[i]) {
            (*state).best = best;
            return true;
        }
    }
    (*state).best = best;
    return list.exhausted != 0u;
}

// leaf_list::intersect_leaves: true once the ray is resolved.
fn intersect_leaves(ray: Ray, state: ptr<function, TraceState>, list: LeafList) -> bool {
    if (*state).done != 0u {
        return true;
    }
    if !ray_is_valid(ray) {
        (*state).done = 1u;
        return true;
    }
    let r = trav_ray(ray);
    let any_hit = ((*state).flags & TRACE_ANY_HIT) != 0u;
    if resolve_round(r, state, list, any_hit) {
        if !(any_hit && (*state).best.triangle != NO_HIT) {
            let m = next_side_mask(((*state).flags >> SIDE_SHIFT) & 7u, ((*state).flags >> SEEN_SHIFT) & 7u);
            if m < 8u {
                (*state).flags = ((*state).flags & ~(7u << SIDE_SHIFT)) | (m << SIDE_SHIFT);
                (*state).t_cur = ray.t_min;
                return count_restart(state);
            }
        }
        (*state).done = 1u;
        return true;
    }
    let n = min(list.count, LEAF_LIST_LEN);
    var t_last = (*state).t_cur;
    if n > 0u {
        t_last = list.t_exit[n - 1u];
    }
    let guard = next_up((*state).t_cur);
    (*state).t_cur = select(guard, t_last, t_last > guard);
    return count_restart(state);
}

fn trace_state_hit(s: TraceState) -> Hit {
    if s.best.triangle != NO_HIT {
        return s.best;
    }
    return miss_hit();
}
