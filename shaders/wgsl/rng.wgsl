// The counter-based generator of candela_core::sampling::rng, bit for bit (u32 ops only).

// Dimensions 0 and 1 (the pixel position) are not drawn from the stream: see pixel_jitter.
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

// sampling::rng::pixel_jitter: sample `sample`'s sub-pixel position, the 2D Sobol sequence over
// each parity's samples, Owen-scrambled with that parity's own seeds.
fn sobol_second_dim(i0: u32) -> u32 {
    var i = i0;
    var v = 0x80000000u;
    var x = 0u;
    while i != 0u {
        if (i & 1u) != 0u {
            x ^= v;
        }
        i >>= 1u;
        v ^= v >> 1u;
    }
    return x;
}

fn owen_scramble(x: u32, seed: u32) -> u32 {
    var y = reverseBits(x) + seed;
    y ^= y * 0x6C50B47Cu;
    y ^= y * 0xB82F1E52u;
    y ^= y * 0xC7AFE638u;
    y ^= y * 0x8D22F6E6u;
    return reverseBits(y);
}

fn pixel_jitter(seed: u32, pixel: u32, sample: u32) -> vec2<f32> {
    let half = pcg_hash(pcg_hash(pcg_hash(seed ^ 0x2C1B3C6Du) ^ pixel) ^ (sample & 1u));
    let sx = pcg_hash(half ^ 0x5851F42Du);
    let sy = pcg_hash(half ^ 0x14057B7Eu);
    let i = sample >> 1u;
    return vec2<f32>(to_unit_float(owen_scramble(reverseBits(i), sx)),
        to_unit_float(owen_scramble(sobol_second_dim(i), sy)));
}
