// The counter-based generator of candela_core::sampling::rng, bit for bit (u32 ops only).

const DIM_PIXEL_X: u32 = 0u;
const DIM_PIXEL_Y: u32 = 1u;
const DIM_LENS_U: u32 = 2u;
const DIM_LENS_V: u32 = 3u;
const DIM_TIME: u32 = 4u;
const DIM_BSDF0: u32 = 5u;
const DIM_BSDF1: u32 = 6u;
const DIM_BSDF2: u32 = 7u;
const DIM_ROULETTE: u32 = 8u;
const DIM_LIGHT: u32 = 16u;

fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn to_unit_float(bits: u32) -> f32 {
    return f32(bits >> 8u) * (1.0 / 16777216.0);
}

// PathRng::new(seed, pixel, sample).key().
fn rng_key(seed: u32, pixel: u32, sample: u32) -> u32 {
    var k = pcg_hash(seed ^ 0x9E3779B9u);
    k = pcg_hash(k ^ pixel);
    return pcg_hash(k ^ sample);
}

fn rng_bits(key: u32, bounce: u32, dim: u32) -> u32 {
    return pcg_hash(key ^ pcg_hash((bounce << 8u) | (dim & 0xFFu)));
}

fn rng_get(key: u32, bounce: u32, dim: u32) -> f32 {
    return to_unit_float(rng_bits(key, bounce, dim));
}
